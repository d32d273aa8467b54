"""`tensegrity-base bench-plan COURSE_SET --library LIB --out OUT.json`: plan every course of a set."""
from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing
from collections.abc import Iterator
from pathlib import Path

from tensegrity_base.errors import InputError
from tensegrity_base.planner.cli_args import add_planner_arguments, config_from_args, library_from_args


def _spin() -> None:
    while True:
        pass


@contextlib.contextmanager
def busy_loops(n: int) -> Iterator[None]:
    """``n`` CPU-bound processes spinning while the block runs (terminated, by their own ids, after)."""
    procs = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(n)]
    for p in procs:
        p.start()
    try:
        yield
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(timeout=5)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench-plan", help="benchmark the planner on course sets",
        description="Plan every course of a course set ({\"set name\": [course, ...]}) with a fresh planner "
                    "each, and write per set: success_rate, proven_unreachable, budget_failures, "
                    "success_rate_not_proven_unreachable, mean_primitives, mean_states_expanded, median_time_s, "
                    "p95_time_s, max_time_s, CPU times (all, successes, proofs), risk and clearance, re-plan timings, "
                    "and per-course rows.")
    p.add_argument("course_set", type=Path, help="course-set JSON file (or a single course file)")
    add_planner_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="where to write the results JSON")
    p.add_argument("--sets", default=None, help="comma-separated names of the sets to run (default: all)")
    p.add_argument("--limit", type=int, default=None, help="run only the first N courses of each set")
    p.add_argument("--no-replan", action="store_true", help="skip the re-plan-after-one-noisy-primitive timing")
    p.add_argument("--seed", type=int, default=0, help="seed of the re-plan pose noise (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bars and no summary table")
    p.add_argument("--busy", type=int, default=0,
                   help="run this many CPU-bound busy loops (separate processes) beside the benchmark, to show "
                        "that the verdicts do not depend on the machine's load (default 0)")
    p.add_argument("--compare-w1", action="store_true",
                   help="also plan each solved course with weight 1 and 10x the expansion budget, and report the "
                        "cost ratio (cost_over_w1)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tensegrity_base.course import load_course_set

    sets = load_course_set(args.course_set)
    if args.sets:
        wanted = [s.strip() for s in args.sets.split(",") if s.strip()]
        missing = [s for s in wanted if s not in sets]
        if missing:
            raise InputError(f"{args.course_set}: --sets: no set named {missing}; have {sorted(sets)}")
        sets = {k: sets[k] for k in wanted}
    if args.limit is not None:
        if args.limit < 1:
            raise InputError(f"--limit: must be at least 1, got {args.limit}")
        sets = {k: v[: args.limit] for k, v in sets.items()}
    library = library_from_args(args)
    config = config_from_args(args)
    from tensegrity_base.planner.benchmark import run_benchmark

    if args.busy < 0:
        raise InputError(f"--busy: must be 0 or more, got {args.busy}")
    with busy_loops(args.busy):
        doc = run_benchmark(sets, library, config, replan=not args.no_replan, seed=args.seed, progress=not args.quiet,
                            compare_w1=args.compare_w1)
    doc["busy_loops"] = args.busy
    doc["course_set"] = str(args.course_set)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    if not args.quiet:
        print(f"{'set':<22} {'n':>4} {'success':>8} {'proven':>7} {'budget':>7} {'ok/open':>8} {'prims':>6} "
              f"{'states':>8} {'med ms':>8} {'med CPU':>8} {'CPU ok':>8} {'CPU proof':>9} {'p95 CPU':>8} {'replan ms':>10}")
        for name, s in doc["sets"].items():
            print(f"{name:<22} {s['courses']:>4} {s['success_rate']:>8.2f} {s['proven_unreachable']:>7} "
                  f"{s['budget_failures']:>7} {s['success_rate_not_proven_unreachable']:>8.2f} {s['mean_primitives']:>6.1f} "
                  f"{s['mean_states_expanded']:>8.0f} {1000 * s['median_time_s']:>8.1f} {1000 * s['median_cpu_time_s']:>8.1f} "
                  f"{1000 * s['median_cpu_time_success_s']:>8.1f} {1000 * s['median_cpu_time_proof_s']:>9.1f} "
                  f"{1000 * s['p95_cpu_time_s']:>8.1f} {1000 * s['median_replan_time_s']:>10.1f}")
    return 0
