#!/usr/bin/env python3
"""Planner benchmark: the paper's protocol (Tables IV, V, VI) plus our design variants.

Generates the course sets (tensegrity_base/planner/random_courses.py says how; seeds fixed and printed), runs
`tensegrity-base bench-plan` on them for each row, and writes a Markdown table in the paper's columns
plus p95 time and re-plan time, and a plot of planning time against course size.

    .venv/bin/python base_station/bench/run_planner_benchmark.py                 # everything, 100 per set
    .venv/bin/python base_station/bench/run_planner_benchmark.py --count 5 --out /tmp/b   # smoke run
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from tensegrity_base.cli import main as cli_main
from tensegrity_base.planner import random_courses as course_sets
from tensegrity_base.planner.cli_args import default_library_path

HERE = Path(__file__).resolve().parent

PAPER = {  # base_station/tensegrity_base/data/reference/README.md, Tables IV-VI: success, primitives, states, time (s)
    "rect_4x1.6_1": (0.99, 12.98, 166.30, 0.866), "rect_4x1.6_2": (1.00, 14.39, 237.99, 0.854),
    "rect_4x1.6_4": (1.00, 15.92, 381.25, 0.884), "rect_4x1.6_6": (0.90, 17.04, 478.46, 0.848),
    "square_4": (1.00, 25.56, 907.44, 2.396), "square_6": (0.96, 37.63, 243.38, 5.330),
    "square_8": (1.00, 56.32, 338.59, 9.471), "square_10": (1.00, 80.86, 1257.59, 15.924),
    "3 primitive types": (0.99, 23.12, 178.33, 0.819), "7 primitive types": (0.99, 18.30, 460.41, 0.840),
    "11 primitive types": (0.98, 15.76, 411.58, 0.854),
}
SUBSETS = {"3 primitive types": "0,9,10", "7 primitive types": "0,1,4,5,8,9,10", "11 primitive types": None}
VARIANTS = [  # (label, extra bench-plan options): each differs from the default in one choice
    ("default (radius pruning, grid+primitive heuristic, narrow x10, w=3, batch 8)", []),
    ("narrow factor 1 (plain inscribed-radius grid distance)", ["--narrow-factor", "1"]),
    ("weight 1 (optimal A*)", ["--weight", "1"]),
    ("weight 1.5", ["--weight", "1.5"]),
    ("weight 2", ["--weight", "2"]),
    ("batch 1 (textbook pop order)", ["--batch", "1"]),
    ("pruning bins (hashed x, y, heading)", ["--pruning", "bins"]),
    ("pruning radius_xy (paper's rule as published)", ["--pruning", "radius_xy"]),
    ("grid heuristic only (no primitive table)", ["--no-primitive-heuristic"]),
    ("euclidean heuristic + primitive table", ["--heuristic", "euclidean"]),
    ("euclidean heuristic only", ["--heuristic", "euclidean", "--no-primitive-heuristic"]),
    ("paper's rectangle footprint", ["--footprint", "rectangle"]),
]


def bench(course_file: Path, out: Path, sets: list[str], extra: list[str], library: Path, limit: int | None) -> dict:
    argv = ["bench-plan", str(course_file), "--library", str(library), "--out", str(out), "--sets", ",".join(sets)]
    if limit:
        argv += ["--limit", str(limit)]
    rc = cli_main(argv + extra)
    if rc != 0:
        raise SystemExit(f"bench-plan failed with status {rc}: {' '.join(argv + extra)}")
    return json.loads(out.read_text())


def fmt_row(label: str, s: dict, paper: tuple | None, extra: str = "") -> str:
    p = "" if paper is None else f"{paper[0]:.2f} / {paper[1]:.1f} / {paper[2]:.0f} / {paper[3]:.3f}"
    fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items())) or "-"
    return (f"| {label} | {s['courses']} | {s['success_rate']:.2f} | {s['mean_primitives']:.1f} | "
            f"{s['mean_states_expanded']:.0f} | {1000 * s['median_time_s']:.1f} | {1000 * s['p95_time_s']:.1f} | "
            f"{1000 * s['max_time_s']:.0f} | {1000 * s['median_cpu_time_s']:.1f} | {1000 * s['p95_cpu_time_s']:.1f} | "
            f"{1000 * s['median_replan_time_s']:.2f} | {1000 * s['median_replan_cpu_time_s']:.2f} | {fails} | {p}{extra} |")


HEADER = ("| row | courses | success | primitives | states expanded | median ms | p95 ms | max ms | median CPU ms | "
          "p95 CPU ms | median re-plan ms | median re-plan CPU ms | failures | paper: success / prims / states / s |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [("rect_4x1.6_4", 4.0 * 1.6)] + [(f"square_{s}", float(s * s)) for s in (4, 6, 8, 10)]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    areas = [a for _, a in rows]
    ax.plot(areas, [1000 * results[r]["median_time_s"] for r, _ in rows], "o-", label="ours, median")
    ax.plot(areas, [1000 * results[r]["p95_time_s"] for r, _ in rows], "s--", label="ours, p95")
    ax.plot(areas, [1000 * results[r]["median_cpu_time_s"] for r, _ in rows], "x-.", label="ours, median CPU time")
    ax.plot(areas, [1000 * PAPER[r][3] for r, _ in rows], "^:", color="gray", label="paper (mean)")
    ax.set_xlabel("course area (m$^2$): 4 x 1.6 (4 boxes), then squares of 4, 6, 8, 10 m")
    ax.set_ylabel("planning time per plan (ms)")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("Planning time against course size")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=100, help="courses per set (paper: 100)")
    ap.add_argument("--seed", type=int, default=course_sets.BASE_SEED, help="base seed of the course sets")
    ap.add_argument("--library", type=Path, default=default_library_path(), help="primitive library")
    ap.add_argument("--out", type=Path, default=HERE / "results", help="folder for the table, plot and JSON")
    ap.add_argument("--variant-limit", type=int, default=30,
                    help="courses per set for the design-variant rows (default 30, to keep the run in minutes)")
    ap.add_argument("--no-variants", action="store_true", help="only the paper's rows")
    ap.add_argument("--work-dir", type=Path, default=Path(tempfile.gettempdir()) / "tensegrity_planner_bench",
                    help="where the generated course sets and raw bench-plan JSON go (default: a temp folder)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    work = args.work_dir
    work.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    load_start = os.getloadavg()
    sets = course_sets.paper_sets(args.count, args.seed)
    as_drawn = course_sets.CourseSet("rect_4x1.6_6_as_drawn", args.seed + 3,
                                     *course_sets.rect_set(6, args.count, args.seed + 3, solvable=False))
    all_sets = [*sets, as_drawn]
    print("course sets (seed, courses, draws rejected as not passable by a 0.2 m disc):")
    for s in all_sets:
        print(f"  {s.name}: seed {s.seed}, {len(s.courses)} courses, {s.rejected} rejected")
    course_file = work / "paper_course_sets.json"
    course_file.write_text(json.dumps({s.name: [c.to_dict() for c in s.courses] for s in all_sets}))
    print(f"generated in {time.perf_counter() - t0:.1f} s -> {course_file}")

    lines = ["# Planner benchmark", "",
             f"Generated by `base_station/bench/run_planner_benchmark.py --count {args.count}` "
             f"(library `{args.library.name}`, open_source_platform). Course placement: "
             "`base_station/tensegrity_base/planner/random_courses.py`. Goal tolerance 0.1 m (the published planner default). "
             "Time = fresh planner per course: clearance grid + obstacle heuristic + search. "
             "Re-plan = from the pose after the first primitive with Table II noise.", "",
             "Seeds: " + ", ".join(f"{s.name} {s.seed} ({s.rejected} redrawn)" for s in all_sets), ""]

    names = [s.name for s in sets]
    main_doc = bench(course_file, work / "default.json", names + [as_drawn.name], [], args.library, None)
    lines += ["## Tables IV and V: course size and obstacle count (default settings)", "", HEADER]
    for n in names + [as_drawn.name]:
        lines.append(fmt_row(n, main_doc["sets"][n], PAPER.get(n)))
    lines += ["", f"One-off library preparation (swept-area covers, free-space cost table): "
              f"{main_doc['library_prep_s']:.2f} s, not counted per plan.", ""]

    lines += ["## Table VI: primitive types (rect_4x1.6_4 courses)", "", HEADER]
    for label, subset in SUBSETS.items():
        extra = ["--primitives", subset] if subset else []
        doc = bench(course_file, work / f"subset_{label.split()[0]}.json", ["rect_4x1.6_4"], extra, args.library, None)
        lines.append(fmt_row(label, doc["sets"]["rect_4x1.6_4"], PAPER[label]))
    lines.append("")

    if not args.no_variants:
        vsets = ["rect_4x1.6_4", "rect_4x1.6_6", "square_10"]
        lines += [f"## Design variants (first {args.variant_limit} courses of each set; one choice changed each)", "",
                  HEADER]
        for i, (label, extra) in enumerate(VARIANTS):
            doc = bench(course_file, work / f"variant_{i}.json", vsets, extra, args.library, args.variant_limit)
            for n in vsets:
                lines.append(fmt_row(f"{label}: {n}", doc["sets"][n], None))
        lines.append("")

    plot(main_doc["sets"], args.out / "planner_time_vs_size.png")
    load_end = os.getloadavg()
    lines += ["![planning time against course size](planner_time_vs_size.png)", "",
              f"Total benchmark wall time: {time.perf_counter() - t0:.0f} s on {os.cpu_count()} CPUs; load average "
              f"(1, 5, 15 min) {load_start[0]:.1f}, {load_start[1]:.1f}, {load_start[2]:.1f} at the start and "
              f"{load_end[0]:.1f}, {load_end[1]:.1f}, {load_end[2]:.1f} at the end (other jobs share the machine: "
              "wall and even CPU times vary by up to 2x between runs)."]
    (args.out / "planner_benchmark.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
