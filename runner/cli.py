"""The `kaxan` command line: one parser, one sub-command per verb.

Each sub-command lives in its own module exposing ``add_arguments(parser)`` and
``main(args) -> int``; the module is imported only when its verb runs, so
``kaxan --help`` stays fast and a missing optional dependency of one verb does
not break the others.
"""
from __future__ import annotations

import os
import signal
import sys


def _interrupted_early(signum, frame):       # Ctrl-C / SIGTERM before main() listens: exit as it would
    mp = sys.modules.get("multiprocessing")
    if mp is None or mp.parent_process() is None:     # a sweep's worker leaves the word to its parent
        os.write(2, b"terminated\n" if signum == signal.SIGTERM else b"interrupted\n")
    os._exit(143 if signum == signal.SIGTERM else 130)


def _is_entry_point() -> bool:
    """True when this process is the `kaxan` command (console script, python -m ...)."""
    program = os.path.abspath(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return (os.path.basename(program) == "kaxan"
            or program.startswith(os.path.dirname(os.path.abspath(__file__)) + os.sep))


# Installed before the heavier imports below, in the `kaxan` process only (not in a program
# importing this module): Python's own handler would print a traceback from whatever line a
# Ctrl-C hits, and a SIGTERM would end the process without its exit status 143.  A signal
# ignored by the parent shell stays ignored.
if _is_entry_point():
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _interrupted_early)
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _interrupted_early)

import argparse  # noqa: E402
import importlib  # noqa: E402

# verb -> (module, one-line help). Add a verb only when it works.
COMMANDS: dict[str, tuple[str, str]] = {
    "build": ("kaxan.runner.build.command", "compile modelica/ into FMI 2.0 and 3.0 FMUs in fmus/ (linux64, win64)"),
    "validate": ("kaxan.runner.crosscheck.validate", "check an FMU with fmpy, OSP libcosim, a plain-C host, fmuCheck and fmusim"),
    "msd": ("kaxan.runner.thesis.msd", "thesis tables 3.1-3.15: mass-spring-damper FMU vs exact"),
    "sweep": ("kaxan.runner.sweep.command", "batch runs from a TOML spec: metrics per run -> CSV/Parquet, plots"),
    "run": ("kaxan.runner.live.run", "the trainee's simulator: FMU + gamepad + telemetry + viewer stream"),
    "instructor": ("kaxan.runner.instructor.command", "the instructor's console for a running simulation: "
                   "live state, faults, current, freeze ... (or one command)"),
    "compare": ("kaxan.runner.live.compare", "controller FMUs side by side: step tests and exercises -> "
                "a table (score, rise, settling, overshoot, energy) and a plot"),
    "server": ("kaxan.runner.centre.command", "the training centre's server: trainee records, progress, "
               "the instructor's pages, live stations and their injects"),
    "report": ("kaxan.runner.training.report", "report card of an exercise attempt from its telemetry CSV (score, events, plots)"),
    "plot": ("kaxan.runner.live.plot", "thesis figure set (PNG) from a `kaxan run` telemetry CSV"),
    "bench": ("kaxan.runner.bench", "FMU speed vs numpy/numba RK4 and solve_ivp, C harness, real-time lateness and CPU"),
    "view": ("kaxan.viewer.view", "3D view of the ROV: live stream, --replay RUN.csv, --screenshot(s) offscreen"),
    "table44": ("kaxan.runner.sweep.table44", "thesis table 4.4: depth-step rise/settling/overshoot of KaxanROV.fmu vs the thesis"),
    "export": ("kaxan.runner.export.command", "a system file as an SSP 1.0 archive (--ssp) or as one co-simulation FMU (--fmu)"),
    "claims": ("kaxan.runner.claims.command", "the numbers the docs publish (README, RESULTS.md, fmus/*.md) measured "
               "again from the FMUs; exit status = number that disagree"),
    "calibrate": ("kaxan.runner.sweep.calibrate", "fit the yaw and heave coefficients to thesis tables 4.1-5.3 (scipy; roll and pitch: critical damping)"),
}

EPILOG = """examples:
  kaxan --version --verbose           the package version, each shipped FMU's GUID, the Modelica library
  kaxan run --list                    the exercises and their files (any folder: they ship with kaxan)
  kaxan build                         rebuild every FMU listed in fmus/manifest.toml
  kaxan validate fmus/KaxanROV.fmu    exit status = number of problems (at most 255)
  kaxan msd --plot msd.png            thesis tables 3.1-3.15 beside this FMU

exit status: 0 done, 1 the model failed, 2 bad input (one line names the file, option or
address), 70 internal error (a bug; --debug shows the traceback), 130 Ctrl-C, 143 SIGTERM
(`kaxan validate` and `kaxan bench`: the number of problems found, at most 255)
"""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (the option and why), the usage left to --help."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from .common.cliargs import harden

    parser = _Parser(prog="kaxan", description=__doc__.splitlines()[0],
                                     epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an error (also $KAXAN_DEBUG=1)")
    parser.add_argument("--version", action="store_true",
                        help="print the package version and exit (with --verbose: each shipped "
                             "FMU's FMI version and GUID, the Modelica library version, the FMU "
                             "interface digest)")
    parser.add_argument("--verbose", action="store_true", help="with --version: the details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for verb, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(verb, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        _module(module).add_arguments(p)
    harden(parser)      # no float option takes nan or inf, whatever its module declared
    return parser


def _module(name: str):
    return importlib.import_module(name)


def main(argv: list[str] | None = None) -> int:
    """Run one verb; every error ends as one line on stderr and an exit status
    (:func:`kaxan.runner.common.command.run_command`: 1 model, 2 input, 70 internal,
    130 Ctrl-C, 143 SIGTERM)."""
    from .common.command import run_command

    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv[:argv.index("--")] if "--" in argv else "--debug" in argv
    debug = debug or os.environ.get("KAXAN_DEBUG", "") not in ("", "0")
    verb = next((a for a in argv if a in COMMANDS), None)
    for signum, default in ((signal.SIGINT, signal.default_int_handler), (signal.SIGTERM, signal.SIG_DFL)):
        if signal.getsignal(signum) is _interrupted_early:     # run_command's from now on
            signal.signal(signum, default)

    def body() -> int:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.version:
            from .fmi.interface import version_text

            print(version_text(verbose=args.verbose))
            return 0
        if args.verbose:
            parser.error("--verbose goes with --version")
        if not getattr(args, "command", None):
            parser.print_help()
            return 2
        return _module(args._module).main(args)

    return run_command(f"kaxan {verb}" if verb else "kaxan", body, debug)


if __name__ == "__main__":
    sys.exit(main())
