"""A plan's clearance and its estimated chance of contact, from the primitives' execution covariance.

Clearance: at every pose the search checked along every primitive of the plan (start frame samples,
motion.py), the footprint's tight disc cover against the clearance grid: min(clearance at a disc
centre - disc radius), a lower bound on the true distance (m) to the nearest obstacle or boundary.

Risk: the pose error is propagated along the plan as if it ran open loop (no re-planning): after
primitive k, Sigma <- J Sigma J^T + R Q_k R^T (first-order SE(2) propagation; Q_k is the primitive's
``cov`` in its start frame, R its rotation to the world, J the Jacobian of composing with the mean).
At each planned pose the chance that the error carries the footprint across its clearance d is taken
as P(|e| > d) for a Gaussian e of standard deviation sqrt(lambda_max(position block)) + r * sigma_theta
(r: circumscribed radius: a turn moves the outline by at most r times the angle), and the plan's
risk is 1 - prod(1 - p_k) over its poses. It is an estimate, neither a bound nor exact: the closed loop
re-plans after every primitive, which resets the spread, so its real risk per primitive is the first
term alone. Imported tables carry a covariance derived from Table II (library.py).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from tensegrity_base.planner.motion import compose

if TYPE_CHECKING:
    from tensegrity_base.planner.planner import Planner
    from tensegrity_base.planner.result import PlanResult


def footprint_clearance(planner: Planner, poses: np.ndarray) -> np.ndarray:
    """Lower bound of the footprint's clearance (m) at poses (N, 3)."""
    fp, grid = planner.footprint, planner.checker.grid
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    cx, cy = fp.disc_centers[:, 0], fp.disc_centers[:, 1]
    wx = poses[:, 0:1] + c * cx - s * cy
    wy = poses[:, 1:2] + s * cx + c * cy
    return np.min(grid.lookup(wx, wy) - grid.error - fp.disc_radii, axis=1)


def plan_risk(planner: Planner, result: PlanResult) -> tuple[float, float]:
    """(smallest footprint clearance along the plan (m), estimated chance of contact)."""
    poses = np.asarray(result.poses, dtype=float)
    if len(poses) < 2:
        return float(footprint_clearance(planner, poses[:1])[0]) if len(poses) else math.inf, 0.0
    lib = planner.library
    r = planner.footprint.circumscribed_radius
    sigma = np.zeros((3, 3))
    survive = 1.0
    lowest = math.inf
    for k, name in enumerate(result.primitives):
        start = poses[k]
        prim = lib.by_name(name)
        i = planner.motions.names.index(name)
        along = compose(start[None, :], planner.motions.samples[i])
        d_along = footprint_clearance(planner, along)
        lowest = min(lowest, float(d_along.min()))
        th = start[2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = prim.mean[0], prim.mean[1]
        J = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        sigma = J @ sigma @ J.T + R @ np.asarray(prim.cov, dtype=float) @ R.T
        spread = math.sqrt(max(float(np.linalg.eigvalsh(sigma[:2, :2]).max()), 0.0)) + r * math.sqrt(max(sigma[2, 2], 0.0))
        d = max(float(d_along[-1]), 0.0)
        p = 1.0 if spread <= 0 and d <= 0 else (0.0 if spread <= 0 else math.erfc(d / (spread * math.sqrt(2.0))))
        survive *= 1.0 - min(p, 1.0)
    return lowest, 1.0 - survive
