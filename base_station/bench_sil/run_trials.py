#!/usr/bin/env python3
"""SIL statistics of the navigation daemon: many closed-loop and open-loop runs on one course, with
and without datagram loss, each a full `tensegrity-base run --robot sil` (three strut-sil processes,
the primitive-level plant, the SIL camera), seeds 0..N-1; or, with `--courses COURSE_SET`, one run
per course of any course-set file (seeds 0..--seeds-1), reporting per configuration the courses the planner
proved unreachable, success over the rest, collisions and boundary exits, primitives executed
against the first plan's, and per course the end -> EXECUTE median.

Prints, per configuration: success rate, collision rate, short-of-goal rate, mean primitives,
time from a primitive's end to the next EXECUTE (wall clock, median and p95 pooled over all runs,
with the median of each part: settle, pose = frame wait + estimate + sim drawing, plan, load), and the
heartbeat check (telemetry frames showing a running motor more than 350 ms after the last
heartbeat that left the base station). Writes everything to --out as JSON, and ends with the
Table III rows of the run folders (`tensegrity-base table RUNS --by mode,loss`), also written to
RUNS/table.md.

    .venv/bin/python base_station/bench_sil/run_trials.py --trials 50 --jobs 3 --out runs/bench_sil.json
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[2]


def run_name(cfg: dict, seed: int, course: Path | None = None) -> str:
    """The run folder's name under --runs-dir: configuration, course (with --courses) and seed."""
    tag = f"-{course.stem}" if course is not None else ""
    return f"{cfg['name']}{tag}-seed{seed:03d}"


def one_trial(cfg: dict, seed: int, runs: Path, extra: list[str], course: Path | None = None) -> dict:
    run_dir = runs / run_name(cfg, seed, course)
    cmd = [sys.executable, "-m", "tensegrity_base.cli", "run", "--robot", "sil", "--mode", cfg["mode"],
           "--loss", str(cfg["loss"]), "--seed", str(seed), "--log", str(run_dir), "--no-plot", "--json", "--quiet", *extra]
    if course is not None:
        cmd += ["--course", str(course)]
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    wall = time.monotonic() - t0
    return read_trial(run_dir, seed, course.stem if course is not None else None, r.returncode, wall,
                      (r.stderr or r.stdout)[-300:])


def read_trial(run_dir: Path, seed: int, course: str | None, rc: int | None = None, wall: float | None = None,
               output: str = "") -> dict:
    """One run's row, from its folder's log.jsonl (a run without a log counts as a crash)."""
    log = run_dir / "log.jsonl"
    records = [json.loads(x) for x in log.read_text().splitlines() if x.strip()] if log.is_file() else []
    if not records:  # the run died before its log: count it as a failure, say why
        records = [{"kind": "end", "success": False, "ended_by": "crash", "reason": output}]
    if wall is None:
        wall = records[-1].get("t", 0.0) - records[0].get("t", 0.0)
    end = next((x for x in reversed(records) if x["kind"] == "end"), {})
    ex = [x for x in records if x["kind"] == "execute" and x.get("latency_s") is not None]
    lat = [x["latency_s"] - (x.get("sim_s") or 0.0) for x in ex]
    parts = [x["latency_parts"] for x in ex if x.get("latency_parts")]
    faults = sorted({str(x["message"].get("cause")) for x in records if x["kind"] == "strut_fault"})
    health = next((x for x in reversed(records) if x["kind"] == "health"), {}).get("struts", {})
    plans = [x for x in records if x["kind"] == "plan"]
    first = next((x for x in plans if x.get("success")), None)
    first_fail = plans[0] if plans and not plans[0].get("success") else None
    proven = (not end.get("success") and end.get("ended_by") == "planning" and first is None and first_fail is not None
              and any(x.get("reason") in ("goal_unreachable", "start_in_collision") for x in plans))
    return {"seed": seed, "course": course, "rc": rc, "wall_s": wall,
            "success": bool(end.get("success")),
            "first_plan_primitives": len(first["primitives"]) if first is not None else None,
            "proven_unreachable": proven,
            "ended_by": end.get("ended_by"), "reason": end.get("reason"), "primitives": end.get("primitives", 0),
            "collisions": end.get("collisions", 0), "latencies_s": lat,
            "predicted_contacts": sum(x.get("risk") or 0.0 for x in records if x["kind"] == "execute"),
            "estimated_primitives": sum(x.get("risk") is not None for x in records if x["kind"] == "execute"),
            "latencies_wall_s": [x["latency_s"] for x in ex], "latency_parts": parts, "fault_causes": faults,
            "motor_without_heartbeat": sum(h.get("motor_without_heartbeat", 0) for h in health.values()),
            "max_motor_heartbeat_gap_s": max([h.get("max_motor_heartbeat_gap_s", 0.0) for h in health.values()] or [0]),
            "loss_rate_seen": float(np.mean([h.get("loss_rate", 0.0) for h in health.values()])) if health else None}


def summarize(rows: list[dict]) -> dict:
    n = len(rows)
    open_rows = [r for r in rows if not r.get("proven_unreachable")]
    ratios = [r["primitives"] / r["first_plan_primitives"] for r in rows
              if r.get("success") and r.get("first_plan_primitives")]
    lat = [v for r in rows for v in r["latencies_s"]]
    wall = [v for r in rows for v in r.get("latencies_wall_s", [])]
    parts = [p for r in rows for p in r.get("latency_parts", [])]
    names = sorted({k for p in parts for k in p})
    return {"trials": n, "success_rate": sum(r["success"] for r in rows) / n,
            "proven_unreachable": n - len(open_rows),
            "success_rate_not_proven_unreachable": (sum(r["success"] for r in open_rows) / len(open_rows)
                                                    if open_rows else None),
            "collisions": sum(r["collisions"] for r in rows),
            "boundary_exits": sum(r["ended_by"] == "boundary" for r in rows),
            "predicted_contacts": sum(r.get("predicted_contacts", 0.0) for r in rows),
            "estimated_primitives": sum(r.get("estimated_primitives", 0) for r in rows),
            "median_executed_over_first_plan": float(np.median(ratios)) if ratios else None,
            "max_executed_over_first_plan": float(np.max(ratios)) if ratios else None,
            "success_not_proven_by_seed": {str(s): [sum(r["success"] for r in open_rows if r["seed"] == s),
                                                    sum(r["seed"] == s for r in open_rows)]
                                           for s in sorted({r["seed"] for r in rows})},
            "per_course": [{"course": r.get("course"), "seed": r["seed"], "success": r["success"],
                            "ended_by": r["ended_by"], "primitives": r["primitives"],
                            "first_plan_primitives": r.get("first_plan_primitives"), "collisions": r["collisions"],
                            "end_to_execute_median_s": float(np.median(r["latencies_wall_s"]))
                            if r.get("latencies_wall_s") else None} for r in rows],
            "end_to_execute_wall_median_s": float(np.median(wall)) if wall else None,
            "end_to_execute_wall_p95_s": float(np.percentile(wall, 95)) if wall else None,
            "latency_parts_median_s": {k: float(np.median([p.get(k, 0.0) for p in parts])) for k in names},
            "latency_parts_p95_s": {k: float(np.percentile([p.get(k, 0.0) for p in parts], 95)) for k in names},
            "collision_rate": sum(r["ended_by"] == "collision" for r in rows) / n,
            "short_of_goal_rate": sum((not r["success"]) and r["ended_by"] != "collision" for r in rows) / n,
            "mean_primitives": float(np.mean([r["primitives"] for r in rows])),
            "end_to_execute_median_s": float(np.median(lat)) if lat else None,
            "end_to_execute_p95_s": float(np.percentile(lat, 95)) if lat else None,
            "motor_without_heartbeat_frames": sum(r["motor_without_heartbeat"] for r in rows),
            "max_motor_heartbeat_gap_s": max(r["max_motor_heartbeat_gap_s"] for r in rows),
            "mean_wall_s": float(np.mean([r["wall_s"] for r in rows])),
            "reasons": sorted({str(r["reason"]) for r in rows if not r["success"]})[:10]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=50, help="runs per configuration (seeds 0..N-1)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at the same time (each is 4 processes)")
    ap.add_argument("--configs", default="closed,open,closed-loss20",
                    help="comma list of closed, open, closed-loss20, open-loss20")
    ap.add_argument("--courses", default=None, metavar="COURSE_SET",
                    help="a course-set file ({\"set\": [course, ...]}, e.g. base_station/bench/course_sets/"
                         "sil_six_box.json): one run per course, configuration and seed (--seeds) instead of --trials seeds "
                         "on the default course")
    ap.add_argument("--limit", type=int, default=None, help="with --courses: only the first N courses")
    ap.add_argument("--seeds", type=int, default=1,
                    help="with --courses: runs per course and configuration, seeds 0..N-1 (default 1)")
    ap.add_argument("--runs-dir", default="runs/bench_sil", help="where the run folders go")
    ap.add_argument("--summarise-only", action="store_true",
                    help="run nothing: summarise the finished run folders already under --runs-dir (those with an "
                         "end record), e.g. of a batch that was stopped early")
    ap.add_argument("--out", default="runs/bench_sil.json", help="JSON results")
    ap.add_argument("run_args", nargs=argparse.REMAINDER,
                    help="after --: options passed to every `tensegrity-base run` (e.g. --sil-camera truth)")
    a = ap.parse_args()
    extra = [x for x in a.run_args if x != "--"]
    table = {"closed": {"mode": "closed", "loss": 0.0}, "open": {"mode": "open", "loss": 0.0},
             "closed-loss20": {"mode": "closed", "loss": 0.2}, "open-loss20": {"mode": "open", "loss": 0.2}}
    cfgs = []
    for name in a.configs.split(","):
        if name not in table:
            ap.error(f"--configs: unknown {name!r} (known: {', '.join(table)})")
        cfgs.append({"name": name, **table[name]})
    runs = Path(a.runs_dir)
    runs.mkdir(parents=True, exist_ok=True)
    course_files: list[Path | None] = [None]
    if a.courses:
        from tensegrity_base.course import load_course_set, save_course
        from tensegrity_base.errors import InputError

        try:
            sets = load_course_set(a.courses)
        except InputError as exc:
            print(f"run_trials: {exc}", file=sys.stderr)
            return 2
        courses = [c for cs in sets.values() for c in cs][: a.limit]
        cdir = runs / "courses"
        cdir.mkdir(parents=True, exist_ok=True)
        course_files = []
        for i, c in enumerate(courses):
            path = cdir / f"course{i:03d}.json"
            save_course(c, path)
            course_files.append(path)
    if a.seeds < 1:
        ap.error(f"--seeds: must be at least 1, got {a.seeds}")
    seeds = range(a.trials) if not a.courses else range(a.seeds)
    jobs = [(c, s, f) for c in cfgs for f in course_files for s in seeds]
    results: dict[str, list] = {c["name"]: [] for c in cfgs}
    if a.summarise_only:
        for c, s, f in jobs:
            d = runs / run_name(c, s, f)
            log = d / "log.jsonl"
            if log.is_file() and '"kind":"end"' in log.read_text().replace(" ", ""):
                results[c["name"]].append(read_trial(d, s, f.stem if f is not None else None))
        jobs = [(c, s, f) for c, s, f in jobs if (runs / run_name(c, s, f) / "log.jsonl").is_file()]
        if not any(results.values()):
            print(f"run_trials: no finished run folder under {runs}", file=sys.stderr)
            return 2
    else:
        with ThreadPoolExecutor(max_workers=a.jobs) as pool, tqdm(total=len(jobs), desc="SIL trials") as bar:
            futures = {pool.submit(one_trial, c, s, runs, extra, f): c["name"] for c, s, f in jobs}
            for f in futures:
                results[futures[f]].append(f.result())
                bar.update(1)
    out = {"version": 1, "run_args": extra, "trials": a.trials, "courses": a.courses,
           "configs": {k: {"summary": summarize(v), "runs": v} for k, v in results.items()}}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(f"{'config':<15} {'n':>4} {'success':>8} {'collide':>8} {'short':>6} {'prims':>6} "
          f"{'lat med':>8} {'lat p95':>8} {'hb viol':>7}")
    for k, v in out["configs"].items():
        s = v["summary"]
        med = "-" if s["end_to_execute_wall_median_s"] is None else f"{s['end_to_execute_wall_median_s'] * 1e3:.0f} ms"
        p95 = "-" if s["end_to_execute_wall_p95_s"] is None else f"{s['end_to_execute_wall_p95_s'] * 1e3:.0f} ms"
        print(f"{k:<15} {s['trials']:>4} {s['success_rate']:>8.0%} {s['collision_rate']:>8.0%} "
              f"{s['short_of_goal_rate']:>6.0%} {s['mean_primitives']:>6.1f} {med:>8} {p95:>8} "
              f"{s['motor_without_heartbeat_frames']:>7}")
    for k, v in out["configs"].items():
        pm = v["summary"]["latency_parts_median_s"]
        if pm:
            print(f"{k}: end -> EXECUTE parts, median ms: " + ", ".join(f"{n} {t * 1e3:.1f}" for n, t in pm.items()))
    for k, v in out["configs"].items():
        s = v["summary"]
        ok = s["success_rate_not_proven_unreachable"]
        ratio = s["median_executed_over_first_plan"]
        print(f"{k}: {s['proven_unreachable']} proven unreachable; success over the rest "
              f"{'-' if ok is None else f'{ok:.0%}'}; collisions {s['collisions']}, boundary exits {s['boundary_exits']}; "
              f"median primitives executed / first plan {'-' if ratio is None else f'{ratio:.2f}'}")
        print(f"{k}: contacts predicted by the planner for the executed primitives (sum of each one's chance, "
              f"{s['estimated_primitives']} with an estimate) {s['predicted_contacts']:.3f}; seen {s['collisions']}")
    print(f"results: {a.out}")
    print_table([runs / run_name(c, s, f) for c, s, f in jobs], runs / "table.md")
    return 0


def print_table(run_dirs: list[Path], out: Path) -> None:
    """The Table III rows of these run folders (tensegrity-base table), printed and saved to `out`."""
    from tensegrity_base.view.table import aggregate, format_table, load_rows

    rows, problems = load_rows([str(d) for d in run_dirs if (d / "log.jsonl").is_file()])
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    if not rows:
        print("table: no readable run folder", file=sys.stderr)
        return
    text = format_table(aggregate(rows, ["mode", "loss"]), ["mode", "loss"], "md")
    out.write_text(text + "\n")
    print(text)
    print(f"table: {out}")


if __name__ == "__main__":
    sys.exit(main())
