"""A plan's clearance and its estimated chance of contact, from the primitives' execution covariance.

Clearance: at every planned pose (start and the end of each primitive), the exact distance (m) from
the footprint polygon to the nearest obstacle or the boundary (convex polygons: the smallest
vertex-to-polygon distance either way; circles: centre to polygon minus radius), capped at 0.3 m. The search itself
checks the motions in between conservatively (collision.py), so this is what is left at the poses.

Risk (pose_contact_chance): at each planned end pose, the chance that the primitive's execution
error carries the footprint into an obstacle or out of the boundary, to first order: per obstacle the
error's approach along the normal at the nearest points (position error plus heading error times the
lever arm), a one-dimensional Gaussian, against that obstacle's clearance; obstacles combined by the
union bound; poses combined over the plan as 1 - prod(1 - p_k). Three spreads:

* ``risk`` (closed loop, what the navigation loop does: a fresh pose and a re-plan after every
  primitive): each primitive's own covariance Q_k, no accumulation;
* ``risk_first``: the first primitive's term of it, the part committed before the next pose is
  measured (the planner's chance constraint, ``PlannerConfig.risk_bound``, is on the whole closed-loop
  plan risk; see planner.py);
* ``risk_open_loop``: the error propagated along the plan as if it ran blind, Sigma <- J Sigma J^T +
  R Q_k R^T (first-order SE(2) propagation; R rotates the start frame to the world, J is the
  Jacobian of composing with the mean).

Estimates, not bounds: Gaussian, first order, measured to the planning footprint (larger than the
outline the SIL plant judges contact on), at the end poses (the search checks the motions between
with its conservative slack). base_station/bench/risk_calibration.py compares them with contacts
counted in the SIL plant's own noise and contact rule. Imported tables carry a covariance derived
from Table II (library.py).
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


def _closest_on_polygon(points: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For points (Q, 2) and a convex polygon (V, 2): distance to its boundary (Q,) and the closest
    boundary point (Q, 2)."""
    a = poly[None, :, :]
    e = np.roll(poly, -1, axis=0)[None, :, :] - a
    d = points[:, None, :] - a
    t = np.clip(np.sum(d * e, axis=-1) / np.maximum(np.sum(e * e, axis=-1), 1e-18), 0.0, 1.0)
    foot = a + t[..., None] * e  # (Q, V, 2)
    dist = np.hypot(*(points[:, None, :] - foot).transpose(2, 0, 1))
    k = np.argmin(dist, axis=1)
    idx = np.arange(len(points))
    return dist[idx, k], foot[idx, k]


TIE_M = 0.005  # contact points this close to the nearest one count too (an edge parallel to the obstacle)


def _near_pairs(robot: np.ndarray, other: np.ndarray) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Near points of two disjoint convex polygons: (distance, point on ``robot``, point on ``other``)
    for the nearest pair and for every vertex of either within TIE_M of that distance (so an edge
    facing the obstacle contributes both ends, whose heading errors act in opposite senses)."""
    d1, f1 = _closest_on_polygon(robot, other)  # robot vertices to the obstacle
    d2, f2 = _closest_on_polygon(other, robot)  # obstacle vertices to the robot
    lim = min(float(d1.min()), float(d2.min())) + TIE_M
    return ([(float(d1[i]), robot[i], f1[i]) for i in np.flatnonzero(d1 <= lim)]
            + [(float(d2[j]), f2[j], other[j]) for j in np.flatnonzero(d2 <= lim)])


def _gaps(planner: Planner, pose: np.ndarray) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """For the footprint at one collision-free pose: (clearance d, footprint point p, unit normal n
    from p towards the obstacle or out of the boundary) for each obstacle and each boundary side within
    CLEARANCE_CAP_M."""
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    c, s = math.cos(th), math.sin(th)
    poly = planner.footprint.polygon @ np.array([[c, s], [-s, c]]) + np.array([x, y])
    out = []
    b = planner.course.boundary
    for axis, sign, wall in ((0, -1.0, b.xmin), (0, 1.0, b.xmax), (1, -1.0, b.ymin), (1, 1.0, b.ymax)):
        gap = sign * (wall - poly[:, axis])
        n = np.zeros(2)
        n[axis] = sign
        for k in np.flatnonzero((gap <= gap.min() + TIE_M) & (gap < CLEARANCE_CAP_M)):
            out.append((max(float(gap[k]), 0.0), poly[k], n))
    reach = planner.footprint.circumscribed_radius + CLEARANCE_CAP_M
    centre = np.array([x, y])
    for o in planner.course.obstacles:
        size = 0.5 * math.hypot(*o.size) if isinstance(o, Box) else o.radius
        if math.hypot(x - o.center[0], y - o.center[1]) > reach + size:
            continue
        if isinstance(o, Box):
            pairs = _near_pairs(poly, o.corners())
        else:
            dc, foot = _closest_on_polygon(np.asarray([o.center], dtype=float), poly)
            pairs = [(float(dc[0]) - o.radius, foot[0], np.asarray(o.center, dtype=float))]
        for d, pa, pb in pairs:
            if d >= CLEARANCE_CAP_M:
                continue
            v = pb - pa
            norm = math.hypot(v[0], v[1])
            if norm < 1e-12:  # touching: the direction away from the centre
                v = pa - centre
                norm = max(math.hypot(v[0], v[1]), 1e-12)
            out.append((max(d, 0.0), pa, v / norm))
    return out


def pose_contact_chance(planner: Planner, pose: np.ndarray, cov: np.ndarray) -> float:
    """Estimated chance that an execution error of covariance ``cov`` (3x3, world frame: x, y,
    heading) at ``pose`` brings the footprint into contact: for each nearby obstacle or boundary side
    (its nearest points, and both ends of an edge that faces it), the error's first-order approach towards it, a = n . (dx, dy) + dtheta * n . perp(p - c) (p the
footprint's nearest point, c the robot's centre, n the unit normal towards the obstacle), is a
    one-dimensional Gaussian of variance J cov J^T with J = (n_x, n_y, n . perp(p - c)); its chance of
    exceeding the clearance d is 0.5 erfc(d / (sigma sqrt 2)); the obstacles are combined by the union
    bound (sum, capped at 1)."""
    total = 0.0
    for d, p, n in _gaps(planner, pose):
        lever = p - pose[:2]
        J = np.array([n[0], n[1], -n[0] * lever[1] + n[1] * lever[0]])
        var = float(J @ cov @ J)
        if var <= 0.0:
            total += 1.0 if d <= 0.0 else 0.0
        else:
            total += 0.5 * math.erfc(d / math.sqrt(2.0 * var))
    return min(total, 1.0)


def plan_risk(planner: Planner, result: PlanResult) -> tuple[float, float, float, float]:
    """(smallest footprint clearance at the planned poses (m), closed-loop risk, open-loop risk,
    first-primitive risk).

    The closed-loop risk takes each primitive's own covariance at its planned end pose (a fresh pose
    and a re-plan after every primitive keep the robot within about one primitive's error of the
    plan); the first-primitive risk is its share committed before the next pose is measured; the
    open-loop risk propagates the covariance along the plan, first order in SE(2). The chances per
    pose are combined as 1 - prod(1 - p_k)."""
    poses = np.asarray(result.poses, dtype=float)
    if not len(poses):
        return math.inf, 0.0, 0.0, 0.0
    clear = footprint_clearances(planner, poses).tolist()
    r = planner.footprint.circumscribed_radius
    sigma = np.zeros((3, 3))
    survive_closed = survive_open = 1.0
    first = 0.0
    for k, name in enumerate(result.primitives):
        prim = planner.library.by_name(name)
        th = poses[k, 2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = prim.mean[0], prim.mean[1]
        J = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = R @ np.asarray(prim.cov, dtype=float) @ R.T
        sigma = J @ sigma @ J.T + q
        d = clear[k + 1]
        if d >= CLEARANCE_CAP_M:
            continue
        # beyond NEGLIGIBLE_SIGMAS of the largest possible one-dimensional spread the chance is below 1e-8
        if d < NEGLIGIBLE_SIGMAS * _largest_spread(q, r):
            p_closed = pose_contact_chance(planner, poses[k + 1], q)
            if k == 0:
                first = p_closed
            survive_closed *= 1.0 - p_closed
        if d < NEGLIGIBLE_SIGMAS * _largest_spread(sigma, r):
            survive_open *= 1.0 - pose_contact_chance(planner, poses[k + 1], sigma)
    return float(min(clear)), 1.0 - survive_closed, 1.0 - survive_open, first


NEGLIGIBLE_SIGMAS = 5.7


def _largest_spread(cov: np.ndarray, r: float) -> float:
    """An upper bound on the standard deviation of the approach towards any obstacle: the position
    block's largest axis plus the circumscribed radius times the heading's standard deviation."""
    return math.sqrt(max(float(np.linalg.eigvalsh(cov[:2, :2]).max()), 0.0)) + r * math.sqrt(max(float(cov[2, 2]), 0.0))
