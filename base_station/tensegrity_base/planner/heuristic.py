"""Obstacle-aware distance-to-goal heuristic: grid Dijkstra on obstacles inflated by the inscribed radius.

Computed once per (course, goal, footprint) and reused by every plan and re-plan. Distances are in
metres along an 8-connected grid (no corner cutting) whose cells are free when a robot centred
anywhere in the cell could be collision-free: clearance at the cell centre >= inscribed radius -
half the cell diagonal - the clearance grid's error. So the free region only ever grows relative to
the true one and a passable gap is never closed; the distance under-estimates the true travel
distance up to the 8-connected metric's excess (at most 8 %) and the cell size.

scipy.sparse.csgraph.dijkstra does the search (C speed; a heapq loop in Python costs about ten
times as much on a 200 x 200 grid). All sources are the cells whose centre lies within the goal
tolerance, so the value is a distance to the goal region, not to its centre.

Optionally (``narrow_factor`` > 1) cells whose centre has less clearance than ``wide_radius`` (the
planner passes the circumscribed radius plus the collision margin) cost that factor more to cross. The gap stays open, but the search no longer floods the space in
front of gaps that the inscribed disc passes and the robot, which rolls sideways to its long axis,
does not; this gives up admissibility there (the planner is weighted A* anyway).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from tensegrity_base.course import Boundary
from tensegrity_base.planner.collision import ClearanceGrid
from tensegrity_base.planner.primitive_heuristic import PrimitiveCostTable

LOOKAHEAD = 4


class ObstacleHeuristic:
    """Distance (m) from any point to the goal region around obstacles, on a grid of ``res`` metres."""

    def __init__(self, clearance: ClearanceGrid, boundary: Boundary, goal: tuple[float, float], tolerance: float,
                 inscribed_radius: float, res: float = 0.05, pad_m: float = 1.0,
                 wide_radius: float | None = None, narrow_factor: float = 1.0) -> None:
        self.res = res
        self.goal = (float(goal[0]), float(goal[1]))
        self.tolerance = float(tolerance)
        nx = max(1, math.ceil((boundary.xmax - boundary.xmin) / res))
        ny = max(1, math.ceil((boundary.ymax - boundary.ymin) / res))
        xs = boundary.xmin + (np.arange(nx) + 0.5) * res
        ys = boundary.ymin + (np.arange(ny) + 0.5) * res
        px, py = np.meshgrid(xs, ys)
        slack = res / math.sqrt(2.0) + clearance.error
        c = clearance.lookup(px, py)
        free = c >= inscribed_radius - slack
        # narrow cells (room for the inscribed but maybe not the circumscribed disc) cost more to cross
        factor = np.ones_like(c, dtype=float)
        if wide_radius is not None and narrow_factor != 1.0:
            factor[c < wide_radius] = narrow_factor
        near_goal = np.hypot(px - self.goal[0], py - self.goal[1]) <= max(tolerance, res / math.sqrt(2.0))
        # the cell holding the goal itself is always a source, so a tolerance below res still works
        gj = min(max(int((self.goal[0] - boundary.xmin) / res), 0), nx - 1)
        gi = min(max(int((self.goal[1] - boundary.ymin) / res), 0), ny - 1)
        near_goal[gi, gj] = True
        self.free = free
        self.distance, direction = self._solve(free, near_goal & free, res, self.goal, xs, ys, factor)
        # what lookup returns: a cell's value is its centre's distance and any point in the cell may
        # be up to half a diagonal closer; padded with inf so look-ups near the boundary need no checks
        self._pad = int(math.ceil(pad_m / res))
        self._table = np.pad(np.maximum(self.distance - res / math.sqrt(2.0), 0.0), self._pad,
                             constant_values=np.inf)
        self._direction = np.pad(direction, self._pad)
        self.x0 = boundary.xmin - self._pad * res
        self.y0 = boundary.ymin - self._pad * res
        self.shape = self._table.shape

    @staticmethod
    def _solve(free: np.ndarray, sources: np.ndarray, res: float, goal: tuple[float, float],
               xs: np.ndarray, ys: np.ndarray, factor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance (m) of every cell to the nearest source, and the direction (rad, world) in which
        the shortest path leaves the cell (towards the cell a few steps ahead on it)."""
        ny, nx = free.shape
        if not sources.any():
            return np.full((ny, nx), np.inf), np.zeros((ny, nx))
        idx = np.arange(ny * nx).reshape(ny, nx)
        rows, cols, weights = [], [], []
        # right, up and both diagonals (the graph is undirected); diagonals may not cut a corner
        for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
            i = np.arange(max(0, -di), ny - max(0, di))
            j = np.arange(max(0, -dj), nx - max(0, dj))
            ii, jj = np.meshgrid(i, j, indexing="ij")
            ok = free[ii, jj] & free[ii + di, jj + dj]
            if di and dj:
                ok &= free[ii + di, jj] & free[ii, jj + dj]
            rows.append(idx[ii[ok], jj[ok]])
            cols.append(idx[ii[ok] + di, jj[ok] + dj])
            step = res * (math.sqrt(2.0) if di and dj else 1.0)
            weights.append(step * 0.5 * (factor[ii[ok], jj[ok]] + factor[ii[ok] + di, jj[ok] + dj]))
        n = ny * nx
        graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(n, n)).tocsr()
        dist, pred, _ = dijkstra(graph, directed=False, indices=idx[sources], min_only=True,
                                 return_predecessors=True)
        # follow the predecessor links LOOKAHEAD steps (sources point at themselves), so the
        # direction is not limited to the 8 grid directions
        ahead = np.where(pred >= 0, pred, np.arange(n))
        target = ahead
        for _ in range(LOOKAHEAD - 1):
            target = ahead[target]
        tx, ty = xs[target % nx], ys[target // nx]
        cx, cy = xs[np.arange(n) % nx], ys[np.arange(n) // nx]
        at_source = target == np.arange(n)
        tx = np.where(at_source, goal[0], tx)
        ty = np.where(at_source, goal[1], ty)
        direction = np.arctan2(ty - cy, tx - cx)
        return np.asarray(dist).reshape(ny, nx), direction.reshape(ny, nx)

    def _cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ny, nx = self.shape
        j = np.clip(np.floor((np.asarray(x) - self.x0) / self.res).astype(np.intp), 0, nx - 1)
        i = np.clip(np.floor((np.asarray(y) - self.y0) / self.res).astype(np.intp), 0, ny - 1)
        return i, j

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance (m) to the goal region from each point; inf where the goal cannot be reached."""
        i, j = self._cells(x, y)
        return self._table[i, j]

    def lookup_with_direction(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance (m) as :meth:`lookup`, and the world direction (rad) of the shortest path there."""
        i, j = self._cells(x, y)
        return self._table[i, j], self._direction[i, j]


class EuclideanHeuristic:
    """Straight-line distance (m) to the goal region, ignoring obstacles (for comparison)."""

    def __init__(self, goal: tuple[float, float], tolerance: float) -> None:
        self.goal = (float(goal[0]), float(goal[1]))
        self.tolerance = float(tolerance)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.maximum(np.hypot(np.asarray(x) - self.goal[0], np.asarray(y) - self.goal[1]) - self.tolerance, 0.0)


class TimeHeuristic:
    """Cost-to-go estimate in seconds for the search: the larger of (distance / fastest speed) and,
    optionally, the primitive-aware free-space table looked up at (distance + tolerance, bearing of the
    path direction seen from the robot). With the grid heuristic, distance and direction follow the
    obstacle-aware shortest path; with the Euclidean one, the straight line."""

    def __init__(self, distance: ObstacleHeuristic | EuclideanHeuristic, speed_m_s: float,
                 table: PrimitiveCostTable | None = None) -> None:
        self.distance = distance
        self.inv_speed = 1.0 / speed_m_s
        self.table = table

    def seconds(self, x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        """Estimate (s) for poses given as arrays x, y (m), th (rad) of one shape; inf if unreachable."""
        if self.table is None:
            return self.distance.lookup(x, y) * self.inv_speed
        if isinstance(self.distance, ObstacleHeuristic):
            d, direction = self.distance.lookup_with_direction(x, y)
        else:
            d = self.distance.lookup(x, y)
            direction = np.arctan2(self.distance.goal[1] - y, self.distance.goal[0] - x)
        finite = np.isfinite(d)
        dd = np.where(finite, d, 0.0)
        bearing = direction - th
        h = np.maximum(dd * self.inv_speed, self.table.lookup(dd + self.distance.tolerance, bearing))
        return np.where(finite, h, np.inf)
