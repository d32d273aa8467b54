"""A plan's clearance and its estimated chance of contact, from the primitives' execution covariance.

Clearance: at every planned pose (start and the end of each primitive), the exact distance (m) from
the footprint polygon to the nearest obstacle or the boundary (convex polygons: the smallest
vertex-to-polygon distance either way; circles: centre to polygon minus radius), capped at 0.3 m. The search itself
checks the motions in between conservatively (collision.py), so this is what is left at the poses.

Risk: the chance that the execution error of a primitive carries the footprint across the clearance
at its end pose, P(e > d) for a one-dimensional Gaussian e (towards the nearest obstacle) of standard deviation sqrt(lambda_max(position block))
+ r * sigma_theta (r: the circumscribed radius: a heading error moves the outline by at most r times
the angle), combined over the plan as 1 - prod(1 - p_k). Two spreads:

* ``risk`` (closed loop, what the navigation loop does: a fresh pose and a re-plan after every
  primitive): each primitive's own covariance Q_k, no accumulation;
* ``risk_open_loop``: the error propagated along the plan as if it ran blind, Sigma <- J Sigma J^T +
  R Q_k R^T (first-order SE(2) propagation; R rotates the start frame to the world, J is the
  Jacobian of composing with the mean).

Estimates, neither bounds nor exact (Gaussian, one direction towards the nearest obstacle). Imported
tables carry a covariance derived from Table II (library.py).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from tensegrity_base.course import Box

if TYPE_CHECKING:
    from tensegrity_base.planner.planner import Planner
    from tensegrity_base.planner.result import PlanResult


def _points_to_polygons(points: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """Distance from each of Q points (Q, 2) to each of N convex polygons (N, V, 2) given by their
    boundary (exact for points outside; the callers only use it for non-overlapping shapes): (N, Q)."""
    a = polys[:, None, :, :]  # (N, 1, V, 2)
    e = np.roll(polys, -1, axis=1)[:, None, :, :] - a
    d = points[None, :, None, :] - a  # (N, Q, V, 2)
    t = np.clip(np.sum(d * e, axis=-1) / np.maximum(np.sum(e * e, axis=-1), 1e-18), 0.0, 1.0)
    gap = d - t[..., None] * e
    return np.sqrt(np.min(np.sum(gap * gap, axis=-1), axis=-1))


CLEARANCE_CAP_M = 0.3  # clearances are reported up to this; farther obstacles are not looked at


def footprint_clearances(planner: Planner, poses: np.ndarray) -> np.ndarray:
    """Exact distance (m) from the footprint at each pose (N, 3) to the nearest obstacle or the
    boundary, capped at CLEARANCE_CAP_M, for poses known to be collision-free (a plan's): an
    obstacle corner inside the footprint would not be seen."""
    course = planner.course
    poly = planner.footprint.polygon
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    wx = poses[:, 0:1] + c * poly[None, :, 0] - s * poly[None, :, 1]
    wy = poses[:, 1:2] + s * poly[None, :, 0] + c * poly[None, :, 1]
    polys = np.stack([wx, wy], axis=-1)  # (N, V, 2)
    b = course.boundary
    d = np.minimum.reduce([wx.min(axis=1) - b.xmin, b.xmax - wx.max(axis=1), wy.min(axis=1) - b.ymin,
                           b.ymax - wy.max(axis=1), np.full(len(poses), CLEARANCE_CAP_M)])
    reach = planner.footprint.circumscribed_radius + CLEARANCE_CAP_M
    for o in course.obstacles:
        size = 0.5 * math.hypot(*o.size) if isinstance(o, Box) else o.radius
        near = np.hypot(poses[:, 0] - o.center[0], poses[:, 1] - o.center[1]) <= reach + size
        if not near.any():
            continue
        sub = polys[near]
        if isinstance(o, Box):
            dd = np.minimum(o.distance(sub).min(axis=1), _points_to_polygons(o.corners(), sub).min(axis=1))
        else:
            dd = _points_to_polygons(np.asarray([o.center], dtype=float), sub)[:, 0] - o.radius
        d[near] = np.minimum(d[near], dd)
    return np.maximum(d, 0.0)


def _p_contact(d: float, cov: np.ndarray, r: float) -> float:
    spread = math.sqrt(max(float(np.linalg.eigvalsh(cov[:2, :2]).max()), 0.0)) + r * math.sqrt(max(cov[2, 2], 0.0))
    if spread <= 0:
        return 1.0 if d <= 0 else 0.0
    return min(1.0, 0.5 * math.erfc(d / (spread * math.sqrt(2.0))))  # one-sided: towards the obstacle


def plan_risk(planner: Planner, result: PlanResult) -> tuple[float, float, float]:
    """(smallest footprint clearance at the planned poses (m), closed-loop risk, open-loop risk)."""
    poses = np.asarray(result.poses, dtype=float)
    if not len(poses):
        return math.inf, 0.0, 0.0
    clear = footprint_clearances(planner, poses).tolist()
    r = planner.footprint.circumscribed_radius
    sigma = np.zeros((3, 3))
    survive_closed = survive_open = 1.0
    for k, name in enumerate(result.primitives):
        prim = planner.library.by_name(name)
        th = poses[k, 2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = prim.mean[0], prim.mean[1]
        J = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = R @ np.asarray(prim.cov, dtype=float) @ R.T
        sigma = J @ sigma @ J.T + q
        survive_closed *= 1.0 - _p_contact(clear[k + 1], q, r)
        survive_open *= 1.0 - _p_contact(clear[k + 1], sigma, r)
    return float(min(clear)), 1.0 - survive_closed, 1.0 - survive_open
