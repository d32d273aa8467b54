"""`tensegrity-base table RUN_DIR...`: many run folders as one Table III-style table (success with
its Wilson 95 % interval, collisions, short of goal, primitives and time per run, per group), and
optionally the aggregate plots (success by group, per-primitive error histograms).

A RUN_DIR may also be a folder of run folders (e.g. the trials script's --runs folder). A damaged
run folder is reported on stderr with the file and line at fault and used as far as it reads; one
without a usable log is reported and left out (exit status 2 if nothing is left).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("table", help="aggregate run folders into a Table III-style table (+ plots)",
                              description=__doc__)
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run folders, or folders of run folders")
    p.add_argument("--by", default="mode", metavar="KEYS",
                   help="group by these, comma separated: mode, platform, terrain (the SIL noise preset, or "
                        "'hardware'), robot, course (file name), loss (the --loss fraction) (default: mode)")
    p.add_argument("--format", choices=["md", "csv", "json"], default="md",
                   help="md: a Markdown table (default); csv; json (one object per group)")
    p.add_argument("--plot", metavar="OUT.png", default=None,
                   help="also draw success by group and per-primitive error histograms into OUT.png")
    p.set_defaults(func=table)


def table(args: argparse.Namespace) -> int:
    from tensegrity_base.errors import InputError
    from tensegrity_base.view.table import aggregate, format_table, load_rows, parse_by

    by = parse_by(args.by)
    rows, problems = load_rows(args.run_dirs)
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    if not rows:
        raise InputError("no readable run folder among " + " ".join(args.run_dirs))
    groups = aggregate(rows, by)
    print(format_table(groups, by, args.format))
    if args.plot:
        from tensegrity_base.view.aggregate_plot import plot_aggregate

        print(f"plot: {plot_aggregate(groups, rows, Path(args.plot))}", file=sys.stderr)
    return 0
