"""`kaxan run`: the trainee's application (FMU + pad + telemetry + stream + viewer).

Examples::

    kaxan run                                   # normal mode, pad or keyboard, viewer window
    kaxan run --test --duration 25 --headless   # thesis test mode, no display: CSV + plots
    kaxan run --scenario scenarios/strong-current.toml
    kaxan run --fmu other/KaxanROV.fmu          # any FMU with the fmus/KaxanROV.md interface
    kaxan run --scenario scenarios/normal-mode.toml --headless --duration 20 \\
              --pad-script scenarios/pad-scripts/drive-demo.toml   # a scripted pad
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from ..common.cliargs import number
from ..common.osutil import display_available
from ..common.paths import REPO, resolve_fmu

DEFAULT_FMU = "fmus/KaxanROV.fmu"


def add_arguments(p) -> None:
    from ..formats.stream import DEFAULT_HOST, DEFAULT_PORT, parse_host_port

    import argparse

    p.description = (__doc__ or "").split("\n\n")[0]
    p.epilog = "examples:\n" + "\n".join(
        line[4:] for line in (__doc__ or "").split("::", 1)[1].strip("\n").splitlines()) + \
        "\n\nkeys and gamepad mapping: runner/README.md"
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--fmu", default=DEFAULT_FMU, help=f"FMU with the interface of fmus/KaxanROV.md (default {DEFAULT_FMU})")
    p.add_argument("--scenario", help="scenario TOML (scenarios/*.toml); default: thesis mode defaults")
    p.add_argument("--test", action="store_true",
                   help="test mode (thesis §3.6.5): fixed commands, 10 ms steps, for --duration")
    p.add_argument("--duration", type=number(above=0, at_most=1e9),
                   help="simulated seconds (test mode default 25)")
    p.add_argument("--step", type=number(at_least=1e-6, at_most=10.0),
                   help="communication step [s] (default: scenario, else 0.01 test / 0.016 normal)")
    p.add_argument("--speed", type=number(at_least=0, at_most=1e6), default=1.0,
                   help="wall-clock pacing: 1 = real time, 2 = twice as fast, 0 = as fast as possible")
    p.add_argument("--headless", action="store_true",
                   help="no display: no viewer, no window (SDL dummy driver); pads still work")
    p.add_argument("--no-viewer", action="store_true", help="do not start `kaxan view`")
    p.add_argument("--stream", type=parse_host_port, default=(DEFAULT_HOST, DEFAULT_PORT),
                   metavar="HOST:PORT", help=f"viewer address (default {DEFAULT_HOST}:{DEFAULT_PORT})")
    p.add_argument("--no-stream", action="store_true", help="send no UDP state messages")
    p.add_argument("--stream-rate", type=number(above=0, at_most=1e6), metavar="HZ",
                   help="stream rate (default: every step)")
    p.add_argument("--telemetry", metavar="CSV", help="telemetry file (default runs/<mode>-<time>.csv)")
    p.add_argument("--plots", metavar="DIR", help="write the thesis figure set here at the end "
                   "(default in test mode: next to the CSV)")
    p.add_argument("--no-plots", action="store_true", help="no plots at the end")
    p.add_argument("--mapping", default=None, metavar="NAME|TOML",
                   help="gamepad mapping: xbox360 (default), dualshock, thesis-directinput, or a file")
    p.add_argument("--pad-script", metavar="TOML",
                   help="replay timed pad events (scenarios/pad-scripts/*.toml) as if a pad were used")
    p.add_argument("--deadzone", type=number(at_least=0, below=1),
                   help="override the mapping's dead zone (0..1)")
    p.add_argument("--no-keyboard", action="store_true", help="no keyboard fallback window")
    p.add_argument("--quiet", action="store_true", help="only the final summary")
    p.epilog += ("\n\nexit status: 0 done, 1 FMU failure (an FMU call failed or the state "
                 "diverged), 2 bad input (arguments, files, FMU, an unwritable or taken telemetry "
                 "file, a full disk, an unknown --stream host), 130 interrupted (Ctrl-C), "
                 "143 terminated (SIGTERM)")


def start_viewer(host: str, port: int, log=print, scenario: str | Path | None = None):
    """Start `python -m kaxan.viewer --listen HOST:PORT [--scenario PATH]`; None if it cannot.

    The viewer runs in its own session (process group), so a Ctrl-C in the terminal
    reaches only the runner, which then stops the viewer with :func:`stop_viewer`.
    """
    import importlib.util

    if importlib.util.find_spec("kaxan.viewer.__main__") is None:
        log("viewer not available (no viewer/__main__.py); running without it")
        return None
    cmd = [sys.executable, "-m", "kaxan.viewer", "--listen", f"{host}:{port}"]
    if scenario is not None:
        cmd += ["--scenario", str(Path(scenario).resolve())]
    try:
        return subprocess.Popen(cmd, cwd=str(REPO), start_new_session=True)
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


def main(args) -> int:
    from .app import RunConfig, Simulator
    from ..fmi.session import (FMUInterfaceError, FMUParameterError, FMUSession,
                                     require_interface)
    from ..fmi.archive import FMUError
    from ..formats.scenario import ScenarioError, default_scenario, load_scenario

    def log(msg):
        if not args.quiet:
            print(msg, file=sys.stderr)

    mode = "test" if args.test else None
    try:
        scenario = load_scenario(args.scenario, mode=mode) if args.scenario else \
            default_scenario(mode or "normal")
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.step is not None:
        if args.step <= 0:
            print("error: --step must be > 0", file=sys.stderr)
            return 2
        scenario.step = args.step
    if args.duration is not None and args.duration <= 0:
        print("error: --duration must be > 0", file=sys.stderr)
        return 2
    if args.speed < 0:
        print("error: --speed must be >= 0", file=sys.stderr)
        return 2
    headless = args.headless or not display_available()
    test_mode = scenario.mode == "test"

    mapping = pad_script = None
    if args.pad_script and test_mode:
        print("error: --pad-script needs normal mode (test mode ignores the pad)", file=sys.stderr)
        return 2
    if not test_mode:
        from .gamepad import MappingError, load_mapping

        try:
            mapping = load_mapping(args.mapping) if args.mapping else load_mapping()
        except MappingError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if args.pad_script:
            from .gamepad import load_pad_script

            try:
                pad_script = load_pad_script(args.pad_script)
            except MappingError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
        if args.deadzone is not None:
            if not 0 <= args.deadzone < 1:
                print("error: --deadzone must be in [0, 1)", file=sys.stderr)
                return 2
            mapping.deadzone = args.deadzone

    fmu_path = resolve_fmu(args.fmu)
    if not fmu_path.is_file():
        print(f"error: FMU not found: {fmu_path}\nhint: build it with `kaxan build` (make fmus)",
              file=sys.stderr)
        return 2
    try:
        from ..fmi.archive import check_fmu

        md = check_fmu(fmu_path)     # archive, model description, binary (probed): FMUError
        require_interface(md, str(fmu_path))
        scenario.validate(md)
        session = FMUSession(fmu_path, step_size=scenario.step, start_values=scenario.start_values(),
                             required=None, model_description=md)   # checked just above
    except (FMUInterfaceError, ScenarioError, FMUParameterError, FMUError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # not a zip, broken modelDescription, missing binary ...
        print(f"error: cannot load {fmu_path}: {exc}", file=sys.stderr)
        return 2

    telemetry = args.telemetry or str(Path("runs") / f"{scenario.mode}-{time.strftime('%Y%m%d-%H%M%S')}.csv")
    from ..common.outputs import refuse_inputs

    try:    # never over an input of the run; an unresolvable --stream host fails now, not silently
        refuse_inputs(telemetry, {"--fmu": fmu_path, "--scenario": args.scenario,
                                  "--mapping": getattr(mapping, "source", None),
                                  "--pad-script": args.pad_script}, what="telemetry")
        if not args.no_stream:
            from ..formats.stream import resolve_address

            resolve_address(*args.stream)
    except BaseException:          # also Ctrl-C / SIGTERM: the extracted FMU goes with it
        session.close()
        raise
    want_window = not headless and not args.no_keyboard
    if not test_mode or want_window:
        from .gamepad import init_pygame_input

        init_pygame_input(headless)
    config = RunConfig(fmu=fmu_path, scenario=scenario, speed=args.speed, duration=args.duration,
                       telemetry=telemetry, stream=None if args.no_stream else args.stream,
                       stream_rate=args.stream_rate, use_input=not test_mode,
                       keyboard=want_window, status_window=want_window, mapping=mapping,
                       pad_script=pad_script, quiet=args.quiet)
    viewer = None
    if not headless and not args.no_viewer and not args.no_stream:
        viewer = start_viewer(*args.stream, log=log, scenario=args.scenario)
    sim = None
    try:
        sim = Simulator(config, session=session, log=log)
        if not test_mode and not headless and not sim.pad_connected:
            from .gamepad import KEY_HELP
            log("no gamepad yet (plug one in any time); " + KEY_HELP)
        result = sim.run()
    finally:
        if sim is not None:
            sim.close()
        else:
            session.close()
        stop_viewer(viewer)
    print(f"{scenario.name} ({fmu_path}):")
    print(result.summary())
    if result.stream_sent:
        print(f"stream: {result.stream_sent} messages to {args.stream[0]}:{args.stream[1]}")
    plots_dir = args.plots
    if plots_dir is None and test_mode and not args.no_plots:
        plots_dir = str(Path(telemetry).with_suffix("")) + "_plots"
    if plots_dir and not args.no_plots and result.steps > 0:
        from .plot import plot_run

        files = plot_run(telemetry, plots_dir, title=scenario.name)
        print(f"plots: {len(files)} PNG in {plots_dir}/")
    if not result.ok:
        return 1
    if result.reason.startswith("interrupted"):
        return 130
    if result.reason.startswith("terminated"):
        return 143     # 128 + SIGTERM, as a shell reports a process killed by it
    return 0
