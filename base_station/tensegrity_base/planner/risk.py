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
from scipy.special import erfc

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


def _closest(points: np.ndarray, polys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, Q, 2) against convex polygons (n, E, 2) (either may have n = 1 and broadcast):
    distance to each polygon's boundary (n, Q) and the closest boundary point (n, Q, 2)."""
    a = polys[:, None, :, :]
    e = np.roll(polys, -1, axis=1)[:, None, :, :] - a
    d = points[:, :, None, :] - a
    t = np.clip(np.sum(d * e, axis=-1) / np.maximum(np.sum(e * e, axis=-1), 1e-18), 0.0, 1.0)
    foot = a + t[..., None] * e  # (n, Q, E, 2)
    gap = points[:, :, None, :] - foot
    dist = np.sqrt(np.sum(gap * gap, axis=-1))
    k = np.argmin(dist, axis=-1)[..., None]
    return np.take_along_axis(dist, k, axis=-1)[..., 0], np.take_along_axis(foot, k[..., None], axis=2)[:, :, 0, :]


TIE_M = 0.005  # contact points this close to the nearest one count too (an edge parallel to the obstacle)


def _chance(d: np.ndarray, p: np.ndarray, n: np.ndarray, centre: np.ndarray, cov: np.ndarray, mask: np.ndarray
            ) -> np.ndarray:
    """Summed over the last axis where ``mask``: the chance that the error (covariance ``cov``, (N, 3, 3))
    moves point ``p`` (N, K, 2) more than ``d`` (N, K) along the unit normal ``n`` (N, K, 2), to first
    order (position error plus heading error times the lever arm from ``centre`` (N, 2)). Shape (N,)."""
    lever = p - centre[:, None, :]
    J = np.stack([n[..., 0], n[..., 1], -n[..., 0] * lever[..., 1] + n[..., 1] * lever[..., 0]], axis=-1)
    var = np.einsum("nki,nij,nkj->nk", J, cov, J)
    with np.errstate(divide="ignore", invalid="ignore"):
        ch = np.where(var > 0, 0.5 * erfc(d / np.sqrt(2.0 * np.maximum(var, 1e-300))), (d <= 0).astype(float))
    return np.sum(np.where(mask, ch, 0.0), axis=-1)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    fb = fallback / np.maximum(np.linalg.norm(fallback, axis=-1, keepdims=True), 1e-12)
    return np.where(norm > 1e-12, v / np.maximum(norm, 1e-12), fb)


def poses_contact_chance(planner: Planner, poses: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """Estimated chance, per collision-free pose (N, 3), that an execution error of covariance ``covs``
    (N, 3, 3, world frame: x, y, heading) brings the footprint into contact. For each nearby obstacle
    or boundary side (its nearest points, and both ends of an edge that faces it), the error's
    first-order approach towards it, a = n . (dx, dy) + dtheta * n . perp(p - c) (p the footprint's near
    point, c the robot's centre, n the unit normal towards the obstacle), is a one-dimensional Gaussian
    of variance J cov J^T with J = (n_x, n_y, n . perp(p - c)); its chance of exceeding the clearance d
    is 0.5 erfc(d / (sigma sqrt 2)); the near points are combined by the union bound (sum, capped at 1)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    covs = np.broadcast_to(np.asarray(covs, dtype=float), (len(poses), 3, 3))
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    fp = planner.footprint.polygon
    poly = np.stack([poses[:, 0:1] + c * fp[None, :, 0] - s * fp[None, :, 1],
                     poses[:, 1:2] + s * fp[None, :, 0] + c * fp[None, :, 1]], axis=-1)  # (N, V, 2)
    centre = poses[:, :2]
    total = np.zeros(len(poses))
    b = planner.course.boundary
    for axis, sign, wall in ((0, -1.0, b.xmin), (0, 1.0, b.xmax), (1, -1.0, b.ymin), (1, 1.0, b.ymax)):
        gap = sign * (wall - poly[..., axis])  # (N, V)
        mask = (gap <= gap.min(axis=1, keepdims=True) + TIE_M) & (gap < CLEARANCE_CAP_M)
        n = np.zeros_like(poly)
        n[..., axis] = sign
        total += _chance(np.maximum(gap, 0.0), poly, n, centre, covs, mask)
    reach = planner.footprint.circumscribed_radius + CLEARANCE_CAP_M
    for o in planner.course.obstacles:
        size = 0.5 * math.hypot(*o.size) if isinstance(o, Box) else o.radius
        near = np.flatnonzero(np.hypot(poses[:, 0] - o.center[0], poses[:, 1] - o.center[1]) <= reach + size)
        if not near.size:
            continue
        sub, cen, cov = poly[near], centre[near], covs[near]
        if isinstance(o, Box):
            corners = o.corners()[None, :, :]
            dA, qA = _closest(sub, corners)  # footprint vertices to the box: (n, V)
            dB, pB = _closest(corners, sub)  # box corners to the footprint: (n, 4)
            lim = np.minimum(dA.min(axis=1), dB.min(axis=1))[:, None] + TIE_M
            d = np.concatenate([dA, dB], axis=1)
            p = np.concatenate([sub, pB], axis=1)
            q = np.concatenate([qA, np.broadcast_to(corners, pB.shape)], axis=1)
            mask = (d <= lim) & (d < CLEARANCE_CAP_M)
        else:
            ctr = np.asarray(o.center, dtype=float)[None, None, :]
            dc, p = _closest(ctr, sub)  # (n, 1)
            d = dc - o.radius
            q = np.broadcast_to(ctr, p.shape)
            mask = d < CLEARANCE_CAP_M
        n = _unit(q - p, p - cen[:, None, :])
        total[near] += _chance(np.maximum(d, 0.0), p, n, cen, cov, mask)
    return np.minimum(total, 1.0)


def pose_contact_chance(planner: Planner, pose: np.ndarray, cov: np.ndarray) -> float:
    """:func:`poses_contact_chance` for one pose (3,) and covariance (3, 3)."""
    return float(poses_contact_chance(planner, np.asarray(pose, dtype=float)[None, :],
                                      np.asarray(cov, dtype=float)[None, :, :])[0])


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
    clear = footprint_clearances(planner, poses)
    K = len(result.primitives)
    q = np.zeros((K, 3, 3))
    sigma = np.zeros((K, 3, 3))
    acc = np.zeros((3, 3))
    for k, name in enumerate(result.primitives):
        prim = planner.library.by_name(name)
        th = poses[k, 2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = prim.mean[0], prim.mean[1]
        J = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q[k] = R @ np.asarray(prim.cov, dtype=float) @ R.T
        acc = J @ acc @ J.T + q[k]
        sigma[k] = acc
    ends, d = poses[1:K + 1], clear[1:K + 1]
    r = planner.footprint.circumscribed_radius
    p_closed, p_open = np.zeros(K), np.zeros(K)
    # beyond NEGLIGIBLE_SIGMAS of the largest possible one-dimensional spread the chance is below 1e-8
    for p_out, covs in ((p_closed, q), (p_open, sigma)):
        look = np.flatnonzero((d < CLEARANCE_CAP_M) & (d < NEGLIGIBLE_SIGMAS * _largest_spread(covs, r)))
        if look.size:
            p_out[look] = poses_contact_chance(planner, ends[look], covs[look])
    return (float(clear.min()), 1.0 - float(np.prod(1.0 - p_closed)), 1.0 - float(np.prod(1.0 - p_open)),
            float(p_closed[0]) if K else 0.0)


NEGLIGIBLE_SIGMAS = 5.7


def _largest_spread(covs: np.ndarray, r: float) -> np.ndarray:
    """Per covariance (K, 3, 3): an upper bound on the standard deviation of the approach towards any
    obstacle, the position block's largest axis plus the circumscribed radius times the heading's."""
    return (np.sqrt(np.maximum(np.linalg.eigvalsh(covs[:, :2, :2])[:, -1], 0.0))
            + r * np.sqrt(np.maximum(covs[:, 2, 2], 0.0)))
