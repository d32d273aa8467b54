"""Analytic ray casting of spheres, finite cylinders, discs and boxes (numpy, vectorised).

Rays are o + t d with d (..., 3) scaled so that t is the camera depth (d = R_wc @ (x', y', 1)).
Each function returns (t, normal) with t = inf where the ray misses; normals are unit, world frame.
"""
from __future__ import annotations

import numpy as np

INF = np.inf


def sphere(o: np.ndarray, d: np.ndarray, center: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit of rays with a sphere."""
    w = o - center
    a = np.einsum("...k,...k->...", d, d)
    b = 2.0 * (d @ w)
    c = float(w @ w) - radius * radius
    disc = b * b - 4.0 * a * c
    hit = disc >= 0.0
    t = np.full(a.shape, INF)
    t[hit] = (-b[hit] - np.sqrt(disc[hit])) / (2.0 * a[hit])
    t[t <= 0.0] = INF
    n = (o + t[..., None] * d - center) / radius
    return t, n


def cylinder(o: np.ndarray, d: np.ndarray, p0: np.ndarray, p1: np.ndarray, radius: float,
             closed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit of rays with a finite cylinder from p0 to p1 (with end discs when closed)."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return np.full(d.shape[:-1], INF), np.zeros(d.shape)
    a_hat = axis / length
    w = o - p0
    da = d @ a_hat
    d_perp = d - da[..., None] * a_hat
    w_perp = w - float(w @ a_hat) * a_hat
    A = np.einsum("...k,...k->...", d_perp, d_perp)
    B = 2.0 * (d_perp @ w_perp)
    C = float(w_perp @ w_perp) - radius * radius
    disc = B * B - 4.0 * A * C
    ok = (disc >= 0.0) & (A > 1e-18)
    t = np.full(A.shape, INF)
    t[ok] = (-B[ok] - np.sqrt(disc[ok])) / (2.0 * A[ok])
    s = float(w @ a_hat) + t * da
    t[(s < 0.0) | (s > length) | (t <= 0.0)] = INF
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    rel = p - p0
    n = rel - (rel @ a_hat)[..., None] * a_hat
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    if closed:
        for centre, sign in ((p0, -1.0), (p1, 1.0)):
            td, _ = disc_hit(o, d, centre, sign * a_hat, radius)
            better = td < t
            t = np.where(better, td, t)
            n = np.where(better[..., None], sign * a_hat, n)
    return t, n


def disc_hit(o: np.ndarray, d: np.ndarray, centre: np.ndarray, normal: np.ndarray,
             radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Hit of rays with a flat disc."""
    denom = d @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((centre - o) @ normal) / denom
    t = np.where(np.abs(denom) > 1e-12, t, INF)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    t = np.where((np.linalg.norm(p - centre, axis=-1) <= radius) & (t > 0.0), t, INF)
    return t, np.broadcast_to(normal, d.shape)


def box(o: np.ndarray, d: np.ndarray, center: np.ndarray, half: np.ndarray,
        R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit with an oriented box (centre (3,), half sizes (3,), world-from-box rotation R)."""
    ol = R.T @ (o - center)
    dl = d @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dl
        t1 = (-half - ol) * inv
        t2 = (half - ol) * inv
    tmin = np.minimum(t1, t2)
    tmax = np.maximum(t1, t2)
    tmin = np.where(np.isnan(tmin), -INF, tmin)
    tmax = np.where(np.isnan(tmax), INF, tmax)
    t_near = tmin.max(axis=-1)
    t_far = tmax.min(axis=-1)
    hit = (t_near <= t_far) & (t_near > 0.0)
    t = np.where(hit, t_near, INF)
    face = np.argmax(tmin, axis=-1)
    nl = np.zeros(d.shape)
    np.put_along_axis(nl, face[..., None], -np.sign(np.take_along_axis(dl, face[..., None], axis=-1)), axis=-1)
    return t, nl @ R.T
