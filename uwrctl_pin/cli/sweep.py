"""``uwrctl sweep SPEC --out DIR``: a Monte Carlo sweep on Dask (docs/sweeps.md).

Dask and pyarrow are imported only when the command runs, so ``uwrctl --help`` stays quick.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import TextIO

__all__ = ["add_sweep_arguments", "sweep_command"]


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl sweep``."""
    parser.add_argument("spec", metavar="SPEC", help="sweep spec TOML (docs/sweeps.md)")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="sweep folder: results.parquet, summary.md, figures; a restart "
                        "with the same folder runs only the missing runs")
    parser.add_argument("--workers", metavar="N", type=int, default=None,
                        help="processes of the local Dask cluster (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="use a running Dask scheduler, e.g. tcp://host:8786")
    parser.add_argument("--serial", action="store_true",
                        help="run in this process without Dask (same rows)")
    parser.add_argument("--cluster", action="store_true",
                        help="always run on Dask; by default a sweep estimated at less than "
                        "10 s of work runs in this process (same rows), as a cluster "
                        "would take longer to start")
    parser.add_argument("--rerun", metavar="ID", type=int, default=None,
                        help="run only this run id and write its full result folder "
                        "(DIR/run-ID, for uwrctl view)")
    parser.add_argument("--connect-timeout", metavar="SECONDS", type=float, default=10.0,
                        help="how long to wait for --scheduler (default 10 s)")
    parser.add_argument("--flush-every", metavar="ROWS", type=int, default=64,
                        help="rows per part file at most (a part is also written every 2 s)")
    parser.add_argument("--summary-only", action="store_true",
                        help="run nothing: write summary.md and the figures of the rows so far")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--progress", action="store_true",
                        help="print 'progress: N rows written' on stdout after each part file "
                        "(for scripts that wait on the sweep)")


def _warning_line(message: Warning | str, category: type[Warning], filename: str,  # noqa: ARG001
                  lineno: int, file: TextIO | None = None, line: str | None = None) -> None:
    """A warning (a damaged file of the sweep folder) as one line on stderr."""
    text = " ".join(str(message).split())
    print(f"uwrctl: warning: {text}", file=sys.stderr, flush=True)


def sweep_command(args: argparse.Namespace) -> int:
    """Run (or resume) a sweep, or rerun one of its runs."""
    from ..extras import Extra, require

    require(Extra.SWEEP)  # before any import of the store (pyarrow)
    from ..sweep.store import SweepStoreWarning

    with warnings.catch_warnings():
        warnings.showwarning = _warning_line
        warnings.simplefilter("always", SweepStoreWarning)
        return _sweep_command(args)


def _sweep_command(args: argparse.Namespace) -> int:
    from ..exceptions import ParameterError
    from ..sweep.runner import rerun, sweep
    from ..sweep.spec import load_sweep_spec

    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise ParameterError("give --workers (a local cluster) or --scheduler, not both")
    if args.serial and (args.cluster or args.scheduler is not None):
        raise ParameterError("--serial runs in this process: give it without --cluster "
                             "and --scheduler")
    if not 0 < args.connect_timeout < float("inf"):  # NaN fails too
        raise ParameterError(f"--connect-timeout must be a finite number of seconds > 0, "
                             f"got {args.connect_timeout!r}")
    if args.flush_every < 1:
        raise ParameterError(f"--flush-every must be >= 1, got {args.flush_every}")
    spec = load_sweep_spec(args.spec)
    if args.summary_only:
        from ..sweep.store import SweepStore
        from ..sweep.summary import write_summary

        # read only: a summary writes summary.md and its figures, nothing of the table
        with SweepStore(args.out, spec, readonly=True) as store:
            table = store.table()
        if not table.num_rows:
            raise ParameterError(f"{args.out} holds no rows of sweep '{spec.name}' yet")
        paths = write_summary(table, spec, args.out)
        print(f"sweep {spec.name}: {table.num_rows} / {spec.n_runs} runs; summary: "
              f"{paths['summary']}")
        return 0
    if args.rerun is not None:
        from ..sweep.store import check_folder

        check_folder(args.out, spec)  # also when DIR holds no sweep.json yet
        out = Path(args.out) / f"run-{args.rerun}"
        row = rerun(spec, args.rerun, out)
        print(f"run {row['run_id']} ({row['controller']}, sample {row['sample']}, seed "
              f"{row['seed']}): {row['status']}"
              + (f", E1 = {row['E1']:.6g}, min margin = {row['min_margin']:.4g}"
                 if row["E1"] is not None else f": {row['message']}"))
        print(f"  wrote {out} (uwrctl view {out})")
        return 0
    written = [0]

    def report(rows: list) -> None:
        written[0] += len(rows)
        print(f"progress: {written[0]} rows written", flush=True)

    execution = "serial" if args.serial else "cluster" if args.cluster else "auto"
    outcome = sweep(spec, args.out, args.scheduler, workers=args.workers, execution=execution,
                    progress=not args.quiet, flush_rows=args.flush_every,
                    connect_timeout=args.connect_timeout,
                    on_rows=report if args.progress else None)
    print(f"sweep {spec.name}: {outcome.ran} runs done now, {outcome.skipped} found done, "
          f"{outcome.table.num_rows} / {spec.n_runs} in {outcome.out / 'results.parquet'} "
          f"({outcome.elapsed:.1f} s)")
    if outcome.ran and not args.serial:
        where = (f"all {outcome.ran} in this process (less work than a cluster's start)"
                 if outcome.in_process == outcome.ran else
                 f"{outcome.in_process} in this process, {outcome.ran - outcome.in_process} "
                 f"on Dask")
        print(f"  runs: {where}")
    if "summary" in outcome.summary:
        print(f"  summary: {outcome.summary['summary']}")
    return 0
