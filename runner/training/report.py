"""`kaxan report RUN.csv`: the report card of an attempt, rebuilt from its telemetry.

Examples::

    kaxan report runs/01-descend-hold-20250101-120000.csv    # what `kaxan run` names an attempt
    kaxan report RUN.csv --scenario scenarios/exercises/01-descend-hold.toml   # another file
    kaxan report RUN.csv --out cards/                                          # elsewhere

The recording is judged again by the same code that judged it live
(:class:`kaxan.runner.training.exercise.ExerciseRun`), so the card -- result, score, breakdown,
events -- is the one the runner printed at the end of the attempt.  The exercise is the
scenario named in the recording's ``start`` event (``--scenario`` to override).  Written next
to the CSV: ``<run>_report.png`` (depth, heading, track and voltages with the events marked)
and ``<run>_report.html`` (the card with that figure inside).
"""
from __future__ import annotations

import base64
import hashlib
import html
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..common.angles import compass_deg
from ..common.cliargs import input_path, path
from ..common.errors import InputError
from ..common.paths import shipped, shown
from ..formats.scenario import ScenarioError, load_scenario
from ..formats.telemetry import EVENT_COLORS, TIME_COLUMN, read_events, read_telemetry
from .exercise import REWIND_EVENT_PREFIX, SESSION_KINDS, ExerciseRun
from .scoring import score

class ReportError(InputError, ValueError):
    """A recording or scenario the report cannot use (one line naming the file)."""


def start_event_text(scenario) -> str:
    """The text of the ``start`` event the runner writes at t = 0 (names the scenario file; a
    shipped one by its place in the data, ``scenarios/exercises/...``, so `kaxan report` finds
    it on any station, wherever kaxan is installed there)."""
    src = Path(scenario.source)
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:12] if src.is_file() else "-"
    return f"scenario={shown(src)} sha256={digest} name={scenario.name}"


def _parse_start(text: str):
    m = re.match(r"scenario=(\S+) sha256=(\S+)", text)
    return (m.group(1), m.group(2)) if m else (None, None)


def samples(data: dict):
    """Telemetry columns -> one mapping per row (the sample ExerciseRun judges)."""
    names = list(data)
    cols = [data[n].tolist() for n in names]
    for row in zip(*cols):
        yield dict(zip(names, row))


@dataclass
class Card:
    name: str
    scenario: str
    telemetry: str
    result: str                   # PASS | FAIL | INCOMPLETE | FREE FLIGHT
    reason: str
    duration: float
    score: object = None          # scoring.Score (None for a free flight)
    events: list = field(default_factory=list)      # (t, kind, text)
    warnings: list = field(default_factory=list)
    files: list = field(default_factory=list)

    def text(self) -> str:
        bar = "=" * 72
        lines = [bar, f"REPORT CARD  {self.name}", f"result: {self.result}" + (f" -- {self.reason}" if self.reason else ""),
                 f"time:   {self.duration:.1f} s simulated"]
        if self.score is not None:
            note = "" if self.score.counted else "   (not counted: the exercise was not passed)"
            lines.append(f"score:  {self.score.text()}{note}")
            lines.append(f"  {'term':<34} {'value':>12} {'points':>13}   full at / none at")
            for term in self.score.terms:
                lines.append(f"  {term.name:<34} {term.value_text():>12} {term.points:6.1f} / {term.max_points:<4.0f}"
                             f"   {term.good:g} / {term.bad:g}")
        lines.append("events:")
        for t, kind, text in self.events:
            lines.append(f"  {t:7.2f} s  {kind:<10} {text}")
        lines += [f"warning: {w}" for w in self.warnings]
        lines.append(f"telemetry: {self.telemetry}")
        lines += [f"card: {f}" for f in self.files]
        lines.append(bar)
        return "\n".join(lines)


def _rewind_target(text: str):
    """The checkpoint time of a rewind event's text, or None."""
    if not text.startswith(REWIND_EVENT_PREFIX):
        return None
    try:
        return float(text[len(REWIND_EVENT_PREFIX):].split()[0])
    except (IndexError, ValueError):
        return None


def judge(csv_path, scenario_path=None):
    """(Card, telemetry columns, ExerciseRun) for a recording."""
    csv_path = Path(csv_path)
    if not csv_path.is_file():
        raise ReportError(f"{csv_path}: no such file")
    try:
        data = read_telemetry(csv_path)
        events = read_events(csv_path)
    except (ValueError, UnicodeDecodeError) as exc:
        raise ReportError(f"{csv_path}: not a telemetry file: {exc}") from None
    missing = [c for c in (TIME_COLUMN, "x", "y", "z", "psi", "u", "v", "w", "V1", "V2", "V3", "V4",
                           "depth_ref", "heading_ref", "heading_hold", "current_speed",
                           "current_alpha", "current_beta") if c not in data]
    if missing:
        raise ReportError(f"{csv_path}: telemetry lacks column(s) {', '.join(missing)}")
    if len(data[TIME_COLUMN]) == 0:
        raise ReportError(f"{csv_path}: no rows")
    warnings = []
    recorded, digest = None, None
    for _, kind, text in events:
        if kind == "start":
            recorded, digest = _parse_start(text)
            break
    path = scenario_path or recorded
    if path is None:
        raise ReportError(f"{csv_path}: the recording names no scenario (no start event); give --scenario")
    path = shipped(path)        # recorded in a checkout: scenarios/... is the shipped file
    try:
        sc = load_scenario(path)
    except ScenarioError as exc:
        raise ReportError(str(exc).splitlines()[0]) from None
    if scenario_path is None and digest not in (None, "-") and \
            hashlib.sha256(path.read_bytes()).hexdigest()[:12] != digest:
        warnings.append(f"{path} changed since the recording (sha256 {digest}...): judged by the file as it is now")
    run = ExerciseRun(sc)
    judged = []
    # a rewind sent the run back to a checkpoint: from there the recording goes on with the
    # judge as it was at that time (the runner restores it with the FMU state)
    checkpoints = {_rewind_target(text) for _, kind, text in events if kind == "rewind"} - {None}
    saved: dict[float, ExerciseRun] = {}
    previous = None
    for s in samples(data):
        t = s[TIME_COLUMN]
        if previous is not None and t < previous - 1e-9:
            back = max((c for c in saved if c <= t + 1e-9), default=None)
            if back is None:
                raise ReportError(f"{csv_path}: the time steps back to t = {t:g} s, "
                                  "but no rewind event names a checkpoint before it")
            run = saved[back].snapshot()
            judged = [e for e in judged if e[0] <= back + 1e-9]
        judged += [(t, kind, text) for kind, text in run.update(dict(s, t=t))]
        hit = next((c for c in checkpoints if abs(c - t) < 1e-6), None)
        if hit is not None:
            saved[hit] = run.snapshot()
        previous = t
    rewinds = sum(1 for _, kind, _ in events if kind == "rewind")
    if rewinds:
        warnings.append(f"rewound to a checkpoint {rewinds} time(s): judged as flown after the last rewind")
    recovered = [t for t, kind, _ in events if kind == "recover"]
    if recovered:
        warnings.append(f"interrupted and resumed from a checkpoint (kaxan run --resume) at t = "
                        f"{', '.join(f'{t:.2f}' for t in recovered)} s")
    session = [e for e in events if e[1] in SESSION_KINDS]
    merged = sorted(session + judged, key=lambda e: e[0])
    duration = float(data[TIME_COLUMN][-1] - data[TIME_COLUMN][0])
    if sc.exercise is None:
        result, reason, sc_score = "FREE FLIGHT", "", None
    else:
        result = {"passed": "PASS", "failed": "FAIL"}.get(run.state, "INCOMPLETE")
        reason = run.reason or ("the recording ends before the exercise did" if run.state == "running" else "")
        sc_score = score(sc.exercise, run.metric_values(), run.state == "passed")
    card = Card(name=sc.name, scenario=str(path), telemetry=str(csv_path), result=result, reason=reason,
                duration=duration, score=sc_score, events=merged, warnings=warnings)
    return card, data, run


def build_card(csv_path, scenario_path=None, out_dir=None, files: bool = True) -> Card:
    """Judge a recording and (``files``) write its PNG and HTML pages; returns the card."""
    card, data, run = judge(csv_path, scenario_path)
    if files:
        from ..common.outputs import write_atomic, writable_dir

        stem = Path(csv_path).stem
        out = writable_dir(Path(out_dir) if out_dir else Path(csv_path).parent)
        png = out / f"{stem}_report.png"
        page = out / f"{stem}_report.html"
        inputs = {"the telemetry": csv_path, "--scenario": scenario_path}
        plot_card(card, data, run, png, inputs)
        write_atomic(page, card_html(card, png), inputs)
        card.files = [str(png), str(page)]
    return card


# -- figures ------------------------------------------------------------------------------------
LABEL_POINTS = 6.5      # font size of the event labels over the depth plot


def _mark_events(ax, events):
    for t, kind, text in events:
        if kind in ("start",):
            continue
        color = EVENT_COLORS.get(kind, "#777777")
        ax.axvline(t, color=color, lw=0.9, alpha=0.8, ls="--" if kind in ("pause", "resume", "hold") else "-")


def _label_events(ax, events, ymax_frac=0.97) -> None:
    """The kinds of the events over ``ax``, one vertical label per group of events closer
    than a label's width on the drawn axis (the objective, the last gate and "pass" of the
    same step were three labels on top of each other): "gate, objective, pass".  Call it
    when the figure's layout is final."""
    marks = sorted(((t, kind) for t, kind, _ in events if kind != "start"), key=lambda e: e[0])
    if not marks:
        return
    fig = ax.figure
    width = LABEL_POINTS * fig.dpi / 72.0 * 1.4          # px across a rotated line of text
    x_px = ax.transData.transform([(t, 0.0) for t, _ in marks])[:, 0]
    groups: list[list] = []
    for (t, kind), x in zip(marks, x_px):
        if groups and x - groups[-1][0] < width:
            if kind not in groups[-1][2]:
                groups[-1][2].append(kind)
        else:
            groups.append([x, t, [kind]])
    for _, t, kinds in groups:
        ax.text(t, ymax_frac, " " + ", ".join(kinds), transform=ax.get_xaxis_transform(), rotation=90,
                va="top", ha="left", fontsize=LABEL_POINTS, color=EVENT_COLORS.get(kinds[0], "#777777"))


def plot_card(card, data, run, path, inputs: dict | None = None) -> None:
    """The card's figure (:func:`card_figure`) written to ``path``."""
    import matplotlib.pyplot as plt

    from ..common.outputs import save_figure

    fig = card_figure(card, data, run)
    try:
        save_figure(fig, path, inputs)       # atomic, the outputs' file mode, never over an input
    finally:
        plt.close(fig)


def card_figure(card, data, run):
    """The report card's figure: depth, heading and voltages over time with the events
    marked (and labelled over the depth), and the track in plan view."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    t = data[TIME_COLUMN]
    fig = plt.figure(figsize=(12, 8.5), dpi=100)
    gs = fig.add_gridspec(3, 2, width_ratios=(1.6, 1))
    title = f"{card.name}: {card.result}"
    if card.score is not None:
        title += f", score {card.score.text()}"
    fig.suptitle(title, fontsize=13)
    ev = card.events
    ax = fig.add_subplot(gs[0, 0])
    ax.plot(t, data["z"], label="depth z", color="#08519c")
    ax.plot(t, data["depth_ref"], label="set-point Z_d", color="#6baed6", ls="--")
    seabed = run.env.seabed_depth
    ax.axhline(seabed, color="#a6761d", lw=2, label=f"seabed {seabed:g} m")
    for o in run.objectives:
        if o.kind == "hold_depth":
            ax.axhspan(o.depth - o.tol, o.depth + o.tol, color="#1a9850", alpha=0.15, label="target band")
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")
    ax.legend(fontsize=7, loc="lower right")
    _mark_events(ax, ev)
    ax = fig.add_subplot(gs[1, 0], sharex=fig.axes[0])
    # wrapped headings, on the branch (0..360 or -180..180) that the run crosses least often
    compass = np.degrees(np.mod(data["psi"], 2 * np.pi))
    signed = (compass + 180.0) % 360.0 - 180.0
    crossings = lambda y: int((np.abs(np.diff(y)) > 180).sum())  # noqa: E731
    low = 0.0 if crossings(compass) <= crossings(signed) else -180.0
    for name, label, style in (("psi", "heading psi", "-"), ("heading_ref", "set-point psi_d", "--")):
        y = (np.degrees(np.asarray(data[name], float)) - low) % 360.0 + low
        y[1:][np.abs(np.diff(y)) > 180] = np.nan        # no line across the wrap
        ax.plot(t, y, ls=style, label=label)
    ax.set_ylim(low, low + 360)
    ax.set_yticks(np.arange(low, low + 361, 90))
    ax.set_ylabel("heading [°]")
    ax.legend(fontsize=7, loc="lower right")
    _mark_events(ax, ev)
    ax = fig.add_subplot(gs[2, 0], sharex=fig.axes[0])
    for i in range(1, 5):
        ax.plot(t, data[f"V{i}"], lw=0.9, label=f"V{i}")
    ax.set_ylim(-5.5, 5.5)
    ax.set_ylabel("applied voltage [V]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    _mark_events(ax, ev)
    # plan view: east to the right, north up (NED x north, y east)
    ax = fig.add_subplot(gs[:, 1])
    ax.plot(data["y"], data["x"], color="#08519c", lw=1.2, label="track")
    ax.plot(data["y"][:1], data["x"][:1], "o", color="#08519c", label="start")
    if run.path and len(run.path) > 1:
        px, py = zip(*run.path)
        ax.plot(py, px, color="#999999", ls=":", label="reference path")
    for o in run.objectives:
        if o.kind == "gates":
            for k, g in enumerate(o.gates, start=1):
                dx, dy = -math.sin(g.heading) * g.width / 2, math.cos(g.heading) * g.width / 2
                ax.plot([g.y - dy, g.y + dy], [g.x - dx, g.x + dx], color="#4575b4", lw=3)
                ax.annotate(f"{k}", (g.y, g.x), fontsize=8, color="#4575b4")
        target = o.target()
        if target is not None and target[0] is not None:
            ax.plot(target[1], target[0], "x", color="#d73027", ms=9, mew=2)
    for lx, ly in run.env.legs:
        ax.add_patch(plt.Circle((ly, lx), run.env.leg_radius, color="#555555"))
    tx = data[TIME_COLUMN]
    for te, kind, text in ev:
        if kind in ("start", "pause", "resume"):
            continue
        k = min(int(np.searchsorted(tx, te)), len(tx) - 1)
        ax.plot(data["y"][k], data["x"][k], "o", ms=5, color=EVENT_COLORS.get(kind, "#777777"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    _label_events(fig.axes[0], ev)
    return fig


def card_html(card: Card, png: Path) -> str:
    e = html.escape
    img = base64.b64encode(Path(png).read_bytes()).decode("ascii")
    color = {"PASS": "#1a9850", "FAIL": "#d73027"}.get(card.result, "#555555")
    rows = ""
    if card.score is not None:
        for term in card.score.terms:
            rows += (f"<tr><td>{e(term.name)}</td><td>{e(term.value_text())}</td>"
                     f"<td>{term.points:.1f} / {term.max_points:.0f}</td><td>{term.good:g}</td><td>{term.bad:g}</td></tr>")
    events = "".join(f"<tr><td>{t:.2f} s</td><td style='color:{EVENT_COLORS.get(k, '#777')}'>{e(k)}</td>"
                     f"<td>{e(x)}</td></tr>" for t, k, x in card.events)
    score = "" if card.score is None else (
        f"<h2>Score {e(card.score.text())}{'' if card.score.counted else ' (not counted: not passed)'}</h2>"
        "<table><tr><th>term</th><th>value</th><th>points</th><th>full at</th><th>none at</th></tr>"
        f"{rows}</table>")
    warn = "".join(f"<p class=warn>{e(w)}</p>" for w in card.warnings)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(card.name)}: {e(card.result)}</title>
<style>body{{font-family:sans-serif;max-width:1250px;margin:1em auto;color:#222}}
table{{border-collapse:collapse;margin:.5em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left}}
.result{{font-size:1.6em;font-weight:bold;color:{color}}}.warn{{color:#b35806}}</style></head><body>
<h1>{e(card.name)}</h1>
<p class=result>{e(card.result)}</p><p>{e(card.reason)}</p>
<p>{card.duration:.1f} s simulated &middot; scenario <code>{e(card.scenario)}</code> &middot;
telemetry <code>{e(card.telemetry)}</code></p>{warn}
{score}
<h2>Flight</h2><img src="data:image/png;base64,{img}" alt="depth, heading, voltages and track" width="1200">
<h2>Events</h2><table><tr><th>time</th><th>kind</th><th>what</th></tr>{events}</table>
</body></html>
"""


# -- the verb -------------------------------------------------------------------------------------
def add_arguments(p) -> None:
    import argparse
    p.description = (__doc__ or "").split("\n\n")[0]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:\n" + "\n".join(line[4:] for line in (__doc__ or "").split("::", 1)[1]
                                          .split("\n\n")[1].splitlines())
    p.add_argument("telemetry", type=path(), metavar="RUN.csv", help="a `kaxan run` telemetry CSV")
    p.add_argument("--scenario", type=input_path, metavar="TOML", help="judge by this exercise instead of the recorded one")
    p.add_argument("--out", type=path(), metavar="DIR", help="write the PNG/HTML here (default: beside the CSV)")
    p.add_argument("--no-files", action="store_true", help="print the card only")


def main(args) -> int:
    card = build_card(args.telemetry, args.scenario, args.out, files=not args.no_files)  # ReportError: 2
    print(card.text())
    return 0
