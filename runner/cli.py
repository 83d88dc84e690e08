"""The `kaxan` command line: one parser, one sub-command per verb.

Each sub-command lives in its own module exposing ``add_arguments(parser)`` and
``main(args) -> int``; the module is imported only when its verb runs, so
``kaxan --help`` stays fast and a missing optional dependency of one verb does
not break the others.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# verb -> (module, one-line help). Add a verb only when it works.
COMMANDS: dict[str, tuple[str, str]] = {
    "build": ("kaxan.runner.fmi.build", "compile modelica/ into FMI 2.0 and 3.0 FMUs in fmus/ (linux64, win64)"),
    "validate": ("kaxan.runner.fmi.validate", "check an FMU with fmpy, OSP libcosim, a plain-C host, fmuCheck and fmusim"),
    "msd": ("kaxan.runner.thesis.msd", "thesis tables 3.1-3.15: mass-spring-damper FMU vs exact"),
    "sweep": ("kaxan.runner.sweep.command", "batch runs from a TOML spec: metrics per run -> CSV/Parquet, plots"),
    "run": ("kaxan.runner.live.run", "the trainee's simulator: FMU + gamepad + telemetry + viewer stream"),
    "plot": ("kaxan.runner.live.plot", "thesis figure set (PNG) from a `kaxan run` telemetry CSV"),
    "bench": ("kaxan.runner.bench", "steps/s of the FMU vs numpy eq. 2.18, real-time lateness p50/p99"),
    "view": ("kaxan.viewer.view", "3D view of the ROV: live stream, --replay RUN.csv, --screenshot(s) offscreen"),
    "table44": ("kaxan.runner.sweep.table44", "thesis table 4.4: depth-step rise/settling/overshoot of KaxanROV.fmu vs the thesis"),
}

EPILOG = """examples:
  kaxan build                         rebuild every FMU listed in fmus/manifest.toml
  kaxan validate fmus/KaxanROV.fmu    exit status = number of problems (at most 255)
  kaxan msd --plot msd.png            thesis tables 3.1-3.15 beside this FMU
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="kaxan", description=__doc__.splitlines()[0],
                                     epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for verb, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(verb, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        _module(module).add_arguments(p)
    return parser


def _module(name: str):
    return importlib.import_module(name)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(_module(args._module).main(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
