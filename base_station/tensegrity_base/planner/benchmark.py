"""Run the planner over course sets and summarise, as `tensegrity-base bench-plan` reports it.

Every course gets a fresh :class:`Planner`, so ``time_s`` per course counts building the clearance
grid and the obstacle heuristic plus the search (what the paper's per-plan time measures);
``cpu_time_s`` is the same span in process CPU time, which a busy shared machine inflates less. What
depends only on the library and footprint (swept covers, the free-space cost table) is prepared once
before the clock starts and reported as ``library_prep_s``. Failures are counted, never dropped:
``mean_primitives`` is over successes, everything else over all courses. Failures are split into
``proven_unreachable`` (the lattice flood or the inscribed-disc grid showed no path) and
``budget_failures``; ``success_rate_not_proven_unreachable`` is over the rest. With ``compare_w1``
each plan's cost is compared with the best plan weight-1 A* finds with 10x the expansion budget.

Re-plan check (``replan=True``): after a successful plan, the robot is taken to execute the first
primitive with noise, the pose error drawn from the primitive's covariance when it has one, else
from the paper's Table II flat-ground figures (position error 0.020 +- 0.005 m in a random
direction, heading error of 4.72 +- 2.66 degrees with a random sign), and ``replan`` is timed from
there.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np
from tqdm import tqdm

from tensegrity_base.course import Course
from tensegrity_base.planner.config import PlannerConfig
from tensegrity_base.planner.library import PrimitiveLibrary
from tensegrity_base.planner.motion import compose
from tensegrity_base.planner.planner import Planner
from tensegrity_base.planner.result import FailureReason

TABLE_II_POSITION_M = (0.020, 0.005)
TABLE_II_HEADING_DEG = (4.72, 2.66)


def _noisy_step(rng: np.random.Generator, pose: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
    if np.any(cov):
        return compose(pose, rng.multivariate_normal(mean, cov))
    end = compose(pose, mean)
    r = abs(rng.normal(*TABLE_II_POSITION_M))
    a = rng.uniform(-math.pi, math.pi)
    dth = math.radians(abs(rng.normal(*TABLE_II_HEADING_DEG))) * rng.choice([-1.0, 1.0])
    return end + np.array([r * math.cos(a), r * math.sin(a), dth])


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def run_course(library: PrimitiveLibrary, course: Course, config: PlannerConfig, replan: bool,
               rng: np.random.Generator, compare_w1: bool = False) -> dict[str, Any]:
    t0, c0 = time.perf_counter(), time.process_time()
    planner = Planner(library, course, config)
    result = planner.plan()
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    row: dict[str, Any] = {"course": course.name or course.source, "success": result.success,
                           "reason": result.reason.value, "detail": result.detail,
                           "proven_unreachable": result.reason is FailureReason.GOAL_UNREACHABLE,
                           "primitives": len(result.primitives),
                           "cost_s": result.cost_s, "states_expanded": result.states_expanded,
                           "time_s": total, "cpu_time_s": cpu, "search_time_s": result.time_s,
                           "setup_time_s": result.setup_time_s, "risk": result.risk,
                           "risk_open_loop": result.risk_open_loop, "min_clearance_m": result.min_clearance_m,
                           "risk_first": result.risk_first, "margin_m": result.margin_m,
                           "risk_bounded": result.risk_bounded}
    if compare_w1 and result.success:
        # the best plan weight 1 finds with 10x the expansion budget (no flood, no anytime, no risk bound:
        # the cheapest, so the ratio includes what the risk bound's margins cost)
        ref_cfg = replace(config, weight=1.0, anytime=False, flood=False, risk_bound=0.0,
                          max_expansions=10 * config.max_expansions)
        ref = Planner(library, course, ref_cfg).plan(budget_s=10 * config.budget_s)
        row.update({"w1_success": ref.success, "w1_cost_s": ref.cost_s if ref.success else None,
                    "w1_primitives": len(ref.primitives) if ref.success else None,
                    "cost_over_w1": result.cost_s / ref.cost_s if ref.success and ref.cost_s > 0 else None})
    if replan and result.success and result.primitives:
        prim = library.by_name(result.primitives[0])
        pose = _noisy_step(rng, np.asarray(result.poses[0]), np.asarray(prim.mean), np.asarray(prim.cov))
        if planner.checker.pose_free(pose):
            c1 = time.process_time()
            again = planner.replan(pose)
            row.update({"replan_success": again.success, "replan_time_s": again.time_s,
                        "replan_cpu_time_s": time.process_time() - c1,
                        "replan_states_expanded": again.states_expanded})
    return row


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    times = [r["time_s"] for r in rows]
    ok = [r for r in rows if r["success"]]
    replans = [r for r in rows if "replan_time_s" in r]
    reasons: dict[str, int] = {}
    for r in rows:
        if not r["success"]:
            reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    proven = [r for r in rows if r.get("proven_unreachable")]
    budget = [r for r in rows if r["reason"] in ("budget_exceeded", "expansion_limit")]
    open_rows = len(rows) - len(proven)
    ratios = [r["cost_over_w1"] for r in rows if r.get("cost_over_w1") is not None]
    return {
        "courses": len(rows),
        "success_rate": len(ok) / len(rows) if rows else float("nan"),
        "proven_unreachable": len(proven),
        "budget_failures": len(budget),
        "success_rate_not_proven_unreachable": len(ok) / open_rows if open_rows else float("nan"),
        "median_cpu_time_success_s": _percentile([r["cpu_time_s"] for r in ok], 50),
        "median_cpu_time_proof_s": _percentile([r["cpu_time_s"] for r in proven], 50),
        "median_risk": _percentile([r["risk"] for r in ok if r.get("risk") is not None], 50),
        "risk_bounded_share": (sum(bool(r.get("risk_bounded")) for r in ok) / len(ok)) if ok else float("nan"),
        "median_risk_first": _percentile([r["risk_first"] for r in ok if r.get("risk_first") is not None], 50),
        "median_margin_m": _percentile([r.get("margin_m", 0.0) for r in ok], 50),
        "median_min_clearance_m": _percentile([r["min_clearance_m"] for r in ok if r.get("min_clearance_m") is not None], 50),
        "median_cost_over_w1": _percentile(ratios, 50),
        "max_cost_over_w1": max(ratios) if ratios else float("nan"),
        "mean_primitives": float(np.mean([r["primitives"] for r in ok])) if ok else float("nan"),
        "mean_cost_s": float(np.mean([r["cost_s"] for r in ok])) if ok else float("nan"),
        "mean_states_expanded": float(np.mean([r["states_expanded"] for r in rows])) if rows else float("nan"),
        "median_time_s": _percentile(times, 50),
        "p95_time_s": _percentile(times, 95),
        "max_time_s": max(times) if times else float("nan"),
        "median_search_time_s": _percentile([r["search_time_s"] for r in rows], 50),
        "median_cpu_time_s": _percentile([r["cpu_time_s"] for r in rows], 50),
        "p95_cpu_time_s": _percentile([r["cpu_time_s"] for r in rows], 95),
        "failures": reasons,
        "replan_count": len(replans),
        "replan_success_rate": (sum(r["replan_success"] for r in replans) / len(replans)) if replans else float("nan"),
        "median_replan_time_s": _percentile([r["replan_time_s"] for r in replans], 50),
        "p95_replan_time_s": _percentile([r["replan_time_s"] for r in replans], 95),
        "median_replan_cpu_time_s": _percentile([r["replan_cpu_time_s"] for r in replans], 50),
    }


def run_benchmark(sets: dict[str, list[Course]], library: PrimitiveLibrary, config: PlannerConfig,
                  replan: bool = True, seed: int = 0, progress: bool = True, compare_w1: bool = False
                  ) -> dict[str, Any]:
    """Plan every course of every set; returns the bench-plan JSON document."""
    first = next((c for cs in sets.values() for c in cs), None)
    t0 = time.perf_counter()
    if first is not None:
        Planner(library, first, config)  # warm the per-library caches (swept covers, cost table)
    prep = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"platform": library.platform, "primitives": library.names,
                           "config": {k: v for k, v in vars(config).items()}, "library_prep_s": prep,
                           "replan_noise_seed": seed, "sets": {}}
    for name, courses in sets.items():
        rows = [run_course(library, c, config, replan, rng, compare_w1)
                for c in tqdm(courses, desc=name, disable=not progress, leave=False)]
        out["sets"][name] = {**summarise(rows), "rows": rows}
    return out


__all__ = ["FailureReason", "run_benchmark", "run_course", "summarise"]
