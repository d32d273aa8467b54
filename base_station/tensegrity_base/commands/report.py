"""`tensegrity-base report RUN_DIR`: summary of a run and its per-primitive prediction errors, and
what its run.mcap holds.

A damaged log.jsonl (a line that is not JSON, a run killed before its end record) or a cut-short
run.mcap is reported on stderr with the file and the line or byte at fault, and the readable
part is summarised."""
from __future__ import annotations

import argparse
import json
import sys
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
    from tensegrity_base.errors import InputError
    from tensegrity_base.view.runs import read_log_lenient

    run_dir = Path(args.run_dir)
    damaged = False
    try:
        records = read_log(run_dir)
    except InputError:
        records, problems = read_log_lenient(run_dir)  # raises when nothing is readable
        damaged = True
        for p in problems:
            print(f"warning: {p}", file=sys.stderr)
    mcap = _mcap_line(run_dir)
    if args.json:
        print(json.dumps({"summary": summarize(records), "primitive_errors": primitive_errors(records),
                          "primitive_errors_truth": primitive_errors(records, use_truth=True),
                          "mcap": mcap}, indent=1))
    else:
        print(format_report(run_dir, records))
        print(f"\n{mcap}")
    if args.plot:
        if damaged:
            print("plot: not drawn (log.jsonl is damaged; see the warnings)", file=sys.stderr)
        else:
            from tensegrity_base.daemon.plot import plot_run  # matplotlib only when asked for

            print(f"plot: {plot_run(run_dir)}")
    return 0


def _mcap_line(run_dir: Path) -> str:
    """One line on RUN_DIR/run.mcap: messages and topics, or what is wrong with it (also on stderr)."""
    from tensegrity_base.view.mcap_read import read_mcap
    from tensegrity_base.view.record import MCAP_NAME

    path = run_dir / MCAP_NAME
    if not path.is_file():
        return f"{path}: none (a run from before MCAP recording, or run with --no-mcap)"
    m = read_mcap(path, decode_json=False)
    for p in m.problems:
        print(f"warning: {p}", file=sys.stderr)
    images = m.counts.get("/camera/image", 0)
    return (f"{path}: {sum(m.counts.values())} messages on {len(m.channels)} topics, {images} camera frames"
            + ("" if m.complete else " (DAMAGED: the readable part)"))
