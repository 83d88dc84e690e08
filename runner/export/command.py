"""`kaxan export SYSTEM --ssp OUT.ssp | --fmu OUT.fmu`: a system file (OSP-IS ``.xml`` or an
SSP ``.ssp``) as an SSP 1.0 archive for SSP tools, or as one co-simulation FMU for tools that
run single FMUs.

Usage::

    kaxan export systems/kaxan-tether.xml --ssp kaxan-tether.ssp      # OMSimulator, Ecos, FMPy, libcosim
    kaxan export systems/kaxan-tether.xml --fmu KaxanTether.fmu       # fmusim, Simulink, Dymola, a HIL rig
    kaxan export kaxan-tether.ssp --fmu KaxanTether.fmu --coupling gauss-seidel

The SSP holds the FMUs, the connections, the start values and the default experiment
(runner/fmi/ssp.py); the FMU embeds every FMU of the system (runner/export/container.py) with
the system's start values as its defaults and the vehicle's variables under their own names.
``kaxan validate --system OUT.ssp`` runs the archive in libcosim, Ecos and FMPy against the
fmpy master; ``kaxan validate OUT.fmu`` checks the container FMU like any other.
"""
from __future__ import annotations

import argparse

from ..common.cliargs import input_path, number, path
from ..common.paths import shown


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__.split("\n\n")[0]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:\n" + "\n".join(
        line[4:] for line in __doc__.split("::", 1)[1].split("\n\n")[1].strip("\n").splitlines())
    p.add_argument("system", type=input_path, help="a system file: OSP-IS (systems/kaxan-tether.xml) or SSP (.ssp)")
    p.add_argument("--ssp", type=path(), metavar="OUT.ssp", help="write the system as an SSP 1.0 archive")
    p.add_argument("--fmu", type=path(), metavar="OUT.fmu", help="write the system as one FMI 2.0 co-simulation FMU "
                   "(its name is the FMU's model identifier: letters, digits, _)")
    p.add_argument("--coupling", choices=("jacobi", "gauss-seidel"), default="jacobi",
                   help="how the one FMU steps its FMUs (default jacobi: every FMU from the outputs of t, "
                        "as libcosim and the SSP tools; gauss-seidel: in the file's order)")
    p.add_argument("--stop-time", type=number(above=0, at_most=1e9), default=None,
                   help="stop time of the SSP's default experiment [s] (default: the file's, else the "
                        "vehicle FMU's DefaultExperiment stopTime)")


def main(args: argparse.Namespace) -> int:
    from ..common.errors import InputError
    from ..fmi.system import load_system

    if not args.ssp and not args.fmu:
        raise InputError("name an output: --ssp OUT.ssp and/or --fmu OUT.fmu")
    for option, out, suffix in (("--ssp", args.ssp, ".ssp"), ("--fmu", args.fmu, ".fmu")):
        if out and out.suffix.lower() != suffix:
            raise InputError(f"{option} {out}: the file name must end in {suffix}")
    system = load_system(args.system)
    inputs = {"SYSTEM": args.system, **{f"{s.name} FMU": s.source for s in system.simulators}}
    if args.ssp:
        from ..fmi.ssp import write_ssp

        stop = args.stop_time if args.stop_time is not None else system.stop_time
        write_ssp(system, args.ssp, stop_time=stop, inputs=inputs)
        print(f"kaxan export: {args.ssp}: SSP 1.0 archive of {shown(args.system)} "
              f"({len(system.simulators)} FMUs, {len(system.connections)} connections, step "
              f"{system.step_size:g} s)")
    if args.fmu:
        from .container import write_container

        if args.stop_time is not None:
            raise InputError("--stop-time applies to --ssp (the FMU's stop time is the vehicle FMU's)")
        write_container(system, args.fmu, coupling=args.coupling, inputs=inputs)
        print(f"kaxan export: {args.fmu}: one FMI 2.0 co-simulation FMU of {shown(args.system)} "
              f"({', '.join(s.name for s in system.simulators)}; {args.coupling}, step {system.step_size:g} s)")
    return 0
