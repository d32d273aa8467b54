"""`tensegrity-base bench-plan COURSE_SET --library LIB --out OUT.json`: plan every course of a set."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from tensegrity_base.errors import InputError
from tensegrity_base.planner.cli_args import add_planner_arguments, config_from_args, library_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench-plan", help="benchmark the planner on course sets",
        description="Plan every course of a course set ({\"set name\": [course, ...]}) with a fresh planner "
                    "each, and write per set: success_rate, mean_primitives, mean_states_expanded, "
                    "median_time_s, p95_time_s, max_time_s, re-plan timings, and per-course rows.")
    p.add_argument("course_set", type=Path, help="course-set JSON file (or a single course file)")
    add_planner_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="where to write the results JSON")
    p.add_argument("--sets", default=None, help="comma-separated names of the sets to run (default: all)")
    p.add_argument("--limit", type=int, default=None, help="run only the first N courses of each set")
    p.add_argument("--no-replan", action="store_true", help="skip the re-plan-after-one-noisy-primitive timing")
    p.add_argument("--seed", type=int, default=0, help="seed of the re-plan pose noise (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bars and no summary table")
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

    doc = run_benchmark(sets, library, config, replan=not args.no_replan, seed=args.seed, progress=not args.quiet)
    doc["course_set"] = str(args.course_set)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    if not args.quiet:
        print(f"{'set':<22} {'n':>4} {'success':>8} {'prims':>6} {'states':>8} {'median ms':>10} {'p95 ms':>8} "
              f"{'replan ms':>10}")
        for name, s in doc["sets"].items():
            print(f"{name:<22} {s['courses']:>4} {s['success_rate']:>8.2f} {s['mean_primitives']:>6.1f} "
                  f"{s['mean_states_expanded']:>8.0f} {1000 * s['median_time_s']:>10.1f} {1000 * s['p95_time_s']:>8.1f} "
                  f"{1000 * s['median_replan_time_s']:>10.1f}")
    return 0
