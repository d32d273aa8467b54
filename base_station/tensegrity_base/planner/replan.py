"""Re-planning by tracking the last plan (used by :meth:`Planner.replan`).

After a primitive ran, the robot is near, not at, the pose the last plan predicted. From the measured
pose, each step picks the collision-free primitive whose end lands nearest the last plan's next pose
(position error plus ``replan_heading_weight_m_per_rad`` times the heading error), so errors are
corrected instead of accumulated. When no primitive lands within ``replan_max_error_m``, a short
search bridges to the last plan a few poses further on (Euclidean + free-space table heuristic
towards that pose) and tracking resumes; after the last plan's end, or when bridging fails, a search
to the goal finishes the plan. Every motion is collision-checked like the main search's. These short
searches use ``replan_pruning`` (default ``radius``, which measured faster for them than bins).
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from tensegrity_base.planner.heuristic import EuclideanHeuristic, TimeHeuristic
from tensegrity_base.planner.primitive_heuristic import primitive_cost_table
from tensegrity_base.planner.result import PlanResult
from tensegrity_base.planner.search import run_search

if TYPE_CHECKING:
    from tensegrity_base.planner.planner import Planner

BRIDGE_AHEAD = 4  # poses of the last plan to skip when bridging
BRIDGE_TOLERANCE_M = 0.08
MAX_BRIDGES = 3


def track(planner: Planner, x: float, y: float, th: float, targets: list[list[float]]
          ) -> tuple[list[np.ndarray], list[str], int]:
    """Follow ``targets`` (poses) from (x, y, th); returns the poses reached (without the start),
    the primitive names and how many targets were reached."""
    cfg = planner.config
    lam2 = cfg.replan_heading_weight_m_per_rad ** 2
    max_err2 = cfg.replan_max_error_m ** 2
    gx, gy = planner.course.goal
    tol2 = planner.tolerance ** 2
    b = planner.course.boundary
    means = planner.motions.means.tolist()
    swept, checker = planner.swept, planner.checker
    sw_c, sw_r = swept.center.tolist(), (swept.radius + checker.margin).tolist()
    grid = checker.grid
    values, x0, y0, inv_res = grid.values, grid.x0, grid.y0, 1.0 / grid.res  # bounding-disc look-ups
    poses: list[np.ndarray] = []
    names: list[str] = []
    # plain Python per step: 11 candidates are too few for numpy's per-call overhead to pay off
    for n, (tx, ty, tth) in enumerate(targets):
        if (x - gx) ** 2 + (y - gy) ** 2 <= tol2 or not (b.xmin <= x <= b.xmax and b.ymin <= y <= b.ymax):
            return poses, names, n
        c, s = math.cos(th), math.sin(th)
        ranked = []
        for k, (dx, dy, dth) in enumerate(means):
            ex, ey = x + c * dx - s * dy, y + s * dx + c * dy
            e2 = (ex - tx) ** 2 + (ey - ty) ** 2
            da = (th + dth - tth + math.pi) % (2 * math.pi) - math.pi
            ranked.append((e2 + lam2 * da * da, e2, k, ex, ey, th + dth))
        ranked.sort()
        chosen = None
        for _, e2, k, ex, ey, eth in ranked:
            if e2 > max_err2:
                continue
            cx, cy = x + c * sw_c[k][0] - s * sw_c[k][1], y + s * sw_c[k][0] + c * sw_c[k][1]
            if (values[int((cy - y0) * inv_res), int((cx - x0) * inv_res)] > sw_r[k]
                    or checker.motion_free(x, y, th, k, swept)):
                chosen = (k, ex, ey, (eth + math.pi) % (2 * math.pi) - math.pi)
                break
        if chosen is None:
            return poses, names, n
        k, x, y, th = chosen
        poses.append(np.array([x, y, th]))
        names.append(planner.motions.names[k])
    return poses, names, len(targets)


def repair(planner: Planner, pose: np.ndarray, old: np.ndarray, t0: float, c0: float, budget: float
           ) -> PlanResult | None:
    """Track ``old`` (the last plan's poses from where the robot should be now) from ``pose``; None
    when no plan came of it (the caller then searches from scratch)."""
    targets = old[1:].tolist()
    cfg = dataclasses.replace(planner.config, pruning=planner.config.replan_pruning)
    poses, names = [pose], []
    gx, gy = planner.course.goal
    i, bridges, bridge_expanded = 0, 0, 0
    while True:
        got, got_names, n = track(planner, *(float(v) for v in poses[-1]), targets[i:])
        poses += got
        names += got_names
        i += n
        end = poses[-1]
        if (end[0] - gx) ** 2 + (end[1] - gy) ** 2 <= planner.tolerance ** 2:
            return _counted(planner._combined(poses, names, None, t0), bridge_expanded)
        if i >= len(targets) - BRIDGE_AHEAD or bridges >= MAX_BRIDGES:
            break
        j = i + BRIDGE_AHEAD
        target = (float(targets[j][0]), float(targets[j][1]))
        table = primitive_cost_table(planner.motions.means, planner.motions.costs, BRIDGE_TOLERANCE_M)
        heuristic = TimeHeuristic(EuclideanHeuristic(target, BRIDGE_TOLERANCE_M), planner.motions.speed, table)
        remaining = max(budget - (time.thread_time() - c0), 0.0)
        bridge = run_search(tuple(end), target, BRIDGE_TOLERANCE_M, planner.motions, planner.swept,  # type: ignore[arg-type]
                            planner.checker, heuristic.seconds, cfg, min(remaining, 0.25 * budget),
                            max(1, cfg.max_expansions // 4))
        bridges += 1
        bridge_expanded += bridge.states_expanded
        if not bridge.success:
            break
        poses += [np.asarray(p) for p in bridge.poses[1:]]
        names += bridge.primitives
        i = j + 1
    tail = run_search(tuple(poses[-1]), planner.course.goal, planner.tolerance, planner.motions,  # type: ignore[arg-type]
                      planner.swept, planner.checker, planner.heuristic.seconds, cfg,
                      max(budget - (time.thread_time() - c0), 0.0))
    if not tail.success:
        return None
    return _counted(planner._combined(poses, names, tail, t0), bridge_expanded)


def _counted(result: PlanResult, extra: int) -> PlanResult:
    result.states_expanded += extra
    return result
