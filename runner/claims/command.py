"""`kaxan claims`: the numbers the docs publish, measured again from the committed FMUs.

Examples::

    kaxan claims                       # every claim: published, measured, agrees? (about 2 min)
    kaxan claims --only t51 msd        # the claims whose id starts with t51 or msd
    kaxan claims --fast                # leave out the slow ones (the table sweeps, the parity runs)
    kaxan claims --write               # rewrite the published numbers from the measurements
    kaxan claims --list                # the claims and what each measures, without measuring

A claim is a number in README.md, runner/README.md, sweeps/README.md, sweeps/RESULTS.md or
fmus/*.md followed by ``<!--claim:ID-->``; the module kaxan.runner.claims says how a value and
a bound agree with a measurement.  Exit status: the number of claims that disagree (at most
255), 2 for bad input.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..common.cliargs import input_path
from ..common.paths import KAXAN_FMU, shown


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (__doc__ or "").split("\n\n")[0]
    p.epilog = "examples:\n" + "\n".join(
        line[4:] for line in (__doc__ or "").split("::", 1)[1].split("\n\n")[1].strip("\n").splitlines())
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--only", nargs="+", metavar="ID", help="these claims (an id, or a family: t51 = t51.*)")
    p.add_argument("--fast", action="store_true", help="leave out the slow claims")
    p.add_argument("--write", action="store_true",
                   help="rewrite every disagreeing published number from its measurement")
    p.add_argument("--list", action="store_true", help="list the claims, measure nothing")
    p.add_argument("--fmu", type=input_path, default=None,
                   help=f"vehicle FMU to measure (default {shown(KAXAN_FMU)}; the "
                        "MassSpringDamper and Tether FMUs beside it)")


def select(claims, only=None, fast: bool = False):
    """The claims named by ``only`` (an id, or a family: "t51" is t51.*) and, with ``fast``, not slow."""
    return [c for c in claims if (not only or any(c.id == o or c.id.startswith(o.rstrip(".") + ".")
                                                  for o in only)) and not (fast and c.slow)]


def main(args) -> int:
    from . import ClaimError, check, find_published, rewrite, unknown_markers
    from .registry import CLAIMS
    from ..common.errors import InputError

    claims = select(CLAIMS, args.only, args.fast)
    if args.only and not claims:
        raise InputError(f"--only {' '.join(args.only)}: names no claim (kaxan claims --list)")
    if args.list:
        places = find_published()
        for c in claims:
            where = ", ".join(p.where() for p in places.get(c.id, [])) or "published nowhere"
            print(f"{c.id:28} {c.kind:5} {'slow' if c.slow else '    '} {c.what} [{where}]")
        return 0
    from ..common.paths import existing_fmu

    from ..fmi.archive import check_fmu

    fmu = existing_fmu(args.fmu or KAXAN_FMU)       # NoSuchFMU: "PATH: no such FMU (...)"
    check_fmu(fmu)          # the archive, its model description and binary (probed): FMUError, exit 2
    problems = unknown_markers(CLAIMS)
    verdicts = check(claims, Path(fmu), log=lambda msg: print(msg, file=sys.stderr))
    for v in verdicts:
        shown = ", ".join(sorted({p.text for p in v.published})) or "-"
        print(f"{'ok  ' if v.ok else 'FAIL'} {v.claim.id:28} published {shown:>10}  measured "
              f"{v.measured:.6g}  ({v.claim.what})")
        for why in v.problems:
            print(f"     {why}")
    for why in problems:
        print(f"FAIL {why}")
    failed = sum(not v.ok for v in verdicts) + len(problems)
    if args.write:
        try:
            changes = rewrite(verdicts)
        except ClaimError as exc:
            raise InputError(str(exc)) from None
        for line in changes:
            print(f"wrote {line}")
        failed = len(problems) + sum(1 for v in verdicts if not v.published)
    print(f"{len(verdicts)} claim(s) measured, {failed} disagree(s)")
    return min(failed, 255)
