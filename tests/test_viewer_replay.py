"""Replay of a telemetry CSV, the `kaxan view` headless CLI, models and the bench hook."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from kaxan.runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, StateMessage


def write_run(path, n=101, dt=0.05, wrap=False):
    """A synthetic run written with the runner's own telemetry writer."""
    from kaxan.runner.formats.telemetry import TelemetryWriter
    with TelemetryWriter(path) as tel:
        for k in range(n):
            t = k * dt
            psi = 0.4 + 0.1 * t
            if wrap:
                psi = math.remainder(3.0 + 0.5 * t, 2 * math.pi)
            tel.write({"time": t, "x": 0.2 * t, "y": -0.1 * t, "z": 5.0 + 0.3 * t, "phi": 0.01 * t, "theta": -0.02 * t,
                       "psi": psi, "u": 0.2, "V1": 2.5, "V2": 2.5, "V3": -1.0 + 0.2 * t, "V4": 0.5,
                       "depth_ref": 6.0, "heading_ref": 0.7, "depth_hold": k >= 40, "heading_hold": k >= 70,
                       "camera_angle": 45.0 + 2.0 * t, "camera_height": -3.0 + 0.1 * t, "wall_time": 100.0 + t})
    return path


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def f32(text) -> float:
    """A CSV value as the replay keeps it (signals as float32, see viewer/replay.py)."""
    return float(np.float32(float(text)))


def test_replay_rows_exact_and_interpolated(tmp_path):
    from kaxan.viewer.replay import Replay
    path = write_run(tmp_path / "run.csv")
    run = Replay.load(path)
    rows = read_rows(path)
    assert run.rows == len(rows) and run.start == 0.0 and run.end == pytest.approx(5.0)
    for i in (0, 17, 40, 69, 70, 100):
        row = rows[i]
        m = run.at(float(row["time"]))
        assert m.t == float(row["time"])                       # time is kept exactly (float64)
        assert m.eta == tuple(f32(row[k]) for k in ("x", "y", "z", "phi", "theta", "psi"))
        assert m.voltages == tuple(f32(row[f"V{k}"]) for k in range(1, 5))
        assert (m.depth_ref, m.heading_ref) == (f32(row["depth_ref"]), f32(row["heading_ref"]))
        assert m.camera_angle == f32(row["camera_angle"]) and m.camera_height == f32(row["camera_height"])
        assert bool(m.flags & FLAG_DEPTH_HOLD) == (row["depth_hold"] == "1")
        assert bool(m.flags & FLAG_HEADING_HOLD) == (row["heading_hold"] == "1")
    # half-way between rows 10 and 11: the mean; the hold switch steps, it is not blended
    m = run.at(0.525)
    assert m.eta[0] == pytest.approx(0.5 * (f32(rows[10]["x"]) + f32(rows[11]["x"])), abs=1e-12)
    assert run.at(1.99).flags & FLAG_DEPTH_HOLD == 0 and run.at(2.0).flags & FLAG_DEPTH_HOLD
    assert run.at(-5.0).t == 0.0 and run.at(99.0).t == pytest.approx(5.0)   # clamped to the run


def test_replay_unwraps_heading(tmp_path):
    from kaxan.viewer.replay import Replay
    run = Replay.load(write_run(tmp_path / "wrap.csv", wrap=True))
    for t in np.arange(0.0, 5.0, 0.0371):
        expected = 3.0 + 0.5 * t         # the heading went through +-pi; never the long way round
        # float32 keeps ~7 digits: 1e-6 rad; the long way round would be off by ~pi
        assert math.remainder(run.at(t).eta[5] - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def test_replay_errors_name_the_problem(tmp_path):
    from kaxan.viewer.replay import Replay, ReplayError
    with pytest.raises(ReplayError, match="missing.csv: no such file$"):
        Replay.load(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x,y\n0,1,2\n")
    with pytest.raises(ReplayError, match="lacks column\\(s\\) z, phi, theta, psi$"):
        Replay.load(bad)
    bad.write_text("t,x,y,z,phi,theta,psi\n0,1,2,3,0,0,0\n")   # the time column is 'time' (FMI name)
    with pytest.raises(ReplayError, match="lacks column\\(s\\) time$"):
        Replay.load(bad)


@pytest.mark.parametrize("cell", ["nan", "", "inf"])
@pytest.mark.parametrize("how", ["--screenshot", "window"])
def test_a_row_without_a_finite_time_is_named_by_file_and_line(tmp_path, capsys, cell, how, monkeypatch):
    """A CSV with NaN rows said 'cannot convert float NaN to integer' (no file, no row): the
    telemetry reader, which every reader of a recording uses, names the file and the line."""
    from kaxan.runner.cli import main
    from kaxan.runner.formats.telemetry import read_telemetry
    run = write_run(tmp_path / "run.csv")
    lines = run.read_text().splitlines(keepends=True)
    cells = lines[12].split(",")
    cells[0] = cell
    (tmp_path / "nan.csv").write_text("".join(lines[:12]) + ",".join(cells) + "".join(lines[13:]))
    bad = tmp_path / "nan.csv"
    with pytest.raises(ValueError, match=r"nan.csv: line 13 \(row 12\): time is "):
        read_telemetry(bad)
    argv = ["view", "--replay", str(bad)] + (["--screenshot", str(tmp_path / "x.png"), "--size", "64x64"]
                                              if how == "--screenshot" else [])
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")       # the window: the file is read first
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kaxan view: {bad}: line 13 (row 12): time is ") and err.count("\n") == 1, err
    assert not (tmp_path / "x.png").exists()
    assert main(["plot", str(bad), "--out", str(tmp_path / "plots")]) == 2
    assert "nan.csv: line 13" in capsys.readouterr().err


@pytest.mark.parametrize("at,status", [("1e308", 2), ("-1", 2), ("5.01", 2), ("5.0", 0), ("0", 0)])
def test_at_must_lie_in_the_recording(tmp_path, capsys, at, status):
    """`--at 1e308` was an internal error (exit 70): the HUD's timeline overflowed."""
    from kaxan.runner.cli import main
    run = write_run(tmp_path / "run.csv")               # t = 0 .. 5 s
    assert main(["view", "--replay", str(run), "--screenshot", str(tmp_path / "x.png"), "--size", "64x64",
                 "--at", at]) == status
    err = capsys.readouterr().err
    if status:
        assert err.startswith("kaxan view: ") and "--at" in err and err.count("\n") == 1, err
        assert not (tmp_path / "x.png").exists()


def test_replay_source_pause_speed_seek(tmp_path):
    from kaxan.viewer.replay import Replay, ReplaySource
    src = ReplaySource(Replay.load(write_run(tmp_path / "run.csv")), speed=2.0)
    src.update(10.0)
    src.update(11.0)
    assert src.state(11.0).t == pytest.approx(2.0)
    src.toggle_pause()
    src.update(12.0)
    assert src.state(12.0).t == pytest.approx(2.0)
    src.toggle_pause()
    src.faster(1)
    assert src.speed == 4.0
    src.seek(-10)
    assert src.sim_time == 0.0
    src.update(20.0)
    assert src.sim_time == pytest.approx(5.0)   # 8 s x 4 clamped at the end of the run


def test_replay_frame_matches_csv_row(tmp_path, ctx):
    """The replay frame at T is the frame of that CSV row's state (built here from the raw CSV)."""
    from kaxan.viewer.hud import HudInfo
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.replay import Replay
    path = write_run(tmp_path / "run.csv")
    row = read_rows(path)[73]
    T = float(row["time"])
    f = lambda k: float(row[k])  # noqa: E731
    direct = StateMessage(t=T, eta=tuple(f(k) for k in ("x", "y", "z", "phi", "theta", "psi")),
                          nu=(f("u"), 0.0, 0.0, 0.0, 0.0, 0.0), voltages=tuple(f(f"V{k}") for k in range(1, 5)),
                          depth_ref=f("depth_ref"), heading_ref=f("heading_ref"), camera_angle=f("camera_angle"),
                          camera_height=f("camera_height"), flags=FLAG_DEPTH_HOLD | FLAG_HEADING_HOLD)
    off = Offscreen((200, 120), ctx=ctx)
    images = []
    for msg in (Replay.load(path).at(T), direct):
        for mode in ("orbit", "front"):
            off.draw(msg, ViewSettings(mode=mode), HudInfo(state=msg, link="R", link_ok=True))
            images.append(off.pixels().copy())
    off.fbo.release()
    assert np.array_equal(images[0], images[2]) and np.array_equal(images[1], images[3])
    assert not np.array_equal(images[0], images[1])


@pytest.mark.slow
def test_cli_screenshots(tmp_path, ctx):
    from kaxan.runner.cli import main
    run = write_run(tmp_path / "run.csv")
    out = tmp_path / "a.png"
    assert main(["view", "--screenshot", str(out), "--replay", str(run), "--at", "2.5", "--size", "160x90"]) == 0
    from PIL import Image
    assert Image.open(out).size == (160, 90)
    out2 = tmp_path / "b.png"
    assert main(["view", "--screenshot", str(out2), "--state", "x=1,z=6,psi=30deg,depth_hold=1",
                 "--view", "split", "--size", "160x90", "--platform"]) == 0
    assert out2.exists()
    from kaxan.viewer.view import screenshots
    paths = screenshots(tmp_path / "shots", size=(128, 72))
    assert sorted(p.name for p in paths) == sorted(f"{m}_{d}.png" for m in ("orbit", "front", "split")
                                                   for d in ("shallow", "deep"))
    mean = {p.stem: np.asarray(Image.open(p), float).mean() for p in paths}
    assert mean["front_deep"] < mean["front_shallow"] and mean["orbit_deep"] < mean["orbit_shallow"]


def test_cli_bad_input_is_a_clear_error(tmp_path, capsys):
    from kaxan.runner.cli import main
    assert main(["view", "--screenshot", str(tmp_path / "x.png"), "--state", "x=1,warp=9"]) == 2
    assert "unknown key 'warp'" in capsys.readouterr().err
    assert main(["view", "--screenshot", str(tmp_path / "x.png"), "--replay", str(tmp_path / "no.csv")]) == 2
    assert "no.csv: no such file" in capsys.readouterr().err
    assert main(["view", "--listen", "nohost"]) == 2       # argparse's error, as a status
    assert "expected HOST:PORT" in capsys.readouterr().err
    # kaxan.runner.formats.stream.parse_host_port: ports 1..65535
    assert main(["view", "--listen", "127.0.0.1:0"]) == 2
    assert "out of range 1..65535" in capsys.readouterr().err
    from kaxan.viewer.view import build_parser
    assert build_parser().parse_args(["--listen", "0.0.0.0:47801"]).listen == ("0.0.0.0", 47801)


def test_parse_state_units():
    from kaxan.viewer.view import parse_state
    m = parse_state("x=1.5,psi=90deg,heading_hold=1,V3=-2")
    assert m.eta == (1.5, 0.0, 0.0, 0.0, 0.0, math.pi / 2)
    assert m.flags == FLAG_HEADING_HOLD and m.voltages == (0.0, 0.0, -2.0, 0.0)
    with pytest.raises(ValueError, match="not an angle"):
        parse_state("z=3deg")


def test_bench_orbit_fps(ctx):
    import inspect
    import time

    from kaxan.viewer.bench import orbit_fps
    fps = orbit_fps(frames=4, size=(96, 54))
    assert type(fps) is float and fps > 0 and math.isfinite(fps)
    t0 = time.perf_counter()                      # the time budget ends a long run early
    fps = orbit_fps(frames=10 ** 6, size=(96, 54), max_seconds=0.3)
    assert type(fps) is float and fps > 0 and time.perf_counter() - t0 < 10
    assert "ctx" not in inspect.signature(orbit_fps).parameters   # `kaxan bench` calls it bare


def test_models_are_generated_and_match_the_fmu(tmp_path):
    """The committed OBJ files are what make_models.py writes; thrusters where the FMU has them
    (parameters r1x..r4z, fmus/KaxanROV.md)."""
    import importlib.util
    from pathlib import Path

    from kaxan.viewer.objloader import load_obj
    assets = Path(__file__).resolve().parent.parent / "viewer" / "assets"
    spec = importlib.util.spec_from_file_location("make_models", assets / "make_models.py")
    mm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mm)
    for p in mm.main(tmp_path):
        assert p.read_text() == (assets / p.name).read_text(), f"{p.name} is stale: rerun make_models.py"
    frame = load_obj(assets / "rov_frame.obj")
    lo, hi = frame.positions.min(0), frame.positions.max(0)
    assert np.allclose(hi - lo, (1.1, 0.65, 0.5), atol=1e-4)          # thesis §2.5 dimensions
    thr = load_obj(assets / "rov_thrusters.obj").positions
    from kaxan.runner.thesis.reference_model import parameters_from_fmu
    params = parameters_from_fmu(str(Path(__file__).resolve().parent.parent / "fmus" / "KaxanROV.fmu"))
    fmu_positions = [(params[f"r{i}x"], params[f"r{i}y"], params[f"r{i}z"]) for i in range(1, 5)]
    for r in fmu_positions:   # a closed cylinder is centred on each thruster position (to 1 cm)
        near = thr[np.linalg.norm(thr - np.array(r), axis=1) < 0.125]
        assert len(near) > 50 and np.allclose(near.mean(axis=0), r, atol=0.01)


def test_objloader_faces_and_errors():
    from kaxan.viewer.objloader import ObjError, parse_obj
    text = """# a unit square as one quad, no normals (computed), and a triangle with v//vn, negative indices
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vn 0 0 -1
f 1 2 3 4
f -4//1 -3//1 -2//1
"""
    m = parse_obj(text)
    assert m.triangles == 3
    assert np.allclose(m.normals[:6], (0, 0, 1))        # right-hand rule for the quad
    assert np.allclose(m.normals[6:], (0, 0, -1))       # the given normal
    with pytest.raises(ObjError, match=r"<obj>:2: index 9 out of range"):
        parse_obj("v 0 0 0\nf 1 1 9\n")
    with pytest.raises(ObjError, match=":1:"):
        parse_obj("v 0 zero 0\n")


def test_scenario_viewer_section(tmp_path, capsys):
    """--scenario: the [viewer] section as kaxan.runner.formats.scenario reads it; options override it."""
    from kaxan.runner.cli import main
    from kaxan.viewer.view import build_parser, scene_config
    sc = tmp_path / "s.toml"
    sc.write_text('[scenario]\nname = "x"\n[viewer]\nplatform = true\nplatform_x = 5.0\nseabed_depth = 42\n')
    cfg = scene_config(build_parser().parse_args(["--scenario", str(sc)]))
    assert cfg.platform and cfg.platform_position == (5.0, 8.0) and cfg.seabed_depth == 42.0
    cfg = scene_config(build_parser().parse_args(["--scenario", str(sc), "--seabed", "30"]))
    assert cfg.seabed_depth == 30.0
    sc.write_text("[viewer]\nplatfrom = true\n")
    with pytest.raises(ValueError, match=r"s\.toml: \[viewer\] platfrom: unknown key"):
        scene_config(build_parser().parse_args(["--scenario", str(sc)]))
    cfg = scene_config(build_parser().parse_args([]))
    from conftest import REPO
    from fmpy import read_model_description          # the default site is the FMU's (issue 22)
    starts = {v.name: v.start for v in read_model_description(str(REPO / "fmus" / "KaxanROV.fmu")).modelVariables}
    assert not cfg.platform and cfg.seabed_depth == float(starts["seabed_depth"])
    # through the CLI: a clear error naming file and key, exit status 2
    sc.write_text("[viewer]\nseabed_depth = true\n")
    assert main(["view", "--screenshot", str(tmp_path / "x.png"), "--scenario", str(sc)]) == 2
    assert f"{sc}: [viewer] seabed_depth: expected a number" in capsys.readouterr().err
