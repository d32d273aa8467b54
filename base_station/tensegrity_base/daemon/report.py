"""Summaries of a run folder: the run's outcome and a per-primitive prediction-error table in the
columns of the paper's Table II (positional error mean +- std, angular error mean +- std, deg).

Prediction error of one executed primitive = the pose measured after it (the camera's estimate,
what a lab sees) minus the library's prediction from the pose measured before it.
"""
from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from tensegrity_base.daemon.runlog import read_log


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p95": None, "max": None, "mean": None}
    a = np.asarray(values, dtype=float)
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max()),
            "mean": float(a.mean())}


def primitive_errors(records: list[dict[str, Any]], use_truth: bool = False) -> dict[str, dict[str, Any]]:
    """Per primitive name: n, pos_mean_m, pos_std_m, ang_mean_deg, ang_std_deg (Table II columns)."""
    pos: dict[str, list[float]] = defaultdict(list)
    ang: dict[str, list[float]] = defaultdict(list)
    key = "truth_error" if use_truth else "error"
    for r in records:
        if r.get("kind") != "primitive" or not r.get("completed") or r.get(key) is None:
            continue
        e = r[key]
        pos[r["name"]].append(math.hypot(e[0], e[1]))
        ang[r["name"]].append(abs(math.degrees(e[2])))
    rows = {}
    for name in sorted(pos):
        p, g = np.asarray(pos[name]), np.asarray(ang[name])
        rows[name] = {"n": int(p.size), "pos_mean_m": float(p.mean()), "pos_std_m": float(p.std()),
                      "ang_mean_deg": float(g.mean()), "ang_std_deg": float(g.std())}
    allp = [v for vs in pos.values() for v in vs]
    alla = [v for vs in ang.values() for v in vs]
    if allp:
        rows["all"] = {"n": len(allp), "pos_mean_m": float(np.mean(allp)), "pos_std_m": float(np.std(allp)),
                       "ang_mean_deg": float(np.mean(alla)), "ang_std_deg": float(np.std(alla))}
    return rows


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The run's outcome and timings, from its log records."""
    start = records[0]
    end = next((r for r in reversed(records) if r["kind"] == "end"), None)
    plans = [r for r in records if r["kind"] == "plan"]
    prims = [r for r in records if r["kind"] == "primitive"]
    ex = [r for r in records if r["kind"] == "execute" and r.get("latency_s") is not None]
    latencies = [r["latency_s"] for r in ex]
    latencies_real = [r["latency_s"] - (r.get("sim_s") or 0.0) for r in ex]
    faults = [r for r in records if r["kind"] == "fault"]
    return {
        "mode": start.get("mode"),
        "robot": start.get("robot"),
        "course": start.get("course_path"),
        "complete": end is not None,
        "success": bool(end and end.get("success")),
        "reason": end.get("reason") if end else "log ends without an 'end' record (run was killed)",
        "collisions": end.get("collisions") if end else sum(bool(p.get("collided")) for p in prims),
        "primitives_executed": sum(1 for p in prims if p.get("completed")),
        "distance_to_goal_m": end.get("distance_to_goal_m") if end else None,
        "plans": len(plans),
        "plans_failed": sum(1 for p in plans if not p.get("success")),
        "planning_time_s": _stats([p["time_s"] for p in plans if p.get("time_s") is not None]),
        "end_to_execute_s": _stats(latencies),
        "end_to_execute_without_sim_s": _stats(latencies_real),
        "faults": [{"strut": f.get("strut"), "what": f.get("what")} for f in faults],
        "duration_s": records[-1]["t"],
    }


def _fmt(v: float | None, unit: str = "", scale: float = 1.0, digits: int = 3) -> str:
    return "-" if v is None else f"{v * scale:.{digits}f}{unit}"


def format_report(run_dir: Path, records: list[dict[str, Any]] | None = None) -> str:
    """Human-readable summary + Table II style table of one run folder (of `records` if given:
    e.g. the readable part of a damaged log)."""
    records = read_log(run_dir) if records is None else records
    s = summarize(records)
    lines = [
        f"run {run_dir}",
        f"  mode {s['mode']}, robot {s['robot']}, course {s['course']}",
        f"  result: {'SUCCESS' if s['success'] else 'FAILURE'} ({s['reason']})",
        f"  primitives executed {s['primitives_executed']}, collisions {s['collisions']}, "
        f"distance to goal {_fmt(s['distance_to_goal_m'], ' m')}",
        f"  plans {s['plans']} ({s['plans_failed']} failed); planning time median "
        f"{_fmt(s['planning_time_s']['median'], ' ms', 1e3, 1)}, p95 {_fmt(s['planning_time_s']['p95'], ' ms', 1e3, 1)}",
        f"  primitive end -> next EXECUTE: median {_fmt(s['end_to_execute_s']['median'], ' ms', 1e3, 1)}, "
        f"p95 {_fmt(s['end_to_execute_s']['p95'], ' ms', 1e3, 1)}, max {_fmt(s['end_to_execute_s']['max'], ' ms', 1e3, 1)}",
        f"  same without the SIL renderer's drawing time: median "
        f"{_fmt(s['end_to_execute_without_sim_s']['median'], ' ms', 1e3, 1)}, "
        f"p95 {_fmt(s['end_to_execute_without_sim_s']['p95'], ' ms', 1e3, 1)}",
        f"  duration {s['duration_s']:.1f} s" + ("" if s["complete"] else "  (LOG INCOMPLETE)"),
    ]
    for f in s["faults"]:
        lines.append(f"  fault: strut {f['strut']}: {f['what']}")
    rows = primitive_errors(records)
    lines.append("")
    lines.append("prediction error per primitive (paper Table II columns; measured pose vs library)")
    lines.append(f"  {'primitive':<14} {'n':>4}  {'positional error (m)':>22}  {'angular error (deg)':>20}")
    for name, r in rows.items():
        lines.append(f"  {name:<14} {r['n']:>4}  {r['pos_mean_m']:>13.3f} +- {r['pos_std_m']:.3f}  "
                     f"{r['ang_mean_deg']:>11.2f} +- {r['ang_std_deg']:.2f}")
    if not rows:
        lines.append("  (no completed primitives)")
    return "\n".join(lines)
