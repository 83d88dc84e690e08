"""`kaxan sweep`: batch runs of an FMU from a TOML spec, metrics per run, CSV + Parquet.

Examples::

    kaxan sweep sweeps/table_4_1.toml                   # thesis Table 4.1, beside the thesis
    kaxan sweep sweeps/random_1000.toml --workers 2     # local process pool
    kaxan sweep SPEC --dask local --workers 2           # Dask LocalCluster on 127.0.0.1
    kaxan sweep SPEC --dask tcp://10.0.0.5:8786         # a running Dask scheduler
    kaxan sweep SPEC --dask ~/kaxan-scheduler.json      # the one dask-scheduler --scheduler-file names
    kaxan sweep SPEC --resume                           # skip the rows already written
    kaxan sweep SPEC --plot                             # + metric-vs-parameter PNGs

Spec format: ``sweeps/README.md`` and :mod:`kaxan.runner.sweep.spec`.  Results go to
``--out STEM`` (default ``sweep-results/<spec name>`` in the current folder, also for a
shipped spec): ``STEM.csv``,
``STEM.parquet``, ``STEM.meta.json``, plots in ``STEM-plots/``.

Exit status: 0 when every run finished with status ok, 1 when some runs
failed or diverged (they are recorded, the sweep went on), 2 for a bad spec or
unusable result files.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..common.cliargs import input_path, integer, number, path
from ..common.errors import InputError

#: --workers beyond this would start a process per worker for nothing (and exhaust the machine)
MAX_WORKERS = max(64, 4 * (os.cpu_count() or 1))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:" + __doc__.split("Examples::", 1)[1].split("Spec format", 1)[0]
    p.add_argument("spec", type=input_path, help="sweep spec (TOML), e.g. sweeps/table_4_1.toml "
                   "(the shipped one when there is no such file here)")
    p.add_argument("--out", type=path(), metavar="STEM", help="result files STEM.csv/.parquet/.meta.json "
                   "(default sweep-results/<spec name>)")
    p.add_argument("--workers", type=integer(at_least=0, at_most=MAX_WORKERS), default=1, metavar="N",
                   help="worker processes (default 1; 0 = run in this process)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="use Dask distributed: 'local' (LocalCluster of --workers processes on "
                        "127.0.0.1), a scheduler address tcp://host:port, or the scheduler file "
                        "(.json) of dask-scheduler --scheduler-file")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue: skip runs already in STEM.csv")
    g.add_argument("--overwrite", action="store_true", help="discard existing result files")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume: run again the rows whose status is not ok")
    p.add_argument("--batch", type=integer(at_least=1, at_most=100_000), metavar="K",
                   help="runs per task (default: automatic)")
    p.add_argument("--samples", type=integer(at_least=1, at_most=1_000_000),   # spec.MAX_RUNS
                   help="override the spec's samples (random sampling)")
    p.add_argument("--seed", type=integer(at_least=0, at_most=2 ** 128 - 1), help="override the spec's seed")
    p.add_argument("--stop-time", type=number(above=0, at_most=1e9), help="override the spec's stop_time [s]")
    p.add_argument("--step", type=number(above=0, at_most=1e6), help="override the spec's communication step [s]")
    p.add_argument("--fmu", type=input_path, metavar="PATH", help="run this FMU instead of the spec's (FMI 2.0 "
                   "or 3.0, e.g. fmus/KaxanROV-fmi3.fmu)")
    p.add_argument("--controller", type=input_path, metavar="FMU",
                   help="fly every run with this controller FMU in place of the vehicle's built-in holds "
                        "(as the spec's controller = ...; README \"Controllers\")")
    p.add_argument("--plot", action="store_true",
                   help="draw metric-vs-parameter PNGs (thesis Figs 4.1/4.3/4.5/5.1/5.3/5.5 style)")
    p.add_argument("--plot-dir", type=path(), metavar="DIR", help="where the PNGs go (default STEM-plots/)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-table", action="store_true", help="do not print the result table")


def main(args: argparse.Namespace) -> int:
    from .backends import make_backend
    from .engine import run_sweep
    from .report import format_stats, format_table, summary
    from .spec import load_spec

    # errors are one line "kaxan sweep: ..." (common.command): SpecError, StoreError, ... (2)
    overrides = {"samples": args.samples, "seed": args.seed, "stop_time": args.stop_time,
                 "step": args.step}
    spec = load_spec(args.spec, overrides)
    if args.fmu:
        import dataclasses

        from ..common.config import regular_file

        fmu = Path(args.fmu).resolve()
        regular_file(fmu, InputError, missing="no such FMU", what="FMU")
        spec = dataclasses.replace(spec, fmu=fmu)
    if args.controller:
        import dataclasses

        from ..common.config import regular_file

        controller = Path(args.controller).resolve()
        regular_file(controller, InputError, missing="no such FMU", what="controller FMU")
        spec = dataclasses.replace(spec, controller=controller)
    if args.retry_failed and not args.resume:
        raise InputError("--retry-failed needs --resume")
    out = Path(args.out) if args.out else Path("sweep-results") / spec.name
    from ..common.outputs import refuse_inputs

    inputs = {"the spec": spec.path, "the FMU": spec.fmu, "the controller": spec.controller,
              "the reference table": (spec.reference or {}).get("file")}
    for suffix in (".csv", ".parquet", ".meta.json", ".lock"):
        refuse_inputs(out.with_name(out.name + suffix), inputs, what="sweep results")
    backend = make_backend(args.workers, args.dask)      # InputError: --dask, --workers
    try:
        result = run_sweep(spec, out, backend, resume=args.resume, overwrite=args.overwrite,
                           retry_failed=args.retry_failed, batch=args.batch,
                           progress=not args.no_progress)
        description = backend.describe()
    finally:
        backend.close()
    if not args.no_table:
        if result.total <= 200:
            print(format_table(spec, result.rows))
        else:
            print(f"{result.total} rows (table not printed; see the CSV/Parquet files):")
            print(format_stats(spec, result.parquet_path))
    print(summary(result, description))
    if args.plot:
        from .plot import plot_sweep

        plotdir = Path(args.plot_dir) if args.plot_dir else out.with_name(out.name + "-plots")
        for figure in plot_sweep(spec, result.rows, plotdir):
            print(f"figure: {figure}")
    return 0 if set(result.counts) <= {"ok"} else 1
