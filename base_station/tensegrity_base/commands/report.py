"""`tensegrity-base report RUN_DIR`: summary of a run and its per-primitive prediction errors."""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("report", help="summarise a run folder (outcome, timings, Table II errors)",
                              description=__doc__)
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by `tensegrity-base run`")
    p.add_argument("--json", action="store_true", help="print the summary and error table as JSON")
    p.add_argument("--plot", action="store_true", help="(re)draw RUN_DIR/trajectory.png")
    p.set_defaults(func=report)


def report(args: argparse.Namespace) -> int:
    from tensegrity_base.daemon.report import format_report, primitive_errors, summarize
    from tensegrity_base.daemon.runlog import read_log

    run_dir = Path(args.run_dir)
    if args.json:
        records = read_log(run_dir)
        print(json.dumps({"summary": summarize(records), "primitive_errors": primitive_errors(records),
                          "primitive_errors_truth": primitive_errors(records, use_truth=True)}, indent=1))
    else:
        print(format_report(run_dir))
    if args.plot:
        from tensegrity_base.daemon.plot import plot_run  # matplotlib only when asked for

        print(f"plot: {plot_run(run_dir)}")
    return 0
