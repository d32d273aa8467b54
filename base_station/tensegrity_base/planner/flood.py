"""Exhaustive search of the reachable lattice: a plan when A* gave up, or a checkable "no path".

Breadth-first over primitives, one whole frontier per numpy call (collision checks of every
frontier pose and primitive at once), so exhausting a 4 m x 1.6 m course costs well under a second.
States are continuous poses; near-duplicates are merged on a lattice of ``xy_bin_m`` cells and
``heading_bins`` headings over the boundary (the first pose to reach a cell keeps it, in a fixed
order, so the same inputs always give the same answer). The flood ends:

* at the first motion that ends inside the goal region: a plan (fewest primitives on the lattice),
  collision-checked by the same conservative checker as the A* search;
* when no new cell is reached: every lattice cell reachable from the start within the boundary was
  expanded and none holds a pose in the goal region. That is the proof reported as
  ``goal_unreachable`` with the number of cells exhausted, at the lattice's resolution (one pose
  kept per cell, as hybrid A* does: a path that needs two poses of one cell is not found);
* when ``max_cells`` were expanded or ``cpu_cap_s`` of this thread's CPU time passed:
  ``budget_exceeded`` (the space is too large to exhaust with that budget).

Whether the start can move at all is decided here too: the start cell is expanded from the exact
start pose, so the verdict depends on the start only through which motions are free from it.
"""
from __future__ import annotations

import math
import time

import numpy as np

from tensegrity_base.planner.collision import CollisionChecker
from tensegrity_base.planner.motion import MotionTable
from tensegrity_base.planner.result import FailureReason, PlanResult
from tensegrity_base.planner.swept import SweptCovers

CHUNK = 4096  # frontier poses per numpy call (bounded memory: CHUNK x P x discs)


def flood(start: tuple[float, float, float], goal: tuple[float, float], tolerance: float, motions: MotionTable,
          swept: SweptCovers, checker: CollisionChecker, xy_bin_m: float, heading_bins: int, max_cells: int,
          cpu_cap_s: float, fine_factor: int = 1, fine_below_m: float = 0.0) -> PlanResult:
    """Breadth-first flood of the lattice from ``start``; see the module docstring."""
    c0 = time.thread_time()
    t0 = time.perf_counter()
    b = checker.course.boundary
    nx = max(1, math.ceil((b.xmax - b.xmin) / xy_bin_m))
    ny = max(1, math.ceil((b.ymax - b.ymin) / xy_bin_m))
    nt = heading_bins
    inv_xy, inv_th = 1.0 / xy_bin_m, nt / (2.0 * math.pi)
    visited = np.zeros(nx * ny * nt, dtype=bool)
    # near obstacles (pose clearance below fine_below_m) cells are fine_factor times smaller in x and y
    ff = max(1, int(fine_factor))
    fnx, fny = nx * ff, ny * ff
    visited_fine = np.zeros(fnx * fny * nt if ff > 1 else 1, dtype=bool)
    grid = checker.grid
    gx, gy, tol2 = float(goal[0]), float(goal[1]), tolerance * tolerance
    end_x, end_y, end_th = motions.means[:, 0], motions.means[:, 1], motions.means[:, 2]
    costs = motions.costs

    def keys(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        i = np.clip(((x - b.xmin) * inv_xy).astype(np.intp), 0, nx - 1)
        j = np.clip(((y - b.ymin) * inv_xy).astype(np.intp), 0, ny - 1)
        k = ((th + math.pi) * inv_th).astype(np.intp) % nt
        coarse = (i * ny + j) * nt + k
        if ff == 1:
            return coarse
        near = grid.lookup(x, y) < fine_below_m
        fi = np.clip(((x - b.xmin) * (inv_xy * ff)).astype(np.intp), 0, fnx - 1)
        fj = np.clip(((y - b.ymin) * (inv_xy * ff)).astype(np.intp), 0, fny - 1)
        # fine keys are offset past the coarse ones, so one key array serves both tables
        return np.where(near, visited.size + (fi * fny + fj) * nt + k, coarse)

    def seen(k: np.ndarray) -> np.ndarray:
        out = np.empty(k.shape, dtype=bool)
        c = k < visited.size
        out[c] = visited[k[c]]
        out[~c] = visited_fine[k[~c] - visited.size]
        return out

    def mark(k: np.ndarray) -> None:
        c = k < visited.size
        visited[k[c]] = True
        visited_fine[k[~c] - visited.size] = True

    sth = (float(start[2]) + math.pi) % (2 * math.pi) - math.pi
    xs, ys, ths = [np.array([float(start[0])])], [np.array([float(start[1])])], [np.array([sth])]
    parents, prims, gs = [np.array([-1])], [np.array([-1])], [np.array([0.0])]
    mark(keys(xs[0], ys[0], ths[0]))
    frontier = np.array([0])
    base = 0  # global index of the first node of the last layer
    fx, fy, fth, fg = xs[0], ys[0], ths[0], gs[0]
    expanded = generated = 0

    def result(reason: FailureReason, detail: str, chain_end: int = -1) -> PlanResult:
        res = PlanResult(success=reason is FailureReason.NONE, reason=reason, states_expanded=expanded,
                         states_generated=generated, time_s=time.perf_counter() - t0, detail=detail)
        res.cpu_time_s = time.thread_time() - c0
        if chain_end >= 0:
            ax, ay, ath = np.concatenate(xs), np.concatenate(ys), np.concatenate(ths)
            ap, apr, ag = np.concatenate(parents), np.concatenate(prims), np.concatenate(gs)
            chain = []
            n = chain_end
            while n >= 0:
                chain.append(n)
                n = int(ap[n])
            chain.reverse()
            res.poses = [(float(ax[n]), float(ay[n]), float(ath[n])) for n in chain]
            res.primitives = [motions.names[int(apr[n])] for n in chain[1:]]
            res.cost_s = float(ag[chain[-1]])
        return res

    while frontier.size:
        new_x, new_y, new_th, new_par, new_prim, new_g = [], [], [], [], [], []
        for lo in range(0, frontier.size, CHUNK):
            if expanded >= max_cells:
                return result(FailureReason.BUDGET_EXCEEDED,
                              f"lattice flood stopped after {expanded} cells (limit {max_cells}); space too large "
                              "to exhaust")
            if time.thread_time() - c0 > cpu_cap_s:
                return result(FailureReason.BUDGET_EXCEEDED,
                              f"lattice flood stopped after {expanded} cells at the CPU cap of {cpu_cap_s:.1f} s")
            sel = slice(lo, lo + CHUNK)
            x0, y0, t0_, g0 = fx[sel], fy[sel], fth[sel], fg[sel]
            idx = frontier[sel]
            expanded += len(idx)
            free = checker.motions_free(x0, y0, t0_, swept)  # (B, P)
            c, s = np.cos(t0_)[:, None], np.sin(t0_)[:, None]
            ex = x0[:, None] + c * end_x - s * end_y
            ey = y0[:, None] + s * end_x + c * end_y
            eth = (t0_[:, None] + end_th + math.pi) % (2 * math.pi) - math.pi
            bi, pi = np.nonzero(free)
            if not bi.size:
                continue
            ex, ey, eth = ex[bi, pi], ey[bi, pi], eth[bi, pi]
            eg = g0[bi] + costs[pi]
            hit = np.flatnonzero((ex - gx) ** 2 + (ey - gy) ** 2 <= tol2)
            if hit.size:
                q = int(hit[np.argmin(eg[hit])])
                xs.append(ex[q:q + 1])
                ys.append(ey[q:q + 1])
                ths.append(eth[q:q + 1])
                parents.append(idx[bi[q:q + 1]])
                prims.append(pi[q:q + 1])
                gs.append(eg[q:q + 1])
                generated += 1
                total = sum(len(a) for a in xs)
                return result(FailureReason.NONE, f"found by the lattice flood after {expanded} cells", total - 1)
            k = keys(ex, ey, eth)
            fresh = ~seen(k)
            if not fresh.any():
                continue
            k, order = np.unique(k[fresh], return_index=True)  # first arrival per cell, fixed order
            sel_f = np.flatnonzero(fresh)[order]
            mark(k)
            new_x.append(ex[sel_f])
            new_y.append(ey[sel_f])
            new_th.append(eth[sel_f])
            new_par.append(idx[bi[sel_f]])
            new_prim.append(pi[sel_f])
            new_g.append(eg[sel_f])
        if not new_x:
            break
        base = sum(len(a) for a in xs)
        fx, fy, fth, fg = (np.concatenate(a) for a in (new_x, new_y, new_th, new_g))
        xs.append(fx)
        ys.append(fy)
        ths.append(fth)
        parents.append(np.concatenate(new_par))
        prims.append(np.concatenate(new_prim))
        gs.append(fg)
        generated += len(fx)
        frontier = base + np.arange(len(fx))
    return result(FailureReason.GOAL_UNREACHABLE,
                  f"no path: all {expanded} lattice cells ({xy_bin_m * 100:g} cm"
                  + (f", {xy_bin_m * 100 / ff:g} cm where the clearance is below {fine_below_m:g} m" if ff > 1 else "")
                  + f"; {360 / nt:g} deg) reachable from the start within the boundary were expanded and none "
                  "reaches the goal region")
