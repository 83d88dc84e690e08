"""The shipped exercises (``scenarios/exercises/*.toml``) for the picker of ``kaxan run``.

Usage::

    for entry in exercises():          # sorted by [exercise] order, then name
        print(entry["name"], entry["briefing"])
"""
from __future__ import annotations

from pathlib import Path

from ..common.paths import EXERCISES, SCENARIOS
from ..formats.scenario import ScenarioError, load_scenario

EXERCISES_DIR = EXERCISES          # the shipped ones (kaxan.data.scenarios), wherever installed
FREE_FLIGHT = SCENARIOS / "normal-mode.toml"


def entry(path: Path) -> dict:
    sc = load_scenario(path)
    ex = sc.exercise
    return {"path": str(path), "name": sc.name, "description": sc.description,
            "briefing": ex.briefing if ex else sc.description,
            "time_limit": ex.time_limit if ex else None,
            "objectives": [o.label for o in ex.objectives] if ex else [],
            "order": ex.order if ex else 1000}


def exercises(directory: Path = EXERCISES_DIR, free_flight: bool = True, log=None) -> list[dict]:
    """Picker entries: every exercise file that loads, then the free flight (normal mode)."""
    out = []
    for path in sorted(Path(directory).glob("*.toml")):
        try:
            e = entry(path)
        except ScenarioError as exc:
            if log:
                log(f"exercise list: skipping {path}: {exc}")
            continue
        if e["time_limit"] is not None:
            out.append(e)
    out.sort(key=lambda e: (e["order"], e["name"]))
    if free_flight and FREE_FLIGHT.is_file():
        out.append({"path": str(FREE_FLIGHT), "name": "Free flight",
                    "description": "normal mode, no objectives",
                    "briefing": "Fly the KAXAN freely in normal mode (thesis §3.6.5): no objectives, "
                                "no time limit. Esc opens the menu; quit from there or close the window.",
                    "time_limit": None, "objectives": [], "order": 1000})
    return out
