"""`kaxan compare`: controllers side by side, on the same step tests and exercises.

Examples::

    kaxan compare --controller fmus/KaxanAutopilot.fmu --controller out/LqrAutopilot.fmu
    kaxan compare --controller out/SlidingModeDepth.fmu --exercise 01 05 --out compare/
    kaxan compare --controller out/LqrAutopilot.fmu --no-exercises        # the step tests only

Each controller FMU (README "Controllers"), and the vehicle's built-in holds (the thesis' PIDs
inside KaxanROV.fmu) unless ``--no-builtin``, flies in the runner's own loop, as fast as it goes:

* **step tests** -- a depth step 0 -> 5 m (the thesis' test mode, §3.6.5: V1 = V2 = 2.5 V, 25 s,
  10 ms) and a heading step 0 -> 45 deg at 5 m depth (30 s): rise time (0 -> 100 %), settling time
  (+-5 %), overshoot [%], energy = the integral of |V1| + |V2| + |V3| + |V4| [V s] (the FMU has no
  power model; the exercises' effort term is the same integral);
* **exercises** -- each exercise (default: all that ship) flown by its good pad script (the same
  timed pad events for every controller): result, score (0-100) and energy.

Writes ``compare.md`` (the table), ``compare.csv`` (one row per controller and test) and
``compare.png`` (the two step responses, the exercise scores) into ``--out`` (default
``compare/``), and prints the table.  Exit status 0, 2 for bad input, 1 if a flight failed.
"""
from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from pathlib import Path

from ..common.cliargs import input_path, path
from ..common.errors import InputError
from ..common.osutil import temporary_folder
from ..common.paths import KAXAN_FMU, shown

BUILTIN = "built-in holds"
STEP_TESTS = ("depth step 0-5 m", "heading step 0-45 deg")
COLUMNS = ("controller", "test", "result", "score", "rise_time", "settling_time", "overshoot", "energy")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (__doc__ or "").split("\n\n")[0]
    p.epilog = "examples:\n" + "\n".join(
        line[4:] for line in (__doc__ or "").split("::", 1)[1].split("\n\n")[1].strip("\n").splitlines())
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--controller", type=input_path, action="append", default=[], metavar="FMU",
                   help="a controller FMU to compare (repeatable)")
    p.add_argument("--no-builtin", action="store_true", help="leave out the vehicle's built-in holds")
    p.add_argument("--fmu", type=input_path, default=None, help=f"the vehicle (default {shown(KAXAN_FMU)})")
    p.add_argument("--exercise", nargs="+", metavar="NAME",
                   help="exercises by file name or its number (01, 05-soft-landing ...; default: all)")
    p.add_argument("--no-exercises", action="store_true", help="the step tests only")
    p.add_argument("--out", type=path(), default=Path("compare"), help="output folder (default compare/)")


# -- the flights ---------------------------------------------------------------------------------
def step_scenarios() -> dict:
    """The step tests as test-mode scenarios."""
    from ..formats.scenario import default_scenario

    depth = default_scenario("test")                  # Z_d = 5 m, V1 = V2 = 2.5 V, holds on, 25 s
    depth.name = STEP_TESTS[0]
    heading = default_scenario("test")
    heading.name = STEP_TESTS[1]
    heading.duration = 30.0
    heading.initial = {"z_start": 5.0}
    heading.inputs.update(V1_cmd=0.0, V2_cmd=0.0, depth_ref=5.0, heading_ref=math.radians(45.0))
    return {depth.name: depth, heading.name: heading}


def fly(scenario, fmu: Path, controller: Path | None, telemetry: Path, pad_script=None) -> object:
    """One flight in the runner's own loop at full speed; the RunResult (telemetry written)."""
    from ..fmi.archive import read_model
    from ..fmi.controller import ControlledSession, load_controller
    from ..fmi.session import FMUSession
    from .app import RunConfig, Simulator

    md = read_model(fmu)
    start = scenario.fmu_start_values(md)
    session = FMUSession(fmu, step_size=scenario.step, start_values=start, required=None, model_description=md)
    if controller is not None:
        try:
            session = ControlledSession(session, load_controller(controller, md), step_size=scenario.step,
                                        start_values=start)
        except BaseException:
            session.close()
            raise
    if pad_script is not None:
        from ..controls.gamepad import init_pygame_input

        init_pygame_input(True)
        pad_script._next = 0
    config = RunConfig(fmu=fmu, scenario=scenario, speed=0.0, telemetry=telemetry, use_input=pad_script is not None,
                       pad_script=pad_script, quiet=True, checkpoint_every=None)
    sim = Simulator(config, session=session, log=lambda msg: None)
    try:
        result = sim.run()
    finally:
        sim.close()
    stopped = result.interruption()
    if stopped is not None:         # Ctrl-C / SIGTERM: no further flights (exit 130 / 143)
        raise stopped
    return result


def energy(data: dict) -> float:
    """The integral of |V1| + |V2| + |V3| + |V4| over the run [V s] (trapezoids)."""
    import numpy as np

    t = data["time"]
    v = sum(np.abs(data[f"V{i}"]) for i in range(1, 5))
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


def step_metrics(name: str, data: dict) -> dict:
    import numpy as np

    from ..common import metrics

    t = data["time"]
    if name == STEP_TESTS[0]:
        y, setpoint = data["z"], 5.0
    else:
        y, setpoint = np.degrees(data["psi"]), 45.0
    return {"rise_time": metrics.rise_time(t, y, setpoint, y[0]),
            "settling_time": metrics.settling_time(t, y, setpoint, y[0]),
            "overshoot": metrics.overshoot(t, y, setpoint, y[0]), "energy": energy(data)}


def exercise_files(names) -> list[tuple[Path, Path]]:
    """(exercise, its good pad script) for the names given (or every shipped exercise)."""
    from ..common.paths import DATA

    folder = DATA / "scenarios" / "exercises"
    scripts = DATA / "scenarios" / "pad-scripts" / "exercises"
    every = sorted(folder.glob("*.toml"))
    if not names:
        chosen = every
    else:
        chosen = []
        for name in names:
            match = [p for p in every if p.stem == name or p.stem.split("-", 1)[0] == name or p.name == name]
            if not match:
                raise InputError(f"--exercise {name}: no such exercise (known: "
                                 f"{', '.join(p.stem for p in every)})")
            chosen += match
    out = []
    for path in chosen:
        script = scripts / f"{path.stem}-good.toml"
        if not script.is_file():
            raise InputError(f"{path}: no good pad script {script.name} to fly it with")
        out.append((path, script))
    return out


def compare(controllers: list, fmu: Path, exercises: list, log=print) -> list[dict]:
    """One row per (controller, test): the step tests' metrics, the exercises' results."""
    from ..controls.gamepad import load_pad_script
    from ..formats.scenario import load_scenario
    from ..formats.telemetry import read_telemetry
    from ..training.report import build_card

    rows = []
    with temporary_folder("kaxan-compare-") as tmp:
        for label, controller in controllers:
            for k, (name, scenario) in enumerate(step_scenarios().items()):
                log(f"{label}: {name} ...")
                csv_path = Path(tmp) / f"{len(rows)}.csv"
                result = fly(scenario, fmu, controller, csv_path)
                row = {"controller": label, "test": name, "result": "" if result.ok else "FMU failed",
                       "score": math.nan, **step_metrics(name, read_telemetry(csv_path))}
                row["trace"] = csv_path
                rows.append(row)
            for path, script in exercises:
                log(f"{label}: {path.stem} ...")
                csv_path = Path(tmp) / f"{len(rows)}.csv"
                scenario = load_scenario(path)
                fly(scenario, fmu, controller, csv_path, load_pad_script(script))
                card = build_card(csv_path, files=False)
                rows.append({"controller": label, "test": path.stem, "result": card.result,
                             "score": card.score.total if card.score is not None else math.nan,
                             "rise_time": math.nan, "settling_time": math.nan, "overshoot": math.nan,
                             "energy": energy(read_telemetry(csv_path))})
        traces = {(r["controller"], r["test"]): read_telemetry(r.pop("trace"), columns=["time", "z", "psi"])
                  for r in rows if "trace" in r}
    for r in rows:
        r.pop("trace", None)
    compare.traces = traces
    return rows


# -- the outputs ---------------------------------------------------------------------------------
def _cell(value, digits: int = 2) -> str:
    if isinstance(value, str):
        return value
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def markdown(rows: list[dict]) -> str:
    head = ("| controller | test | result | score | rise [s] | settling [s] | overshoot [%] | energy [V s] |\n"
            "|---|---|---|---|---|---|---|---|")
    lines = [head] + [f"| {r['controller']} | {r['test']} | {r['result'] or '-'} | {_cell(r['score'], 1)} | "
                      f"{_cell(r['rise_time'])} | {_cell(r['settling_time'])} | {_cell(r['overshoot'])} | "
                      f"{_cell(r['energy'], 1)} |" for r in rows]
    return "\n".join(lines) + "\n"


def csv_text(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r[k] for k in COLUMNS})
    return buf.getvalue()


def plot(rows: list[dict], traces: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..common.outputs import save_figure

    labels = list(dict.fromkeys(r["controller"] for r in rows))
    exercises = list(dict.fromkeys(r["test"] for r in rows if r["test"] not in STEP_TESTS))
    fig, axes = plt.subplots(1, 3 if exercises else 2, figsize=(16 if exercises else 11, 4.5))
    for label in labels:
        d = traces.get((label, STEP_TESTS[0]))
        if d is not None:
            axes[0].plot(d["time"], d["z"], label=label)
        d = traces.get((label, STEP_TESTS[1]))
        if d is not None:
            axes[1].plot(d["time"], np.degrees(d["psi"]), label=label)
    axes[0].set(title=STEP_TESTS[0], xlabel="t [s]", ylabel="z [m]")
    axes[0].invert_yaxis()
    axes[1].set(title=STEP_TESTS[1], xlabel="t [s]", ylabel="psi [deg]")
    for ax in axes[:2]:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    if exercises:
        width = 0.8 / len(labels)
        for k, label in enumerate(labels):
            scores = [next((r["score"] for r in rows if r["controller"] == label and r["test"] == e), math.nan)
                      for e in exercises]
            axes[2].bar(np.arange(len(exercises)) + k * width, np.nan_to_num(scores), width, label=label)
        axes[2].set_xticks(np.arange(len(exercises)) + width * (len(labels) - 1) / 2)
        axes[2].set_xticklabels([e.split("-", 1)[0] for e in exercises])
        axes[2].set(title="exercises (good pad scripts)", xlabel="exercise", ylabel="score", ylim=(0, 100))
        axes[2].legend(fontsize=8, loc="lower left", framealpha=0.9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def main(args) -> int:
    from ..common.outputs import write_atomic, writable_dir
    from ..fmi.archive import read_model
    from ..fmi.controller import load_controller

    from ..common.paths import existing_fmu

    fmu = existing_fmu(args.fmu or KAXAN_FMU)       # NoSuchFMU: "PATH: no such FMU (...)"
    md = read_model(fmu)
    controllers = [] if args.no_builtin else [(BUILTIN, None)]
    for path in args.controller:
        spec = load_controller(path, md)               # ControllerError / FMUError: one line, exit 2
        controllers.append((spec.name, Path(path)))
    if not controllers:
        raise InputError("nothing to compare: give --controller FMU (and leave --no-builtin out for the PID)")
    names = [label for label, _ in controllers]
    if len(set(names)) != len(names):
        raise InputError(f"--controller: the same name twice ({', '.join(names)}): rename a copy")
    exercises = [] if args.no_exercises else exercise_files(args.exercise)
    out = writable_dir(args.out)
    rows = compare(controllers, fmu, exercises, log=lambda m: print(m, file=sys.stderr))
    table = markdown(rows)
    write_atomic(out / "compare.md", f"# Controllers compared on {shown(fmu)}\n\n" + table)
    write_atomic(out / "compare.csv", csv_text(rows))
    plot(rows, compare.traces, out / "compare.png")
    print(table)
    print(f"wrote {out / 'compare.md'}, {out / 'compare.csv'}, {out / 'compare.png'}")
    return 0
