"""The forward-looking imaging sonar (issue 25): its fan shows the platform's legs and the seabed
where geometry says a real sonar would.

References are independent geometry in numpy: the sonar head on the bow (body (0.55, 0, -0.15) m),
tilted 15° down with a 20° vertical aperture; a vertical leg of radius 0.6 m at horizontal
distance D from the head first echoes at the slant range D - 0.6 seen at the fan's shallowest
depression, (D - 0.6) / cos 5°, and at its azimuth; a flat seabed h below the head first echoes at
h / sin(depression of the fan's lower edge); behind a leg its acoustic shadow.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from kaxan.runner.thesis.reference_model import Rzyx

HEAD = np.array([0.55, 0.0, -0.15])      # the sonar head, body frame (viewer/sonar.py SONAR_POSITION)
TILT, APERTURE, FOV, RANGE = 15.0, 20.0, 90.0, 30.0
PLATFORM = (20.0, 8.0)
LEGS = [(PLATFORM[0] + dx, PLATFORM[1] + dy) for dx, dy in ((-6, -6), (6, -6), (6, 6), (-6, 6))]
RADIUS = 0.6
SEABED = 20.0


@pytest.fixture(scope="module")
def offscreen(ctx):
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.scene import SceneConfig

    off = Offscreen((1280, 720), SceneConfig(seabed_depth=SEABED, platform=True, platform_position=PLATFORM),
                    ctx=ctx)
    yield off
    off.frame.sonar.release()
    off.fbo.release()


def _ping(off, eta):
    from kaxan.runner.formats.stream import StateMessage
    from kaxan.viewer.render import ViewSettings

    msg = StateMessage(eta=tuple(eta))
    off.draw(msg, ViewSettings(mode="sonar"), hud=False)
    sonar = off.frame.sonar
    return sonar, sonar.read_sum(), sonar.read_image()


def _bins(sonar):
    c = sonar.config
    ranges = (np.arange(c.bins) + 0.5) / c.bins * c.range
    bearings = ((np.arange(c.beams) + 0.5) / c.beams * 2 - 1) * c.fov / 2
    return ranges, bearings


def _head(eta):
    return np.asarray(eta[:3]) + Rzyx(*eta[3:6]) @ HEAD


def test_the_legs_echo_at_their_range_and_bearing_and_shadow_what_is_behind(offscreen):
    eta = (2.0, 20.0, 16.0, 0.0, 0.0, 0.0)            # heading north, the platform ahead to port
    sonar, energy, _ = _ping(offscreen, eta)
    ranges, bearings = _bins(sonar)
    head = _head(eta)
    dr, db = ranges[1] - ranges[0], bearings[1] - bearings[0]
    seen = 0
    for lx, ly in LEGS:
        d = math.hypot(lx - head[0], ly - head[1])
        azimuth = math.degrees(math.atan2(ly - head[1], lx - head[0]))
        first = (d - RADIUS) / math.cos(math.radians(TILT - APERTURE / 2))
        if first > RANGE or abs(azimuth) > FOV / 2:
            continue
        beam = int(np.argmin(np.abs(bearings - azimuth)))
        column = energy[:, max(beam - 2, 0):beam + 3].max(axis=1)
        strong = np.nonzero(column > 0.3 * column.max())[0]
        shadowed = any(abs(math.degrees(math.atan2(oy - head[1], ox - head[0])) - azimuth) < 3
                       and math.hypot(ox - head[0], oy - head[1]) < d for ox, oy in LEGS)
        if shadowed:                    # behind a nearer leg: no echo of it at its range
            near = np.abs(ranges - first) < 1.0
            assert column[near].max() < 0.1 * energy.max(), (lx, ly)
            continue
        assert abs(ranges[strong[0]] - first) < 2 * dr + 0.05, (lx, ly, ranges[strong[0]], first)
        # the brightest beam of that leg's range is at its azimuth (in the tilted fan: within 2 deg)
        row = energy[strong[0]:strong[0] + 4].sum(axis=0)
        assert abs(bearings[int(np.argmax(row))] - azimuth) < 2.0 + db, (lx, ly)
        seen += 1
    assert seen >= 2
    # the acoustic shadow: behind the nearest leg the seabed is darker than beside it
    lx, ly = LEGS[3]
    azimuth = math.degrees(math.atan2(ly - head[1], lx - head[0]))
    d = math.hypot(lx - head[0], ly - head[1]) + 3.0
    band = np.abs(ranges - d) < 1.0
    behind = energy[band][:, np.abs(bearings - azimuth) < 1.0].mean()
    beside = energy[band][:, np.abs(bearings - (azimuth + 12.0)) < 1.0].mean()
    assert behind < 0.3 * beside


@pytest.mark.parametrize("pitch_deg", [0.0, 10.0, -5.0])
def test_the_seabed_begins_where_the_fans_lower_edge_meets_it(offscreen, pitch_deg):
    eta = (0.0, -20.0, 15.0, 0.0, math.radians(pitch_deg), 0.0)   # away from the platform
    sonar, energy, _ = _ping(offscreen, eta)
    ranges, _ = _bins(sonar)
    h = SEABED - _head(eta)[2]
    # pitch up (theta > 0, nose up) lifts the fan: its lower edge looks tilt + aperture/2 - theta down
    depression = math.radians(TILT + APERTURE / 2 - pitch_deg)
    first = h / math.sin(depression)
    centre = energy[:, sonar.config.beams // 2 - 1:sonar.config.beams // 2 + 1].max(axis=1)
    echo = np.nonzero(centre > 1e-6)[0]
    assert abs(ranges[echo[0]] - first) < 2 * (ranges[1] - ranges[0]) + 0.05, (ranges[echo[0]], first)
    assert not centre[:max(echo[0] - 1, 0)].any()                 # the water column before it is silent


def test_no_seabed_within_range_no_echo(offscreen):
    eta = (0.0, -40.0, 1.0, 0.0, math.radians(20.0), 0.0)          # nose up near the surface: open water
    sonar, energy, image = _ping(offscreen, eta)
    # the surface 1 m above: the fan's upper edge (5° down - 20° pitch = 15° up) meets it at 0.85/sin 15°
    ranges, _ = _bins(sonar)
    h = _head(eta)[2]
    assert h > 0
    first = h / math.sin(math.radians(-(TILT - APERTURE / 2 - 20.0)))
    centre = energy[:, sonar.config.beams // 2]
    echo = np.nonzero(centre > 1e-6)[0]
    assert abs(ranges[echo[0]] - first) < 0.2
    _, energy_deep, _ = _ping(offscreen, (0.0, -40.0, 5.0, 0.0, 0.0, 0.0))
    assert not energy_deep[:int(0.4 * len(ranges))].any()        # 5 m down, level: 15 m of silent water


def test_speckle_changes_from_ping_to_ping_the_echo_does_not(offscreen):
    eta = (2.0, 20.0, 16.0, 0.0, 0.0, 0.0)
    _, e1, i1 = _ping(offscreen, eta)
    _, e2, i2 = _ping(offscreen, eta)
    assert e1.tobytes() == e2.tobytes()
    assert not np.array_equal(i1, i2)
    # fully developed speckle: the intensity over the echo it multiplies is exponential (mean 1,
    # standard deviation 1); undo the ping's compression and its 3-beam lobe to see it
    from kaxan.viewer import sonar as module

    c = offscreen.frame.sonar.config
    norm = c.beams * c.bins / (module.ECHO_W * module.ECHO_H) * 4.0
    lobe = 0.5 * e1 + 0.25 * np.roll(e1, 1, axis=1) + 0.25 * np.roll(e1, -1, axis=1)
    intensity = np.expm1(i1 * math.log1p(8.0 * c.gain)) / (c.gain * norm)
    strong = (lobe > np.quantile(lobe[lobe > 0], 0.5)) & (i1 < 0.99)
    strong[:, [0, -1]] = False
    speckle = intensity[strong] / lobe[strong]
    assert speckle.size > 2000
    assert abs(speckle.mean() - 1.0) < 0.15 and abs(speckle.std() - 1.0) < 0.2, (speckle.mean(), speckle.std())


def test_the_fan_on_the_screen_puts_an_echo_where_its_range_and_bearing_say(offscreen):
    from kaxan.runner.formats.stream import StateMessage
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.sonar import fan_geometry

    eta = (2.0, 20.0, 16.0, 0.0, 0.0, 0.0)
    offscreen.draw(StateMessage(eta=eta), ViewSettings(mode="sonar"), hud=False)
    img = offscreen.pixels().astype(int)
    (ox, oy), radius = fan_geometry(1280, 720, FOV)
    head = _head(eta)
    lx, ly = LEGS[3]                                               # the nearest leg, to port
    d = (math.hypot(lx - head[0], ly - head[1]) - RADIUS) / math.cos(math.radians(5))
    b = math.radians(math.degrees(math.atan2(ly - head[1], lx - head[0])))
    px, py = ox + d / RANGE * radius * math.sin(b), oy - d / RANGE * radius * math.cos(b)
    patch = img[int(py) - 6:int(py) + 7, int(px) - 6:int(px) + 7].sum(axis=2)
    assert patch.max() > 500                                       # a bright (amber to white) return
    # outside the fan: the background, no echo
    assert img[10:60, 600:680].max() < 60 and img[int(oy) + 20:, 600:680].max() < 60
    # the fan's width on screen: its edges at +-45 deg from the origin
    edge = img[int(oy - radius * math.cos(math.radians(45))), :, :].sum(axis=1)
    lit = np.nonzero(edge > 150)[0]
    assert abs(lit.min() - (ox - radius * math.sin(math.radians(45)))) < 6


def test_kaxan_view_screenshot_of_the_sonar(tmp_path, ctx):
    out = tmp_path / "sonar.png"
    proc = subprocess.run([sys.executable, "-m", "kaxan.viewer", "--screenshot", str(out), "--view", "sonar",
                           "--platform", "--state", "x=2,y=20,z=16,psi=0deg"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (720, 1280, 3)
    r, g, b = img[..., 0].astype(int), img[..., 1].astype(int), img[..., 2].astype(int)
    amber = (r > 150) & (g > 60) & (b < 120)
    assert amber.sum() > 100                                       # the legs and the seabed show


# -- the turbid-water exercise: passable by sonar and instruments only ---------------------------
TURBID = "scenarios/exercises/08-turbid-leg-approach.toml"


def test_in_the_turbid_exercise_the_camera_sees_murk_where_the_sonar_sees_the_leg(ctx, repo):
    from kaxan.runner.formats.stream import StateMessage
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.view import scene_config_of

    config = scene_config_of(repo / TURBID)
    assert config.fog_distance == 3.0
    off = Offscreen((640, 360), config, ctx=ctx)
    try:
        start = StateMessage(eta=(0.0, 0.0, 8.0, 0.0, 0.0, math.radians(-3.0)))   # the leg 18 m dead ahead
        off.draw(start, ViewSettings(mode="front"), hud=False)
        front = off.pixels().astype(int)
        near = StateMessage(eta=(16.0, -1.0, 8.0, 0.0, 0.0, 0.0))                  # 2.4 m off its face
        off.draw(near, ViewSettings(mode="front"), hud=False)
        close = off.pixels().astype(int)
        sonar, energy, _ = _ping(off, start.eta)
    finally:
        off.frame.sonar.release()
        off.fbo.release()
    assert front.std(axis=(0, 1)).max() < 2.0             # one colour: the fog, nothing in it
    assert close.std(axis=(0, 1)).max() > 10.0            # 2.4 m away the leg shows
    ranges, bearings = _bins(sonar)
    row = energy[:, np.abs(bearings - 0.3) < 3.0].max(axis=1)   # azimuth of the leg from the head
    assert abs(ranges[int(np.argmax(row > 0.3 * row.max()))] - 18.0) < 0.6


def test_without_navigation_the_hud_gets_no_distance_or_bearing_and_no_marker(repo):
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.training.exercise import ExerciseRun
    from kaxan.viewer.markers import markers_of

    sc = load_scenario(repo / TURBID)
    assert sc.exercise.navigation is False and sc.sensors.hud and markers_of(sc) == []
    from kaxan.runner.formats.telemetry import COLUMNS

    sample = {c: 0.0 for c in COLUMNS if c not in ("time", "event")}
    sample.update(t=0.0, z=8.0, altitude=11.75, depth_hold=1, heading_hold=1)

    def status(scenario):
        run = ExerciseRun(scenario)
        run.update(dict(sample))
        return run.status(dict(sample, t=1.0, x=5.0))
    hidden = status(sc)
    assert hidden["objective"] and not {"distance", "bearing", "target_xy", "depth_to_go"} & set(hidden)
    assert "m to go" not in hidden["progress"]
    with_nav = status(load_scenario(repo / "scenarios" / "exercises" / "06-return-home-thruster-failed.toml"))
    assert "distance" in with_nav and "m to go" in with_nav["progress"]


@pytest.mark.slow
@pytest.mark.window
def test_the_window_shows_the_sonar_view(tmp_path, xvfb):
    """`kaxan view --view sonar` as a window under Xvfb, its last frame saved: the fan and its grid."""
    from kaxan.viewer.sonar import fan_geometry

    shot = tmp_path / "window.png"
    proc = subprocess.run([sys.executable, "-m", "kaxan.viewer", "--demo", "--view", "sonar", "--platform",
                           "--size", "640x360", "--duration", "3", "--save-on-exit", str(shot)],
                          env=xvfb, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "frames/s at 640x360" in proc.stdout
    from PIL import Image
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    (ox, oy), radius = fan_geometry(640, 360, FOV)
    # the fan's edge, the 30 m arc: its grid colour (green-grey) where it crosses the centre line
    arc = img[int(oy - radius) - 2:int(oy - radius) + 3, int(ox) - 3:int(ox) + 4]
    assert (arc[..., 1] > arc[..., 0] + 20).any()
    x, y = int(ox - 0.6 * radius), int(oy - 0.2 * radius)            # beside the fan, clear of the HUD
    assert img[y - 3:y + 4, x - 3:x + 4].max() < 30                 # outside: the dark background
