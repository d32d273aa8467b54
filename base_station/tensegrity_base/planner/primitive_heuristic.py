"""Primitive-aware free-space cost-to-go: how long the library needs to bring the robot within the
goal tolerance, ignoring obstacles, as a function of the goal's range and bearing in the robot frame.

Because the goal is a disc with any final heading, the cost-to-go from a pose depends only on the
distance r (m) to the goal centre and the goal's bearing phi (rad) seen from the robot (0 = straight
ahead along the forward roll). So the table is 2-D, small (``r`` up to ``r_max`` every ``dr``, ``n_phi``
bearings) and is filled by value iteration over the primitives' means in well under 0.1 s, once
per (library, tolerance); it is cached. It captures what a distance heuristic cannot: turning in
place costs time, most rolls drift clockwise, and a goal behind the robot needs turns first.
Beyond ``r_max`` the value grows linearly at the table's own far-field cost per metre.

Nearest-bin transitions make the table an approximation of the true lower bound (bins of 2.5 cm and
5 degrees); the planner combines it with the grid distance heuristic by taking the larger.
"""
from __future__ import annotations

import functools
import math

import numpy as np


class PrimitiveCostTable:
    """Cost-to-go (s) over (r, phi); see the module docstring."""

    def __init__(self, means: np.ndarray, costs: np.ndarray, tolerance: float, r_max: float = 3.0,
                 dr: float = 0.025, n_phi: int = 72, max_iterations: int = 2000) -> None:
        means = np.asarray(means, dtype=float)
        self.dr, self.n_phi, self.r_max = dr, n_phi, r_max
        self.dphi = 2 * math.pi / n_phi
        n_r = int(math.ceil(r_max / dr)) + 1
        r = np.arange(n_r) * dr
        phi = -math.pi + np.arange(n_phi) * self.dphi
        R, PHI = np.meshgrid(r, phi, indexing="ij")  # (n_r, n_phi)
        gx, gy = R * np.cos(PHI), R * np.sin(PHI)  # goal in the robot frame
        succ = []
        for dx, dy, dth in np.asarray(means, dtype=float):
            c, s = math.cos(dth), math.sin(dth)
            qx, qy = gx - dx, gy - dy
            nx, ny = c * qx + s * qy, -s * qx + c * qy  # goal in the frame after the primitive
            ir = np.minimum(np.rint(np.hypot(nx, ny) / dr).astype(np.intp), n_r - 1)
            ip = np.rint((np.arctan2(ny, nx) + math.pi) / self.dphi).astype(np.intp) % n_phi
            succ.append(ir * n_phi + ip)
        succ_idx = np.stack(succ)  # (P, n_r, n_phi) flat successor indices
        cost = np.asarray(costs, dtype=float)[:, None, None]
        H = np.full((n_r, n_phi), np.inf)
        goal = R <= tolerance
        H[goal] = 0.0
        for _ in range(max_iterations):
            new = np.min(cost + H.ravel()[succ_idx], axis=0)
            new[goal] = 0.0
            new = np.minimum(new, H)
            if np.array_equal(new, H):
                break
            H = new
        self.table = H
        # far field: the cost per metre straight ahead between r_max / 2 and r_max, never below the
        # fastest primitive's seconds per metre (so the extension stays a lower bound per metre)
        half = n_r // 2
        fastest = float(np.min(np.asarray(costs, dtype=float) / np.maximum(np.hypot(means[:, 0], means[:, 1]), 1e-9)))
        ahead = n_phi // 2  # phi = 0
        slope = (H[-1, ahead] - H[half, ahead]) / (r[-1] - r[half]) if half > 0 else fastest
        self.far_slope = float(max(fastest, slope)) if math.isfinite(slope) else fastest
        self.n_r = n_r

    def lookup(self, r: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """Cost-to-go (s) for goal range r (m) and bearing phi (rad), arrays of one shape."""
        ir = np.minimum(np.rint(r / self.dr).astype(np.intp), self.n_r - 1)
        ip = np.rint((phi + math.pi) / self.dphi).astype(np.intp) % self.n_phi
        out = self.table[ir, ip]
        return out + np.maximum(r - self.r_max, 0.0) * self.far_slope


@functools.lru_cache(maxsize=16)
def _cached(means: tuple[tuple[float, float, float], ...], costs: tuple[float, ...], tolerance: float
            ) -> PrimitiveCostTable:
    return PrimitiveCostTable(np.array(means), np.array(costs), tolerance)


def primitive_cost_table(means: np.ndarray, costs: np.ndarray, tolerance: float) -> PrimitiveCostTable:
    """The table for a library (means (P, 3), costs (P,) s) and goal tolerance (m), cached."""
    key_means = tuple(tuple(float(v) for v in row) for row in np.asarray(means))
    return _cached(key_means, tuple(float(c) for c in np.asarray(costs)), float(tolerance))
