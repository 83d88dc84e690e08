"""`kaxan view`: the 3D view of the ROV, live from the runner's stream, a replay, or headless PNGs.

Examples::

    kaxan view                                   # live, listens on 127.0.0.1:47800
    kaxan view --listen 0.0.0.0:47801 --view split
    kaxan view --replay runs/test.csv --speed 2
    kaxan view --demo                            # scripted run, no runner needed
    kaxan view --screenshot out.png --state x=1,y=2,z=5,psi=30deg,depth_hold=1 --view front
    kaxan view --screenshot out.png --replay runs/test.csv --at 12.5
    kaxan view --screenshots shots/              # orbit/front/split, shallow and deep
    python -m kaxan.viewer --control 127.0.0.1:47801 ...   # the trainee window `kaxan run` opens
"""
from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..runner.common.cliargs import input_path, number
from ..runner.common.errors import InputError, KaxanError, SetupError

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # also when `viewer` resolves as a namespace package

STATE_KEYS = ("t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
              "V1", "V2", "V3", "V4", "depth_ref", "heading_ref", "depth_hold", "heading_hold",
              "camera_angle", "camera_height")
ANGLE_KEYS = ("phi", "theta", "psi", "p", "q", "r", "heading_ref")
STATE_LIMIT = 1e6       # |value| of a --state key (metres, rad, V, s): the scene's far plane is 2 km


class StateError(InputError, ValueError):
    """A --state that cannot be read (exit 2, naming the key)."""


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {w}x{h} outside 16..8192")
    return w, h


def _scale(text: str) -> float | None:
    if text == "auto":
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not 0.1 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"render scale must be 'auto' or 0.1..1, got {text!r}")
    return v


def _triple(text: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres, got {text!r}")
    return vals


def parse_state(text: str):
    """A StateMessage from 'x=1,y=2,z=5,psi=30deg,depth_hold=1' (SI units; 'deg' suffix for angles)."""
    from ..runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, StateMessage
    values = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep:
            raise StateError(f"--state: {item!r} is not KEY=VALUE")
        if key not in STATE_KEYS:
            raise StateError(f"--state: unknown key {key!r} (known: {', '.join(STATE_KEYS)})")
        raw = raw.strip()
        deg = raw.endswith("deg")
        try:
            v = float(raw[:-3] if deg else raw)
        except ValueError:
            raise StateError(f"--state: value of {key} is not a number: {raw!r}") from None
        if not math.isfinite(v) or abs(v) > STATE_LIMIT:
            raise StateError(f"--state: value of {key} must be a finite number within "
                             f"+-{STATE_LIMIT:g}, got {raw!r}")
        if deg:
            if key not in ANGLE_KEYS:
                raise StateError(f"--state: {key} is not an angle, 'deg' does not apply")
            v = math.radians(v)
        values[key] = v
    msg = StateMessage()
    msg.t = values.get("t", 0.0)
    msg.eta = tuple(values.get(k, 0.0) for k in ("x", "y", "z", "phi", "theta", "psi"))
    msg.nu = tuple(values.get(k, 0.0) for k in ("u", "v", "w", "p", "q", "r"))
    msg.voltages = tuple(values.get(f"V{i}", 0.0) for i in range(1, 5))
    msg.depth_ref = values.get("depth_ref", msg.eta[2])
    msg.heading_ref = values.get("heading_ref", msg.eta[5])
    msg.camera_angle = values.get("camera_angle", msg.camera_angle)
    msg.camera_height = values.get("camera_height", msg.camera_height)
    msg.flags = (FLAG_DEPTH_HOLD if values.get("depth_hold", 0) > 0.5 else 0) | \
        (FLAG_HEADING_HOLD if values.get("heading_hold", 0) > 0.5 else 0)
    return msg


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (parser.description or "") + "\n\n" + __doc__.split("\n", 2)[2]
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    src = parser.add_argument_group("source (default: live stream)")
    from ..runner.formats.stream import parse_host_port
    src.add_argument("--listen", type=parse_host_port, default=None, metavar="HOST:PORT",
                     help="stream address to listen on (default 127.0.0.1:47800)")
    src.add_argument("--replay", type=Path, metavar="RUN.csv", help="play a recorded telemetry CSV")
    src.add_argument("--speed", type=number(above=0, at_most=1e4), default=1.0,
                     help="replay speed factor (default 1)")
    src.add_argument("--loop", action="store_true", help="replay: start over at the end")
    src.add_argument("--demo", action="store_true", help="a scripted run instead of the stream")
    src.add_argument("--control", type=parse_host_port, default=None, metavar="HOST:PORT",
                     help="be the trainee's application of `kaxan run` (which passes this): read the pad "
                          "and keyboard here and send them to the runner's control channel")
    src.add_argument("--mapping", default=None, metavar="NAME|TOML",
                     help="gamepad mapping with --control (xbox360, dualshock, thesis-directinput, a file)")
    out = parser.add_argument_group("headless output")
    out.add_argument("--screenshot", type=Path, metavar="OUT.png", help="render one frame offscreen, write PNG")
    out.add_argument("--state", default=None, metavar="K=V,...",
                     help="state for --screenshot: x,y,z,phi,theta,psi,V1..V4,depth_ref,heading_ref,"
                          "depth_hold,heading_hold,camera_angle,camera_height,t (SI; '30deg' for angles)")
    out.add_argument("--at", type=number(at_least=-1e9, at_most=1e9), default=None, metavar="T",
                     help="replay time [s]: the frame for --screenshot, where a window's replay starts "
                          "(within the recording)")
    out.add_argument("--screenshots", type=Path, metavar="DIR",
                     help="write orbit/front/split views, shallow and deep, into DIR")
    look = parser.add_argument_group("scene and view")
    look.add_argument("--view", choices=("orbit", "front", "split", "sonar"), default="orbit",
                      help="initial view (sonar: the forward-looking imaging sonar's fan)")
    look.add_argument("--size", type=_size, default=(1280, 720), metavar="WxH", help="window / image size")
    look.add_argument("--scenario", type=input_path, default=None, metavar="TOML",
                      help="read the scene from the scenario's [viewer] section "
                           "(platform = true, platform_x, platform_y [m], seabed_depth [m]); options below override")
    look.add_argument("--seabed", type=number(above=0, at_most=1e5), default=None, metavar="M",
                      help="sea-bottom depth [m] (default: fmus/KaxanROV.fmu's seabed_depth)")
    look.add_argument("--platform", action="store_true", default=None,
                      help="show the oil platform (thesis 'Buildings')")
    look.add_argument("--platform-at", type=number(at_least=-1e5, at_most=1e5), nargs=2, default=None,
                      metavar=("X", "Y"),
                      help="platform centre, NED [m] (default 20 8)")
    look.add_argument("--orbit-center", type=_triple, default=None, metavar="X,Y,Z",
                      help="orbit a fixed NED point instead of the ROV")
    look.add_argument("--zoom", type=number(above=0, at_most=1e4), default=1.0,
                      help="orthographic zoom (default 1)")
    look.add_argument("--no-hud", action="store_true", help="scene only")
    win = parser.add_argument_group("window")
    win.add_argument("--fullscreen", action="store_true")
    win.add_argument("--render-scale", type=_scale, default=None, metavar="S|auto",
                     help="draw the 3D view at S x the window size, stretched (default auto: "
                          "0.5 on a software rasterizer such as llvmpipe for windows above 640x360, else 1)")
    win.add_argument("--no-vsync", action="store_true", help="do not wait for the display's refresh")
    win.add_argument("--fps-cap", type=number(at_least=0, at_most=1000), default=0.0,
                     help="limit the frame rate (0 = none)")
    win.add_argument("--duration", type=number(above=0, at_most=1e7), default=None,
                     help="close after this many seconds")
    win.add_argument("--timeout", type=number(above=0, at_most=1e6), default=1.0,
                     help="'no signal' after this many s without data")
    win.add_argument("--save-on-exit", type=Path, default=None, metavar="PNG",
                     help="write the last frame shown to PNG (F12 saves one any time)")
    win.add_argument("--screenshot-dir", type=Path, default=None, metavar="DIR",
                     help="where F12 writes kaxan-view-<date>-<time>.png (default runs/, where "
                          "`kaxan run` records; with `kaxan run`: the folder of its telemetry)")


def scenario_scene(path: Path) -> dict:
    """SceneConfig keywords from a scenario's [viewer] section.

    The file is read and checked by :func:`kaxan.runner.formats.scenario.load_scenario`, exactly as
    ``kaxan run`` reads it; its errors (:class:`kaxan.runner.formats.scenario.ScenarioError`, a
    ValueError) name the file and the key.
    """
    from ..runner.formats.scenario import load_scenario

    from .markers import markers_of
    from .scene import SceneConfig
    sc = load_scenario(path)
    section = sc.viewer                          # only the keys the file gives
    scene = {"markers": tuple(markers_of(sc))}
    if "platform" in section:
        scene["platform"] = section["platform"]
    if "platform_x" in section or "platform_y" in section:
        default = SceneConfig().platform_position
        scene["platform_position"] = (section.get("platform_x", default[0]),
                                      section.get("platform_y", default[1]))
    if "seabed_depth" in section:
        scene["seabed_depth"] = section["seabed_depth"]
    for key, name in (("fog", "fog_distance"), ("sonar_range", "sonar_range"), ("sonar_fov", "sonar_fov")):
        if key in section:
            scene[name] = section[key]
    return scene


def scene_config_of(path, seabed=None) -> "SceneConfig":
    """The scene of one scenario file (its [viewer] section and exercise markers)."""
    from ..runner.formats.scenario import site_defaults
    from .scene import SceneConfig
    kw = scenario_scene(Path(path))
    if seabed is not None:
        kw["seabed_depth"] = seabed
    kw.setdefault("seabed_depth", site_defaults()["seabed_depth"])
    return SceneConfig(**kw)


def scene_config(args):
    """The scene the parsed options describe: --scenario's [viewer] section, then
    --seabed, --platform, --platform-at on top (default sea bottom: the shipped FMU's
    seabed_depth); a SceneConfig."""
    from .scene import SceneConfig
    kw = scenario_scene(args.scenario) if args.scenario is not None else {}
    if args.seabed is not None:
        kw["seabed_depth"] = args.seabed
    if args.platform:
        kw["platform"] = True
    if args.platform_at is not None:
        kw["platform_position"] = tuple(args.platform_at)
    from ..runner.formats.scenario import site_defaults
    kw.setdefault("seabed_depth", site_defaults()["seabed_depth"])
    return SceneConfig(**kw)


def _settings(args):
    from .render import ViewSettings
    if not (math.isfinite(args.zoom) and args.zoom > 0):
        raise InputError(f"--zoom must be positive, got {args.zoom}")
    return ViewSettings(mode=args.view, zoom=args.zoom, orbit_center=args.orbit_center)


def screenshot(args) -> int:
    from .hud import HudInfo
    from .offscreen import Offscreen
    if args.replay is not None:
        from .replay import Replay
        run = Replay.load(args.replay)
        t = run.start if args.at is None else run.check_time(args.at, "--at")
        msg = run.at(t)
        link = f"REPLAY {args.replay.name}  t={t:g} s"
        timeline = {"start": run.start, "end": run.end, "t": t, "events": run.events}
        current = run.current_at(t)
    else:
        if args.at is not None:
            raise InputError("--at needs --replay")
        msg = parse_state(args.state or "")
        link = "STATE"
        timeline = current = None
    config = scene_config(args)
    off = Offscreen(args.size, config)
    try:
        img = off.render(msg, _settings(args), HudInfo(state=msg, link=link, link_ok=True, timeline=timeline,
                                                       current=current, seabed=config.seabed_depth),
                         hud=not args.no_hud)
    finally:
        off.release()
    from ..runner.common.outputs import save_image

    save_image(img, args.screenshot, {"--replay": args.replay, "--scenario": args.scenario})
    print(f"wrote {args.screenshot}")
    return 0


SHOTS = {  # name: (state, seabed depth [m])
    "shallow": ("x=0,y=0,z=4,psi=10deg,V1=2.5,V2=2.5,depth_ref=4,heading_ref=10deg,depth_hold=1", 12.0),
    "deep": ("x=0,y=0,z=55,psi=10deg,V1=2.5,V2=2.5,depth_ref=55,heading_ref=10deg,depth_hold=1,"
             "heading_hold=1", 60.0),
}


def screenshots(directory: Path, size=(1280, 720), platform: bool = True) -> list[Path]:
    """Orbit, front and split views at a shallow and a deep state; returns the PNG paths."""
    from .hud import HudInfo
    from .offscreen import Offscreen
    from .render import ViewSettings
    from .scene import SceneConfig
    from ..runner.common.outputs import save_image, writable_dir

    writable_dir(directory)
    written = []
    for name, (state, seabed) in SHOTS.items():
        msg = parse_state(state)
        off = Offscreen(size, SceneConfig(seabed_depth=seabed, platform=platform, platform_position=(16.0, -2.0)))
        try:
            for mode in ("orbit", "front", "split"):
                path = directory / f"{mode}_{name}.png"
                save_image(off.render(msg, ViewSettings(mode=mode),
                                      HudInfo(state=msg, link=f"SCREENSHOT {name}", link_ok=True)),
                           path)
                written.append(path)
        finally:
            off.release()
    return written


def main(args) -> int:
    """Run `kaxan view`; exit status 0, 1 (no OpenGL / window here), 2 (bad input), 130 (Ctrl-C),
    143 (SIGTERM): errors are reported by the commands' one ending (common.command)."""
    try:
        if args.screenshots is not None:
            for p in screenshots(args.screenshots, args.size, platform=True):
                print(f"wrote {p}")
            return 0
        if args.screenshot is not None:
            return screenshot(args)
        return window(args)
    except RuntimeError as exc:  # no OpenGL context (offscreen.NoContextError), no window
        if isinstance(exc, KaxanError):     # already says what kind it is
            raise
        raise SetupError(str(exc)) from None


def window(args) -> int:
    from ..runner.common.osutil import display_available

    from .app import App, DemoSource, WindowOpenError
    link = None
    if args.replay is not None:
        from .replay import Replay, ReplaySource
        run = Replay.load(args.replay)
        start = None if args.at is None else run.check_time(args.at, "--at")
        source = ReplaySource(run, speed=args.speed, start=start, loop=args.loop)
    elif args.demo:
        source = DemoSource()
    else:
        from ..runner.formats.stream import DEFAULT_HOST, DEFAULT_PORT
        from .live import LiveSource
        host, port = args.listen or (DEFAULT_HOST, DEFAULT_PORT)
        source = LiveSource.listen(host, port, timeout=args.timeout)   # NetworkError names the address
    if not display_available():        # after the source: a bad file or address is reported first
        if hasattr(source, "close"):
            source.close()
        raise SetupError("no display ($DISPLAY/$WAYLAND_DISPLAY unset, or SDL_VIDEODRIVER=dummy): "
                           "use --screenshot/--screenshots, or run under xvfb-run")
    if args.control is not None:
        from ..runner.controls.gamepad import MappingError
        from .trainee import TraineeLink
        try:
            link = TraineeLink(*args.control, mapping=args.mapping)
        except MappingError:
            raise
        except OSError as exc:
            raise InputError(f"cannot reach the runner's control channel {args.control[0]}:{args.control[1]}: "
                             f"{exc.strerror or exc}") from None
    app = App(source, args.size, scene_config(args), _settings(args), fullscreen=args.fullscreen,
              vsync=not args.no_vsync, fps_cap=args.fps_cap, render_scale=args.render_scale, link=link,
              **({} if args.screenshot_dir is None else {"screenshot_dir": args.screenshot_dir}))
    app.show_hud = not args.no_hud
    try:
        status = app.run(duration=args.duration, save_on_exit=args.save_on_exit)
    except WindowOpenError:
        raise                      # "cannot open the viewer window: ...": no display or no GL here
    except Exception as exc:
        import pygame
        if isinstance(exc, pygame.error):     # once open: the window failed, it did not "not open"
            raise RuntimeError(f"the viewer window failed while running: {exc}") from None
        raise
    scale = "auto" if app.render_scale is None else f"{app.render_scale:g}"  # None: no window opened
    print(f"{app.frames} frames, {app.measured_fps:.1f} frames/s at {app.size[0]}x{app.size[1]}, "
          f"render scale {scale}, {app.renderer}")
    if hasattr(source, "received"):
        print(f"stream {source.address}: {source.received} messages, {source.rejected} rejected")
    return status


def build_parser() -> argparse.ArgumentParser:
    from ..runner.common.cliargs import harden

    parser = argparse.ArgumentParser(prog="python -m kaxan.viewer", description="3D view of the KAXAN ROV")
    add_arguments(parser)
    harden(parser)      # the same checked types as `kaxan view`
    return parser
