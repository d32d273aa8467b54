"""A* over SE(2) with motion primitives as edges (the search loop only; see planner.py for the API).

Nodes are continuous poses (x, y, heading); near-duplicates are merged by one of three rules
(``PlannerConfig.pruning``): hashed (x, y, heading) bins, or the paper's radius rule over expanded
poses (heading-aware or, as published, position only), kept incrementally in a spatial hash so
nothing is rebuilt per pop. Successors of a node are generated for all primitives at once: their
swept areas (swept.py) are checked against the clearance grid in one vectorised call. The goal test is applied when
a node is popped (so with weight 1, batch 1 and an admissible heuristic the plan is cost-optimal)
and, with ``early_goal_test``, also when a successor is generated (the cheapest successor inside the
goal region ends the search at once: a little cost for a much shorter end game).
With ``expand_batch`` > 1 the best few open nodes are popped and expanded in one numpy call, which
amortises numpy's per-call overhead (the dominant cost at this problem size).
"""
from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable

import numpy as np

from tensegrity_base.planner.collision import CollisionChecker
from tensegrity_base.planner.config import PlannerConfig
from tensegrity_base.planner.motion import MotionTable
from tensegrity_base.planner.result import FailureReason, PlanResult
from tensegrity_base.planner.swept import SweptCovers

TWO_PI = 2.0 * math.pi
NO_DISC_PASSAGE = ("no path: not even a disc of the footprint's inscribed radius, which every pose of the robot "
                   "contains, can go from the start to the goal region (obstacle-aware grid)")


class _RadiusClosedList:
    """Expanded poses in a spatial hash of ``radius``-sized cells; query: any within radius (and
    within ``heading`` rad when heading-aware)? Replaces the paper's KD-tree rebuilt on every pop."""

    def __init__(self, radius: float, heading: float | None) -> None:
        self.inv, self.r2 = 1.0 / radius, radius * radius
        self.heading = math.pi if heading is None else heading  # pi: any heading counts as near
        self.cells: dict[tuple[int, int], list[tuple[float, float, float]]] = {}

    def near(self, x: float, y: float, th: float) -> bool:
        cx, cy = int(math.floor(x * self.inv)), int(math.floor(y * self.inv))
        r2, hd, cells = self.r2, self.heading, self.cells
        for i in (cx - 1, cx, cx + 1):
            for j in (cy - 1, cy, cy + 1):
                entries = cells.get((i, j))
                if entries is None:
                    continue
                for px, py, pth in entries:
                    dx, dy = px - x, py - y
                    if dx * dx + dy * dy <= r2 and abs((pth - th + math.pi) % TWO_PI - math.pi) <= hd:
                        return True
        return False

    def add(self, x: float, y: float, th: float) -> None:
        key = (int(math.floor(x * self.inv)), int(math.floor(y * self.inv)))
        entries = self.cells.get(key)
        if entries is None:
            self.cells[key] = [(x, y, th)]
        else:
            entries.append((x, y, th))


def run_search(start: tuple[float, float, float], goal: tuple[float, float], tolerance: float,
               motions: MotionTable, swept: SweptCovers, checker: CollisionChecker,
               heuristic_s: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
               config: PlannerConfig, budget_s: float, max_expansions: int | None = None) -> PlanResult:
    """Plan from ``start`` to within ``tolerance`` (m) of ``goal``. The budget is ``max_expansions``
    states (default ``config.max_expansions``; the same inputs give the same answer on an idle or a
    busy machine), with ``budget_s`` seconds of this thread's CPU time as a secondary cap (checked
    every ``config.check_every`` expansions)."""
    t0 = time.perf_counter()
    c0 = time.thread_time()
    deadline = c0 + budget_s  # CPU time of this thread: a busy machine slows the clock, not the verdict
    max_expansions = config.max_expansions if max_expansions is None else max_expansions
    sx, sy, sth = float(start[0]), float(start[1]), float((start[2] + math.pi) % TWO_PI - math.pi)

    def done(reason: FailureReason, expanded: int = 0, generated: int = 0, node: int = -1, detail: str = ""
             ) -> PlanResult:
        res = PlanResult(success=reason is FailureReason.NONE, reason=reason, states_expanded=expanded,
                         states_generated=generated, time_s=time.perf_counter() - t0, expansion_log=log,
                         detail=detail, cpu_time_s=time.thread_time() - c0)
        if node >= 0:
            chain = []
            while node >= 0:
                chain.append(node)
                node = parent[node]
            chain.reverse()
            res.poses = [(px[n], py[n], pth[n]) for n in chain]
            res.primitives = [motions.names[prim[n]] for n in chain[1:]]
            res.cost_s = g[chain[-1]]
        return res

    log: list[tuple[float, float, float]] | None = [] if config.log_expansions else None
    px, py, pth, g, parent, prim = [sx], [sy], [sth], [0.0], [-1], [-1]
    # the grid check is conservative; a start it doubts is judged by exact geometry (a measured pose
    # near an obstacle must not end the run while motions away from the obstacle are still free)
    if not checker.pose_free(np.array([sx, sy, sth])) and checker.course.contains_collision(
            (sx, sy, sth), checker.footprint):
        return done(FailureReason.START_IN_COLLISION, detail="the footprint at the start touches an obstacle or "
                    "leaves the boundary (exact geometry)")
    weight = config.weight
    h0 = float(heuristic_s(np.array([sx]), np.array([sy]), np.array([sth]))[0])
    if not math.isfinite(h0):
        return done(FailureReason.GOAL_UNREACHABLE, detail=NO_DISC_PASSAGE)

    bins = config.pruning == "bins"
    xy_bin, th_bin = config.xy_bin_m, TWO_PI / config.heading_bins
    closed_bins: set[tuple[int, int, int]] = set()
    best_g: dict[tuple[int, int, int], float] = {}
    radius_closed = None if bins else _RadiusClosedList(
        config.xy_bin_m, config.prune_heading_rad if config.pruning == "radius" else None)

    inv_xy, inv_th = 1.0 / xy_bin, 1.0 / th_bin

    def key_of(x: float, y: float, th: float) -> tuple[int, int, int]:
        return (int(math.floor(x * inv_xy)), int(math.floor(y * inv_xy)), int(math.floor((th + math.pi) * inv_th)))

    gx, gy, tol2 = float(goal[0]), float(goal[1]), tolerance * tolerance
    P = len(motions.names)
    end_x, end_y, end_th = motions.means[None, :, 0], motions.means[None, :, 1], motions.means[None, :, 2]
    costs = motions.costs.tolist()
    open_heap: list[tuple[float, float, int]] = [(weight * h0, 0.0, 0)]
    if bins:
        best_g[key_of(sx, sy, sth)] = 0.0
    expanded = generated = 0
    batch = config.expand_batch
    early_goal = config.early_goal_test
    clearance_cost = config.clearance_cost_s
    r_circ = checker.footprint.circumscribed_radius
    inv_pref = 1.0 / config.preferred_clearance_m
    next_check = config.check_every
    while open_heap:
        # pop up to `batch` open nodes (goal-testing each) and expand them together
        nodes: list[int] = []
        while open_heap and len(nodes) < batch:
            _, _, n = heapq.heappop(open_heap)
            x, y, th = px[n], py[n], pth[n]
            if bins:
                k = key_of(x, y, th)
                if k in closed_bins:
                    continue
                closed_bins.add(k)
            else:
                if radius_closed.near(x, y, th):
                    continue
                radius_closed.add(x, y, th)
            if (x - gx) ** 2 + (y - gy) ** 2 <= tol2:
                return done(FailureReason.NONE, expanded, generated, n)
            nodes.append(n)
            if log is not None:
                log.append((x, y, th))
        if not nodes:
            break
        expanded += len(nodes)
        if expanded >= next_check:
            next_check = expanded + config.check_every
            if expanded >= max_expansions:
                return done(FailureReason.BUDGET_EXCEEDED, expanded, generated,
                            detail=f"A* stopped at its budget of {max_expansions} expansions")
            if time.thread_time() > deadline:
                return done(FailureReason.BUDGET_EXCEEDED, expanded, generated,
                            detail=f"A* stopped at the CPU cap of {budget_s:.2f} s after {expanded} expansions")
        nx0 = np.array([px[n] for n in nodes])
        ny0 = np.array([py[n] for n in nodes])
        nt0 = np.array([pth[n] for n in nodes])
        free = checker.motions_free(nx0, ny0, nt0, swept).ravel()
        c, s = np.cos(nt0)[:, None], np.sin(nt0)[:, None]
        ex = (nx0[:, None] + c * end_x - s * end_y).ravel()
        ey = (ny0[:, None] + s * end_x + c * end_y).ravel()
        eth = ((nt0[:, None] + end_th + math.pi) % TWO_PI - math.pi).ravel()
        if early_goal:
            hit = np.flatnonzero(free & ((ex - gx) ** 2 + (ey - gy) ** 2 <= tol2))
            if hit.size:
                gs = [g[nodes[q // P]] + costs[q % P] for q in hit.tolist()]
                q = int(hit[int(np.argmin(gs))])
                px.append(float(ex[q]))
                py.append(float(ey[q]))
                pth.append(float(eth[q]))
                g.append(min(gs))
                parent.append(nodes[q // P])
                prim.append(q % P)
                return done(FailureReason.NONE, expanded, generated + 1, len(px) - 1)
        fh = heuristic_s(ex, ey, eth) * weight
        if clearance_cost:
            room = checker.grid.lookup_unchecked(ex, ey) - r_circ
            penalty = (clearance_cost * np.clip(1.0 - room * inv_pref, 0.0, 1.0)).tolist()
        ok = np.flatnonzero(free & np.isfinite(fh))
        if not ok.size:
            continue
        if bins:
            kx = np.floor(ex[ok] * inv_xy).astype(np.intp).tolist()
            ky = np.floor(ey[ok] * inv_xy).astype(np.intp).tolist()
            kt = np.floor((eth[ok] + math.pi) * inv_th).astype(np.intp).tolist()
        exl, eyl, ethl, fhl = ex[ok].tolist(), ey[ok].tolist(), eth[ok].tolist(), fh[ok].tolist()
        for m, q in enumerate(ok.tolist()):
            n, p = nodes[q // P], q % P
            gn = g[n] + costs[p] + (penalty[q] if clearance_cost else 0.0)
            if bins:
                k = (kx[m], ky[m], kt[m])
                if k in closed_bins or best_g.get(k, math.inf) <= gn:
                    continue
                best_g[k] = gn
            elif radius_closed.near(exl[m], eyl[m], ethl[m]):
                continue
            px.append(exl[m])
            py.append(eyl[m])
            pth.append(ethl[m])
            g.append(gn)
            parent.append(n)
            prim.append(p)
            generated += 1
            heapq.heappush(open_heap, (gn + fhl[m], -gn, len(px) - 1))
    return done(FailureReason.GOAL_UNREACHABLE, expanded, generated,
                detail=f"A* open list empty after {expanded} expansions (pruned search: not a proof)")
