"""Registration of one end cap: a sphere of known radius fitted to the cap's visible points.

The camera sees at most the near half of a cap (often less: motor housings and tendons cover
parts of it), so the centre is fitted as the point at distance `radius` from every surface point,
with Huber weights, started behind the points' centroid along the viewing ray. Written by hand
(a few lines of Gauss-Newton on 3 unknowns) because calling scipy per cap would cost more time
than the whole fit; the joint optimisation over all caps uses scipy.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

HUBER_M = 0.003
RMS_SCALE_M = 0.004
MIN_POINTS = 5


@dataclass(frozen=True)
class CapFit:
    """Fitted centre (3,) world metres, rms radial residual (m), points used, confidence in [0, 1]."""

    centre: np.ndarray
    rms_m: float
    n_points: int
    confidence: float


def fit_sphere(points: np.ndarray, radius: float, camera_pos: np.ndarray, fx: float,
               iterations: int = 8) -> CapFit:
    """Fit a sphere of known radius to surface points (N, 3) seen from `camera_pos` (3,).

    fx (pixels) sizes the expected blob: confidence = visible fraction (capped at 1) times a factor
    that falls as the radial residuals grow.
    """
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    mean = pts.mean(axis=0)
    view = mean - camera_pos
    dist = float(np.linalg.norm(view))
    view /= max(dist, 1e-9)
    c = mean + 0.5 * radius * view
    expected_px = math.pi * (fx * radius / max(dist, 1e-3)) ** 2
    if n < MIN_POINTS:
        return CapFit(c, float("nan"), n, 0.2 * min(1.0, n / expected_px))
    # Depth noise moves a point along its pixel's ray, so the residual is measured along the ray: the
    # observed distance from the camera minus the distance at which the ray meets the sphere. (The
    # radial residual |p - c| - r is biased by that noise: about 3 mm towards the camera at 5 mm of
    # depth noise.) A ray that misses the sphere uses the radial residual.
    ray = pts - camera_pos
    t_obs = np.linalg.norm(ray, axis=1)
    u = ray / np.maximum(t_obs, 1e-9)[:, None]
    for _ in range(iterations):
        w = c - camera_pos
        b = u @ w
        disc = b * b - (float(w @ w) - radius * radius)
        hit = disc > 0
        s = np.sqrt(np.where(hit, disc, 0.0))
        res = np.where(hit, t_obs - (b - s), 0.0)
        J = np.zeros((n, 3))
        s_safe = np.maximum(s, 0.3 * radius)[:, None]
        J[hit] = -(u[hit] - (b[hit, None] * u[hit] - w) / s_safe[hit])
        if np.any(~hit):
            diff = pts[~hit] - c
            d = np.maximum(np.linalg.norm(diff, axis=1), 1e-9)
            res[~hit] = d - radius
            J[~hit] = -diff / d[:, None]
        w_h = np.where(np.abs(res) <= HUBER_M, 1.0, HUBER_M / np.maximum(np.abs(res), 1e-12))
        H = (J * w_h[:, None]).T @ J + 1e-9 * np.eye(3)
        g = (J * w_h[:, None]).T @ res
        step = np.linalg.solve(H, -g)
        c = c + step
        if np.linalg.norm(step) < 1e-6:
            break
    d = np.linalg.norm(pts - c, axis=1)
    res = d - radius
    rms = float(np.sqrt(np.mean(np.minimum(res * res, (3 * HUBER_M) ** 2))))
    # A fit that slid towards the camera (centre in front of the surface) is wrong: fall back.
    if float((c - mean) @ view) < 0.0 or not np.all(np.isfinite(c)):
        c = mean + 0.5 * radius * view
        rms = RMS_SCALE_M * 2
    conf = min(1.0, n / (0.4 * expected_px)) * math.exp(-0.5 * (rms / RMS_SCALE_M) ** 2)
    return CapFit(c, rms, n, float(conf))
