"""`kaxan run`: the trainee's application (FMU + pad + exercises + telemetry + one window).

Examples::

    kaxan run                                   # with a display: pick an exercise in the window
    kaxan run --list                            # the exercises and their files (shipped with kaxan)
    kaxan run --scenario scenarios/exercises/01-descend-hold.toml
    kaxan run --test --duration 25 --headless   # thesis test mode, no display: CSV + plots
    kaxan run --fmu other/KaxanROV.fmu          # any FMU with the fmus/KaxanROV.md interface
    kaxan run --system systems/kaxan-tether.xml # the ROV on its umbilical (O / I: the winch)
    kaxan run --scenario scenarios/exercises/05-soft-landing.toml --headless --speed 0 \\
              --pad-script scenarios/pad-scripts/exercises/05-soft-landing-good.toml

One window.  This process steps the FMU against the wall clock; the viewer window it starts
(``python -m kaxan.viewer --control HOST:PORT``) is the application: it reads the pad and
the keyboard and sends the commands here over a local TCP control channel
(:mod:`kaxan.runner.formats.control`), and shows the exercise status this process sends back.
Two processes, not one, so that rendering (tens of ms per frame on a software rasterizer)
never delays a 16 ms FMU step, and so that the same control port can later take other local
clients (an instructor console).  Closing the window ends the run (telemetry complete).

Exercises: with a display and no ``--scenario`` the window opens the exercise picker
(``scenarios/exercises``).  An exercise starts paused on its briefing; at its end (pass or
fail) the report card is printed, written beside the telemetry (``<run>_report.html/png``,
the same as `kaxan report RUN.csv`) and shown in the window, which offers restart, the
exercise list or quit.  Every attempt has its own telemetry file.

Instructor: every run (with a window or headless) listens for instructor consoles on
127.0.0.1:47802 (``--instructor``; :mod:`kaxan.runner.formats.instructor`) and prints the
token a console needs; ``kaxan instructor`` is the console (``kaxan instructor current 0.4 90``
for one command).  A second port, not the window's control channel: it is there without a
window too, at an address a console can find (the window's channel moves to any free port
when 47801 is taken, and exists only while a window is open), and it takes only the
instructor's commands, behind a token, each connection limited, so nothing a console sends
can pass for the trainee's input.

Systems: ``--system FILE`` (an OSP-IS ``OspSystemStructure.xml`` or an SSP ``.ssp``, runner/fmi/system.py) flies
the coupled FMUs instead of one: the vehicle is the file's first simulator and takes the
scenario and the operator's inputs; every FMU steps with the scenario's step.  ``--coupling``
chooses the master's algorithm (:data:`DEFAULT_COUPLING`, see its comment); with a tether the
winch keys pay it out and in, and the stream and the telemetry carry it.
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from ..common.cliargs import input_path, number, path
from ..common.errors import InputError, SetupError, interrupt_status, one_line
from ..common.osutil import display_available
from ..common.paths import KAXAN_FMU, existing_fmu, shown

DEFAULT_FMU = KAXAN_FMU     # the shipped one, wherever the package is installed
#: Gauss-Seidel: the vehicle steps first, then the tether with the vehicle's new position; at
#: the same cost (one step of each FMU) its coupling error is smaller than Jacobi's (kaxan
#: bench: the tethered manoeuvre at 10 ms).  Jacobi is libcosim's algorithm, the one
#: `kaxan validate --system` compares.
from .flight import DEFAULT_COUPLING, DEFAULT_TIMEOUT, Flight  # noqa: E402
from .window import WindowSupervisor  # noqa: E402
WINDOW_TIMEOUT = 60.0     # s for the window to open (shader compilation on llvmpipe is slow)
RUNS_DIR = "runs"         # the default telemetry folder (of the current directory), F12's too



def add_arguments(p) -> None:
    from ..formats.control import DEFAULT_HOST as CONTROL_HOST, DEFAULT_PORT as CONTROL_PORT
    from ..formats.stream import DEFAULT_HOST, DEFAULT_PORT, parse_host_port

    import argparse

    p.description = (__doc__ or "").split("\n\n")[0]
    p.epilog = "examples:\n" + "\n".join(
        line[4:] for line in (__doc__ or "").split("::", 1)[1].split("\n\n")[1].strip("\n").splitlines()) + \
        "\n\nkeys and gamepad mapping: README.md (key map), runner/README.md"
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--fmu", type=input_path, default=None, help=f"FMU with the interface of fmus/KaxanROV.md (default: the shipped {shown(DEFAULT_FMU)})")
    p.add_argument("--system", type=input_path, metavar="FILE", help="fly a system file (OSP-IS .xml or SSP .ssp) instead of one FMU "
                   "(systems/kaxan-tether.xml: the ROV on its umbilical); its first simulator is the vehicle")
    p.add_argument("--coupling", choices=("jacobi", "gauss-seidel"), default=None,
                   help=f"co-simulation master of --system (default {DEFAULT_COUPLING}: smaller coupling "
                        "error at the same cost; jacobi is libcosim's algorithm)")
    p.add_argument("--controller", type=input_path, metavar="FMU",
                   help="a controller FMU in place of the vehicle's built-in depth and heading holds "
                        "(README \"Controllers\": fmus/KaxanAutopilot.fmu is the thesis' PIDs)")
    p.add_argument("--view", choices=("orbit", "front", "split", "sonar"), default=None,
                   help="the window's first view (V / 1-4 change it): sonar is the forward-looking imaging sonar")
    p.add_argument("--controller-sensors", action="store_true",
                   help="the controller FMU reads the pilot's sensors (depth, heading, altimeter, DVL: noise, "
                        "dropouts, failures) instead of the true z, psi, altitude, u, v, w")
    p.add_argument("--isolate-controller", action="store_true",
                   help="run the controller FMU in a process of its own: its crash or hang trips the "
                        "failsafe instead of ending the run (a few hundred us a step more)")
    p.add_argument("--controller-timeout", type=number(above=0, at_most=60.0), metavar="S",
                   help="wall time one controller step may take before the failsafe trips (default: the "
                        "step's real-time slot, step / speed, at least 50 ms in its own process; "
                        f"{DEFAULT_TIMEOUT:g} s at --speed 0)")
    p.add_argument("--scenario", type=input_path, help="scenario or exercise TOML (scenarios/, scenarios/exercises/); "
                   "default with a display: the exercise picker, else thesis mode defaults")
    p.add_argument("--list", action="store_true",
                   help="print the exercises (the window's list) with their files and exit")
    p.add_argument("--test", action="store_true",
                   help="test mode (thesis §3.6.5): fixed commands, 10 ms steps, for --duration")
    p.add_argument("--duration", type=number(above=0, at_most=1e9),
                   help="simulated seconds (test mode default 25)")
    p.add_argument("--step", type=number(at_least=1e-6, at_most=10.0),
                   help="communication step [s] (default: scenario, else 0.01 test / 0.016 normal)")
    p.add_argument("--speed", type=number(at_least=0, at_most=1e6), default=1.0,
                   help="wall-clock pacing: 1 = real time, 2 = twice as fast, 0 = as fast as possible")
    p.add_argument("--headless", action="store_true",
                   help="no display: no window (SDL dummy driver); pads still work")
    p.add_argument("--no-viewer", action="store_true",
                   help="no window here (e.g. `kaxan view` on another machine); pads are read by the runner")
    p.add_argument("--stream", type=parse_host_port, default=(DEFAULT_HOST, DEFAULT_PORT),
                   metavar="HOST:PORT", help=f"viewer address (default {DEFAULT_HOST}:{DEFAULT_PORT})")
    p.add_argument("--control", type=lambda v: parse_host_port(v, allow_zero=True),
                   default=(CONTROL_HOST, CONTROL_PORT), metavar="HOST:PORT",
                   help=f"control channel of the window (TCP, default {CONTROL_HOST}:{CONTROL_PORT}; "
                        "port 0 = any free port)")
    from ..formats.instructor import DEFAULT_HOST as INSTRUCTOR_HOST, DEFAULT_PORT as INSTRUCTOR_PORT

    p.add_argument("--instructor", type=lambda v: parse_host_port(v, allow_zero=True),
                   default=(INSTRUCTOR_HOST, INSTRUCTOR_PORT), metavar="HOST:PORT",
                   help=f"instructor port (TCP, default {INSTRUCTOR_HOST}:{INSTRUCTOR_PORT}; port 0 = any "
                        "free port); its token is printed at start (or $KAXAN_INSTRUCTOR_TOKEN)")
    p.add_argument("--no-instructor", action="store_true", help="no instructor port")
    p.add_argument("--no-stream", action="store_true", help="send no UDP state messages (no window)")
    p.add_argument("--stream-rate", type=number(at_least=0, at_most=1e6), metavar="HZ",
                   help="state messages per second of simulated time (default 50: the viewer interpolates "
                        "at the display rate; at most one per step; 0 = every step), and at most "
                        "200 per second of wall time")
    p.add_argument("--telemetry", type=path(), metavar="CSV", help="telemetry file (default runs/<scenario>-<time>.csv)")
    p.add_argument("--plots", type=path(), metavar="DIR", help="write the thesis figure set here at the end "
                   "(default in test mode: next to the CSV)")
    p.add_argument("--no-plots", action="store_true", help="no plots at the end")
    p.add_argument("--no-card", action="store_true", help="no report card files (it is still printed)")
    p.add_argument("--mapping", default=None, metavar="NAME|TOML",
                   help="gamepad mapping: xbox360 (default), dualshock, thesis-directinput, or a file")
    p.add_argument("--pad-script", type=input_path, metavar="TOML",
                   help="replay timed pad events (scenarios/pad-scripts/*.toml) as if a pad were used")
    p.add_argument("--deadzone", type=number(at_least=0, below=1),
                   help="override the mapping's dead zone (0..1)")
    p.add_argument("--quiet", action="store_true", help="only the final summary")
    p.add_argument("--resume", metavar="RUN.csv",
                   help="go on with an interrupted attempt from its last checkpoint (RUN.checkpoint "
                        "beside it): the same scenario, FMU and pad script, the telemetry appended")
    from ..centre.station import add_arguments as add_records_arguments

    add_records_arguments(p)       # --trainee, --server, --station, --db: the training centre's records
    p.epilog += ("\n\nexit status: 0 done, 1 FMU failure (an FMU call failed or the state "
                 "diverged) or no window, 2 bad input (arguments, files, FMU, an unwritable or "
                 "taken telemetry file, a full disk, an unknown --stream host), 130 interrupted "
                 "(Ctrl-C), 143 terminated (SIGTERM)")


def start_viewer(host: str, port: int, log=print, scenario: str | Path | None = None,
                 control: tuple[str, int] | None = None, mapping: str | None = None,
                 screenshots: str | Path | None = None, view: str | None = None):
    """Start `python -m kaxan.viewer --listen HOST:PORT [--control H:P] [--scenario PATH]
    [--screenshot-dir DIR] [--view VIEW]`; None if it cannot.  It runs in the checkout (``cwd``), so the
    folders it is given are absolute.

    The viewer runs in its own session (process group), so a Ctrl-C in the terminal
    reaches only the runner, which then stops the viewer with :func:`stop_viewer`.
    """
    import importlib.util

    if importlib.util.find_spec("kaxan.viewer.__main__") is None:
        log("viewer not available (no viewer/__main__.py); running without it")
        return None
    cmd = [sys.executable, "-m", "kaxan.viewer", "--listen", f"{host}:{port}"]
    if control is not None:
        cmd += ["--control", f"{control[0]}:{control[1]}"]
    if mapping is not None:
        cmd += ["--mapping", str(mapping)]
    if scenario is not None:
        cmd += ["--scenario", str(Path(scenario).resolve())]
    if screenshots is not None:
        cmd += ["--screenshot-dir", str(Path(screenshots).resolve())]
    if view is not None:
        cmd += ["--view", view]
    from ..controls.gamepad import child_environment

    try:    # in the user's folder, with the user's display
        return subprocess.Popen(cmd, start_new_session=True, env=child_environment())
    except OSError as exc:
        log(f"cannot start the viewer: {exc}")
        return None


def stop_viewer(proc) -> None:
    if proc is None or proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=3)
    except subprocess.TimeoutExpired:
        proc.kill()


def _attempt_telemetry(args, scenario, attempt: int) -> str:
    if args.telemetry:
        p = Path(args.telemetry)
        return str(p if attempt == 1 else p.with_name(f"{p.stem}-{attempt}{p.suffix}"))
    stem = Path(scenario.source).stem if scenario.source != "<defaults>" else scenario.mode
    path = Path(RUNS_DIR) / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}.csv"
    k = 2
    while path.exists():
        path = path.with_name(f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}-{k}.csv")
        k += 1
    return str(path)


def main(args) -> int:
    from ..fmi.archive import FMUError
    from ..fmi.controller import ControllerError
    from ..fmi.session import FMUInterfaceError, require_interface
    from ..fmi.system import SystemStructureError
    from ..formats.scenario import ScenarioError, default_scenario, load_scenario

    def log(msg):
        if not args.quiet:
            print(msg, file=sys.stderr)

    if args.list:
        return _list_exercises(log)
    resume = None
    if args.resume:
        try:
            resume = _resume_arguments(args)
        except InputError as exc:
            print(f"kaxan run: {one_line(str(exc))}", file=sys.stderr)
            return 2
    mode = "test" if args.test else None
    headless = args.headless or not display_available()
    with_window = not headless and not args.no_viewer and not args.no_stream
    picker = with_window and not args.scenario and not args.test

    def load(path):
        sc = load_scenario(path, mode=mode) if path else default_scenario(mode or "normal")
        if args.step is not None:
            sc.step = args.step
        return sc

    # Every input given is checked before anything runs, also one this mode does not use
    # (a --mapping in test mode): errors are one line "kaxan run: ..." (common.command).
    scenario = None
    if not picker:
        scenario = load(args.scenario)           # ScenarioError names the file and key
    test_mode = scenario is not None and scenario.mode == "test"

    from ..controls.gamepad import load_mapping, load_pad_script

    mapping = load_mapping(args.mapping) if args.mapping else load_mapping()   # MappingError
    if args.pad_script and test_mode:
        raise InputError("--pad-script needs normal mode (test mode ignores the pad)")
    pad_script = load_pad_script(args.pad_script) if args.pad_script else None
    if args.deadzone is not None:                # in [0, 1): its argument type
        mapping.deadzone = args.deadzone
    if test_mode:
        mapping = None                           # checked above; test mode reads no pad

    system = system_controller = None
    wiring: dict = {}
    if args.system:
        from ..fmi.system import load_system, split_controller

        if args.fmu:
            raise InputError("--fmu and --system: the system file names the vehicle's FMU "
                             "(its first simulator)")
        # SystemStructureError names the file
        system, system_controller, wiring = split_controller(load_system(args.system))
        fmu_path = existing_fmu(system.simulators[0].source)
    else:
        if args.coupling:
            raise InputError("--coupling needs --system")
        fmu_path = existing_fmu(args.fmu or DEFAULT_FMU)    # NoSuchFMU: "PATH: no such FMU"
    try:
        from ..fmi.archive import check_fmu

        md = check_fmu(fmu_path)     # archive, model description, binary (probed): FMUError
        require_interface(md, str(fmu_path))
        for other in (system.simulators[1:] if system is not None else ()):
            check_fmu(other.source)
        if scenario is not None:
            scenario.validate(md)
        flight = Flight(args, md, system, system_controller, wiring)
        if scenario is not None:
            flight.prepare(scenario)
        if not args.no_stream:       # an unresolvable --stream host fails now, not silently
            from ..formats.stream import resolve_address

            resolve_address(*args.stream)
    except InputError:       # FMUError, FMUInterfaceError, ScenarioError, ControllerError, ...
        raise
    except Exception as exc:  # fmpy's reader on a model description the archive check passed
        raise FMUError(f"{fmu_path}: cannot load: {exc}") from None

    instructor = None
    if not args.no_instructor:
        instructor = _open_instructor(args, log)
    from ..centre.station import open_station

    station = None
    try:
        station = open_station(args, instructor, log)      # None without --trainee
        flight.resume = resume
        return _run(args, scenario, md, mapping, pad_script, fmu_path, with_window, picker, load, log,
                    instructor, flight, station)
    finally:
        if station is not None:
            station.close()
        if instructor is not None:
            instructor.close("the run ended")


def _resume_arguments(args):
    """``--resume RUN.csv``: the checkpoint beside it, checked, and the options it implies."""
    from .recovery import CheckpointError, check_files, checkpoint_path, load_checkpoint

    given = [flag for flag, value in (("--scenario", args.scenario), ("--fmu", args.fmu), ("--system", args.system),
                                      ("--controller", getattr(args, "controller", None)),
                                      ("--telemetry", args.telemetry), ("--test", args.test),
                                      ("--pad-script", args.pad_script), ("--step", args.step)) if value]
    if given:
        raise CheckpointError(f"--resume goes on with the attempt as it was flown: not with {', '.join(given)}")
    telemetry = Path(args.resume)
    doc = load_checkpoint(checkpoint_path(telemetry))
    if Path(doc["telemetry"]["path"]) != telemetry.resolve():
        raise CheckpointError(f"{doc['path']}: the checkpoint of {doc['telemetry']['path']}, not of {telemetry}")
    check_files(doc, doc["fmu"]["path"])
    args.scenario, args.fmu, args.telemetry = Path(doc["scenario"]["path"]), Path(doc["fmu"]["path"]), str(telemetry)
    if doc.get("pad_script"):
        args.pad_script = Path(doc["pad_script"]["path"])
    return doc


def _list_exercises(log) -> int:
    """`kaxan run --list`: the picker's entries, each with the file to give --scenario."""
    from ..common.paths import PAD_SCRIPTS
    from ..training.catalog import exercises

    entries = exercises(log=log)
    width = max((len(shown(e["path"])) for e in entries), default=0)
    for e in entries:
        limit = f"{e['time_limit']:g} s" if e["time_limit"] is not None else "no limit"
        print(f"{shown(e['path']):<{width}}  {e['name']} ({limit})")
    print(f"fly one from any folder: kaxan run --scenario FILE (scripted pilots for --pad-script: "
          f"{shown(PAD_SCRIPTS / 'exercises')}/<exercise>-good.toml, -bad.toml)")
    return 0


def _open_instructor(args, log):
    """The instructor port (a free one if the default is taken); InputError if none opens."""
    from .instructor import InstructorPort

    host, port = args.instructor
    try:
        instructor = InstructorPort(host, port, log=log)
    except OSError as exc:
        if port == 0 or (host, port) != _default_instructor():
            raise InputError(f"cannot open the instructor port {host}:{port}: {exc.strerror or exc}") from None
        try:
            instructor = InstructorPort(host, 0, log=log)
        except OSError as exc2:
            raise InputError(f"cannot open the instructor port {host}: {exc2.strerror or exc2}") from None
        log(f"instructor port {port} busy ({exc.strerror}); using {instructor.address[1]}")
    h, p = instructor.address
    where = "" if (h, p) == _default_instructor() else f" --connect {h}:{p}"
    # printed even with --quiet: without it no console can connect
    print(f"instructor console: kaxan instructor{where} (port {h}:{p}, token {instructor.token})",
          file=sys.stderr)
    if h not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: the instructor port listens on {h}, not only on this machine; the token "
              "is its only protection and travels unencrypted", file=sys.stderr)
    return instructor


def _default_instructor():
    from ..formats.instructor import DEFAULT_HOST, DEFAULT_PORT

    return (DEFAULT_HOST, DEFAULT_PORT)


def _run(args, scenario, md, mapping, pad_script, fmu_path, with_window, picker, load, log, instructor,
         flight, station=None):
    from .app import RunConfig, Simulator
    from ..fmi.session import FMUParameterError, FMUSession

    test_mode = scenario is not None and scenario.mode == "test"
    window = remote = server = None
    if with_window:
        from ..formats.control import ControlServer
        from .remote import RemoteInput

        try:
            server = ControlServer(*args.control)
        except OSError as exc:
            if args.control[1] == 0:
                raise InputError(f"cannot open the control channel {args.control[0]}: "
                                 f"{exc.strerror or exc}") from None
            server = ControlServer(args.control[0], 0)
            log(f"control port {args.control[1]} busy ({exc.strerror}); using {server.address[1]}")
        remote = RemoteInput(server, log=log)
        screenshots = Path(args.telemetry).parent if args.telemetry else RUNS_DIR   # F12, beside the telemetry
        window = WindowSupervisor(lambda: start_viewer(*args.stream, log=log, scenario=args.scenario,
                                                       control=server.address, mapping=args.mapping,
                                                       screenshots=screenshots, view=getattr(args, "view", None)),
                                  remote, log=log, instructor=instructor)
        if not window.open() or window.wait(lambda a: remote.ready, WINDOW_TIMEOUT, restart=False) is None:
            window.stop()
            server.close()
            raise SetupError("the application window did not open (see its messages above); "
                             "`--headless` runs without one")
        log(f"window open; control channel {server.address[0]}:{server.address[1]}")
        if pad_script is not None:       # a scripted pad is replayed here, through pygame's queue
            from ..controls.gamepad import init_pygame_input

            init_pygame_input(True)
    elif not test_mode or pad_script is not None:
        from ..controls.gamepad import init_pygame_input

        init_pygame_input(True)          # pads (or a scripted pad) read here; no window

    status = 0
    attempt = 0
    try:
        while True:
            if scenario is None:                       # the picker in the window
                scenario = _pick(window, md, load, log)
                if scenario is None:
                    break
                attempt = 0
            attempt += 1
            result, card, status = _attempt(args, scenario, attempt, fmu_path, md, mapping, pad_script,
                                            remote, window, log, RunConfig, Simulator, FMUSession,
                                            FMUParameterError, instructor, flight, station)
            if result is None or window is None or not window.alive:
                if window is not None and window.gave_up and status == 0:
                    status = 1
                break
            nxt = result.next
            if not nxt and card is not None and result.exercise_state != "running":
                nxt = _after_debrief(window)           # restart, exercise list or quit
            if nxt == "restart":
                scenario = load(scenario.source) if scenario.source != "<defaults>" else scenario
                pad_script = _rewound(pad_script)
                continue
            if nxt == "menu_list":
                scenario = None
                continue
            break
    finally:
        if window is not None:
            window.stop()
            server.close()
    return status


def _rewound(pad_script):
    if pad_script is not None:
        pad_script._next = 0
    return pad_script


def _pick(window, md, load, log):
    """Show the exercise list in the window until one is chosen that loads; None: quit."""
    from ..formats.scenario import ScenarioError
    from ..training.catalog import exercises

    entries = exercises(log=log)
    window.show({"type": "catalog", "entries": entries})
    while True:
        window.remote.picked = None
        if window.wait(lambda a: "pick" in a, timeout=24 * 3600.0) is None:
            return None
        try:
            sc = load(window.remote.picked)
            sc.validate(md)
            return sc
        except ScenarioError as exc:
            window.remote.send({"type": "error", "text": str(exc).splitlines()[0]})
            window.show({"type": "catalog", "entries": entries})


def _after_debrief(window) -> str:
    actions = window.wait(lambda a: any(x in a for x in ("restart", "menu_list")), timeout=24 * 3600.0)
    if actions is None:
        return ""
    return "restart" if "restart" in actions else "menu_list"


def _attempt(args, scenario, attempt, fmu_path, md, mapping, pad_script, remote, window, log,
             RunConfig, Simulator, FMUSession, FMUParameterError, instructor=None, flight=None, station=None):
    """One run of a scenario: (RunResult or None, report card or None, exit status)."""
    from ..fmi.archive import FMUError

    test_mode = scenario.mode == "test"
    system = flight.system
    try:   # the site of the scenario becomes the FMU's contact parameters (when it has them)
        flight.prepare(scenario)
        session = flight.session(scenario, fmu_path, log)
    except InputError:       # FMUParameterError, ControllerError, a system file's: names its culprit
        raise
    except Exception as exc:
        raise FMUError(f"{fmu_path}: cannot load: {exc}") from None
    telemetry = _attempt_telemetry(args, scenario, attempt)
    from ..common.outputs import refuse_inputs

    try:    # never over an input of the run
        refuse_inputs(telemetry, {"--fmu": fmu_path, "--scenario": args.scenario,
                                  "--mapping": getattr(mapping, "source", None),
                                  "--pad-script": args.pad_script, "--system": args.system,
                                  "--controller": getattr(args, "controller", None) or (
                                      flight.system_controller.source if flight.system_controller else None),
                                  **{f"--system {s.name}": s.source for s in (system.simulators if system else ())}},
                      what="telemetry")
    except BaseException:          # also Ctrl-C / SIGTERM: the extracted FMU goes with it
        session.close()
        raise
    resume = flight.resume if attempt == 1 else None
    if resume is not None:
        from .recovery import check_telemetry

        try:
            resume["redone"] = check_telemetry(resume, telemetry)
        except InputError as exc:
            session.close()
            print(f"kaxan run: {one_line(str(exc))}", file=sys.stderr)
            return None, None, 2
    from .app import DEFAULT_STREAM_WALL_RATE
    from .recovery import checkpoint_path

    config = RunConfig(fmu=fmu_path, scenario=scenario, speed=args.speed, duration=args.duration,
                       telemetry=telemetry, stream=None if args.no_stream else args.stream,
                       stream_rate=args.stream_rate, stream_wall_rate=DEFAULT_STREAM_WALL_RATE,
                       use_input=not test_mode,
                       keyboard=False, mapping=mapping, pad_script=pad_script, remote=remote,
                       quiet=args.quiet, instructor=instructor, window=window, resume=resume,
                       checkpoint_file=None if test_mode else checkpoint_path(telemetry))
    sim = None
    try:
        try:
            sim = Simulator(config, session=session, log=log)
        except InputError as exc:         # a checkpoint that cannot be resumed from
            print(f"kaxan run: {one_line(str(exc))}", file=sys.stderr)
            return None, None, 2
        if window is not None:
            window.show({"type": "started", "scenario": scenario.source, "name": scenario.name,
                         "attempt": attempt})
            # the window loads this scenario's scene and says ready; the exercise starts
            # paused on its briefing there
            remote.ready = False
            if window.wait(lambda a: remote.ready, WINDOW_TIMEOUT) is None:
                sim.stop_reason = "window closed"
            if scenario.exercise is not None:
                sim.start_paused()
        result = sim.run()
    finally:
        if sim is not None:
            sim.close()
        else:
            session.close()
    print(f"{scenario.name} ({args.system if system is not None else fmu_path}):")
    print(result.summary())
    if result.stream_sent:
        print(f"stream: {result.stream_sent} messages to {args.stream[0]}:{args.stream[1]}")
    card = None
    if scenario.exercise is not None and result.steps > 0:
        from ..training.report import ReportError, build_card

        try:
            card = build_card(telemetry, files=not args.no_card)
            print(card.text())
        except ReportError as exc:
            print(f"report card: {exc}", file=sys.stderr)
        if card is not None and remote is not None and window.alive:
            window.show({"type": "debrief", "card": _card_message(card)})
        if station is not None:        # the records (runner/centre): a finished or interrupted attempt
            station.hand_over(card, scenario, telemetry)
    plots_dir = args.plots
    if plots_dir is None and test_mode and not args.no_plots:
        plots_dir = str(Path(telemetry).with_suffix("")) + "_plots"
    if plots_dir and not args.no_plots and result.steps > 0:
        from .plot import plot_run

        files = plot_run(telemetry, plots_dir, title=scenario.name)
        print(f"plots: {len(files)} PNG in {plots_dir}/")
    if not result.ok:
        return result, card, 1
    stopped = result.interruption()
    if stopped is not None:        # 130 Ctrl-C, 143 SIGTERM (128 + SIGTERM, as a shell reports it)
        return None, card, interrupt_status(stopped)
    return result, card, 0


def _card_message(card) -> dict:
    score = card.score
    return {"name": card.name, "result": card.result, "reason": card.reason, "duration": card.duration,
            "score": score.text() if score else None, "counted": bool(score and score.counted),
            "terms": [[t.name, t.value_text(), round(t.points, 1), t.max_points] for t in score.terms]
            if score else [],
            "events": [[round(t, 2), k, x] for t, k, x in card.events if k not in ("start",)][-12:],
            "files": card.files, "telemetry": card.telemetry}
