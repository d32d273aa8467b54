#!/usr/bin/env python3
"""What the risk estimate and the chance constraint cost in planning CPU time, measured interleaved
on the same courses in one process (so machine load affects both alike): per course the CPU time of
``Planner(...).plan()`` with the risk bound off and on, and of one extra ``annotate`` (the estimate
alone). Prints medians per set.

    .venv/bin/python base_station/bench/risk_cost.py base_station/bench/course_sets/paper_aligned.json \
        --sets rect_4x1.6_1_aligned,rect_4x1.6_6_aligned --limit 40
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from tensegrity_base.course import load_course_set
from tensegrity_base.data_files import published_library
from tensegrity_base.errors import InputError
from tensegrity_base.planner import Planner, PlannerConfig
from tensegrity_base.planner.library import load_library


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("course_set", help="course-set file")
    ap.add_argument("--sets", required=True, help="comma list of set names in the file")
    ap.add_argument("--limit", type=int, default=40, help="first N courses of each set")
    a = ap.parse_args(argv)
    try:
        sets = load_course_set(a.course_set)
        names = a.sets.split(",")
        missing = [n for n in names if n not in sets]
        if missing:
            raise InputError(f"{a.course_set}: no set named {missing} (have {sorted(sets)})")
    except InputError as exc:
        print(f"risk_cost: {exc}", file=sys.stderr)
        return 2
    lib = load_library(published_library("open_source_platform"))
    off, on = PlannerConfig(risk_bound=0.0), PlannerConfig()
    Planner(lib, sets[names[0]][0], on).plan()  # warm the per-library caches
    print("| set | plans | median CPU ms, bound off | median CPU ms, bound 0.01 | median ms, the estimate alone | "
          "plans over 0.01 (off -> on) |\n| --- | --- | --- | --- | --- | --- |")
    for name in names:
        t_off, t_on, t_est, over_off, over_on = [], [], [], 0, 0
        for c in sets[name][: a.limit]:
            t = time.process_time()
            r0 = Planner(lib, c, off).plan()
            t_off.append(time.process_time() - t)
            p1 = Planner(lib, c, on)
            t = time.process_time()
            r1 = p1.plan()
            t_on.append(time.process_time() - t)
            if not (r0.success and r1.success):
                t_off.pop()
                t_on.pop()
                continue
            t = time.process_time()
            p1.annotate(r1)
            t_est.append(time.process_time() - t)
            over_off += r0.risk > 0.01
            over_on += r1.risk > 0.01
        print(f"| {name} | {len(t_off)} | {1e3 * np.median(t_off):.1f} | {1e3 * np.median(t_on):.1f} | "
              f"{1e3 * np.median(t_est):.1f} | {over_off} -> {over_on} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
