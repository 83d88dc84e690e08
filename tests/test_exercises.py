"""The six shipped exercises flown by scripted pads through the real FMU: a good pilot passes
each, a bad one fails it; the card rebuilt from the recording is the live one, every time.

The pad scripts (scenarios/pad-scripts/exercises/) are timed pad events replayed through
pygame's event queue and the xbox360 mapping, as a real pad would be; what passes or fails
is judged by the exercise's own criteria (objectives, time limit, contacts, area).
"""
from __future__ import annotations

import re

import pytest

from kaxan.runner import cli
from kaxan.runner.formats.scenario import load_scenario
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from runner_helpers import REPO, require_kaxan_fmu

EXERCISES = REPO / "scenarios" / "exercises"
SCRIPTS = REPO / "scenarios" / "pad-scripts" / "exercises"
NAMES = sorted(p.stem for p in EXERCISES.glob("*.toml"))


def fly(name, quality, tmp_path, capsys):
    fmu = require_kaxan_fmu()
    csv = tmp_path / f"{name}-{quality}.csv"
    rc = cli.main(["run", "--fmu", str(fmu), "--scenario", str(EXERCISES / f"{name}.toml"), "--headless",
                   "--speed", "0", "--no-stream", "--no-card", "--quiet", "--telemetry", str(csv),
                   "--pad-script", str(SCRIPTS / f"{name}-{quality}.toml")])
    out = capsys.readouterr().out
    assert rc == 0, out
    card = out[out.index("REPORT CARD"):]
    result = re.search(r"^result: (\w+)", card, re.M).group(1)
    score = float(re.search(r"^score:\s+([\d.]+) /", card, re.M).group(1))
    return result, score, card, csv


def test_six_exercises_are_shipped_with_briefings_and_both_scripts():
    kinds = set()
    assert len(NAMES) >= 6
    for name in NAMES:
        sc = load_scenario(EXERCISES / f"{name}.toml")
        assert sc.exercise is not None and len(sc.exercise.briefing) > 100
        assert sc.exercise.time_limit > 0 and sc.exercise.score
        kinds |= {o.type for o in sc.exercise.objectives}
        assert (SCRIPTS / f"{name}-good.toml").is_file() and (SCRIPTS / f"{name}-bad.toml").is_file()
    assert kinds >= {"hold_depth", "gates", "station_keep", "circle", "land", "reach"}
    station = load_scenario(EXERCISES / "03-station-keeping.toml")
    assert max(change.get("speed", 0.0) for _, change in station.schedule) == pytest.approx(0.3)
    home = load_scenario(EXERCISES / "06-return-home-thruster-failed.toml")
    assert [f.thruster for f in home.exercise.faults] == [1]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_good_pilot_passes_and_bad_pilot_fails(name, tmp_path, capsys):
    result, score, card, csv = fly(name, "good", tmp_path, capsys)
    assert result == "PASS", card
    assert score > 50.0, card
    events = read_events(csv)
    kinds = [k for _, k, _ in events]
    assert kinds[0] == "start" and "objective" in kinds and kinds[-1] == "pass"
    result, score, card, _ = fly(name, "bad", tmp_path, capsys)
    assert result == "FAIL", card
    assert score == 0.0


@pytest.mark.slow
def test_the_card_is_rebuilt_from_the_recording_exactly(tmp_path, capsys):
    """Live card == `kaxan report RUN.csv` (twice); the events in the telemetry are the judged ones."""
    _, _, live, csv = fly("02-gates", "good", tmp_path, capsys)
    outs = []
    for _ in range(2):
        assert cli.main(["report", str(csv), "--no-files"]) == 0
        outs.append(capsys.readouterr().out)
    assert outs[0] == outs[1]
    strip = lambda text: [ln for ln in text[text.index("REPORT CARD"):].splitlines()  # noqa: E731
                          if not ln.startswith(("telemetry:", "card:"))]
    assert strip(outs[0]) == strip(live)
    assert "gate 4 passed" in outs[0]
    from kaxan.runner.training.report import judge
    card, data, run = judge(csv)
    judged = [(round(t, 9), k, x) for t, k, x in card.events if k != "start"]
    recorded = [(round(t, 9), k, x) for t, k, x in read_events(csv) if k != "start"]
    assert judged == recorded
    _labels_do_not_overlap(card, data, run)
    # the fault exercise: the failed thruster gives no thrust whatever the stick says (the FMU's
    # fault input thruster1_efficiency = 0; an FMU without fault inputs gets V1_cmd = 0 V instead)
    _, _, _, csv6 = fly("06-return-home-thruster-failed", "bad", tmp_path, capsys)
    d = read_telemetry(csv6)
    assert set(d["thruster1_efficiency"]) == {0.0} and set(d["thruster2_efficiency"]) == {1.0}
    assert set(d["F1"]) == {0.0} and d["V1_cmd"].max() == pytest.approx(5.0)
    assert d["V2"].max() == pytest.approx(5.0) and d["F2"].max() > 20.0


def _labels_do_not_overlap(card, data, run):
    """The event labels over the card's depth plot, as drawn: no two overlap (the last gate,
    the objective and "pass" of exercise 02 are one step apart and were three labels on top
    of each other); every event kind is still named."""
    import matplotlib.pyplot as plt

    from kaxan.runner.training.report import card_figure

    fig = card_figure(card, data, run)
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        labels = [(t.get_text(), t.get_window_extent(renderer)) for t in fig.axes[0].texts]
        assert len(labels) >= 2
        for i, (a, ra) in enumerate(labels):
            for b, rb in labels[i + 1:]:
                assert not ra.overlaps(rb), f"{a!r} overlaps {b!r}"
        named = {k.strip() for text, _ in labels for k in text.split(",")}
        assert named == {k for _, k, _ in card.events if k != "start"}
    finally:
        plt.close(fig)


def test_report_of_a_bad_file_is_one_line_and_exit_2(tmp_path, capsys):
    assert cli.main(["report", str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.csv" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x\n0,1\n")
    assert cli.main(["report", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lacks column" in err


def _pilot_tool():
    import importlib.machinery
    import importlib.util

    loader = importlib.machinery.SourceFileLoader("exercise_pilot", str(REPO / "tools" / "exercise-pilot"))
    spec = importlib.util.spec_from_loader("exercise_pilot", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def test_the_pilot_tool_writes_raw_axes_the_mapping_reads_back(capsys):
    """tools/exercise-pilot (which made the 04 good script) decides stick fractions and writes raw
    pad axes; through the xbox360 mapping's dead zone they come back as those fractions, to the
    script's 0.01 rounding.  An exercise it has no autopilot for is one line and exit 2."""
    from kaxan.runner.controls.gamepad import apply_deadzone, load_mapping

    tool = _pilot_tool()
    dz = load_mapping("xbox360").deadzone
    assert tool.raw_axis(0.0, dz) == 0.0
    for fraction in (-1.0, -0.8, -0.31, 0.02, 0.5, 0.97, 1.0):
        raw = tool.raw_axis(fraction, dz)
        assert abs(raw) > dz and apply_deadzone(raw, dz) == pytest.approx(fraction, abs=0.006)
    assert "generated by `tools/exercise-pilot 04`" in (SCRIPTS / "04-circle-platform-leg-good.toml").read_text()
    assert tool.main(["01", "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no autopilot" in err
