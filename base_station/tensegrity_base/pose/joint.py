"""Joint optimisation of the six end caps (Levenberg-Marquardt, `lm.py`).

Unknowns: the six centres (18 numbers, world metres). Residuals, each divided by its standard
deviation: every seen cap against its sphere fit (weighted by the cap's confidence), each rod's
centre-to-centre length against the fixed rod length, each measured tendon length against the caps'
distance minus the attachment offset, and caps below the floor (z < radius). The Jacobian is
analytic. Failures are returned, not printed: the caller turns them into an invalid pose.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tensegrity_base.pose.config import TrackerConfig
from tensegrity_base.pose.geometry import RobotGeometry
from tensegrity_base.pose.lm import least_squares
from tensegrity_base.pose.register import CapFit


@dataclass(frozen=True)
class JointResult:
    """caps (6, 3); ok False with `reason` when the optimiser failed or the answer is inconsistent."""

    caps: np.ndarray
    ok: bool
    reason: str
    rod_error_m: float
    strain_rms_m: float
    cap_shift_m: np.ndarray


def _distance_terms(x: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    diff = x[pairs[:, 0]] - x[pairs[:, 1]]
    d = np.linalg.norm(diff, axis=1)
    return d, diff / np.maximum(d, 1e-9)[:, None]


class JointProblem:
    """Residuals and Jacobian of one frame's joint optimisation."""

    def __init__(self, fits: tuple[CapFit | None, ...], strain_m: np.ndarray | None,
                 geometry: RobotGeometry, config: TrackerConfig):
        self.g, self.cfg = geometry, config
        self.seen = [i for i, f in enumerate(fits) if f is not None]
        self.targets = np.array([fits[i].centre for i in self.seen]).reshape(-1, 3)
        conf = np.array([max(fits[i].confidence, config.min_confidence) for i in self.seen])
        self.cap_w = np.sqrt(conf) / config.cap_sigma_m
        self.rods = np.array(geometry.rod_caps)
        tendons = np.asarray(geometry.tendon_pairs)
        if strain_m is None:
            keep = np.zeros(len(tendons), bool)
        else:
            keep = np.isfinite(np.asarray(strain_m, dtype=float))
        self.tendons = tendons[keep]
        self.strain = np.asarray(strain_m, dtype=float)[keep] if strain_m is not None else np.zeros(0)

    def residuals(self, flat: np.ndarray) -> np.ndarray:
        x = flat.reshape(6, 3)
        cap = ((x[self.seen] - self.targets) * self.cap_w[:, None]).ravel()
        rod_d, _ = _distance_terms(x, self.rods)
        rod = (rod_d - self.g.rod_length_m) / self.cfg.rod_sigma_m
        td, _ = _distance_terms(x, self.tendons) if len(self.tendons) else (np.zeros(0), None)
        strain = (td - self.g.tendon_offset_m - self.strain) / self.cfg.strain_sigma_m
        floor = np.minimum(x[:, 2] - self.g.sphere_radius_m, 0.0) / self.cfg.floor_sigma_m
        return np.concatenate([cap, rod, strain, floor])

    def jacobian(self, flat: np.ndarray) -> np.ndarray:
        x = flat.reshape(6, 3)
        rows = []
        for k, i in enumerate(self.seen):
            block = np.zeros((3, 18))
            block[:, 3 * i:3 * i + 3] = np.eye(3) * self.cap_w[k]
            rows.append(block)
        for pairs, sigma in ((self.rods, self.cfg.rod_sigma_m), (self.tendons, self.cfg.strain_sigma_m)):
            if len(pairs) == 0:
                continue
            _, u = _distance_terms(x, pairs)
            block = np.zeros((len(pairs), 18))
            for r, (a, b) in enumerate(pairs):
                block[r, 3 * a:3 * a + 3] = u[r] / sigma
                block[r, 3 * b:3 * b + 3] = -u[r] / sigma
            rows.append(block)
        floor = np.zeros((6, 18))
        below = x[:, 2] < self.g.sphere_radius_m
        for i in np.flatnonzero(below):
            floor[i, 3 * i + 2] = 1.0 / self.cfg.floor_sigma_m
        rows.append(floor)
        return np.vstack(rows)


def initial_guess(fits: tuple[CapFit | None, ...], strain_m: np.ndarray | None, geometry: RobotGeometry,
                  previous: np.ndarray | None = None, exclude: dict[int, np.ndarray] | None = None,
                  exclude_radius_m: float = 0.05) -> np.ndarray:
    """Starting caps (6, 3): seen caps at their fits; an unseen cap at the point of the sphere of rod
    length around its partner that best matches the strain lengths (or the previous estimate, or
    straight away from the other caps). `exclude` {cap: point} skips candidates near that point
    (used to look for a second, mirror placement)."""
    x = np.full((6, 3), np.nan)
    for i, f in enumerate(fits):
        if f is not None:
            x[i] = f.centre
    seen = np.isfinite(x[:, 0])
    centroid = x[seen].mean(axis=0) if np.any(seen) else np.zeros(3)
    golden = np.pi * (3.0 - np.sqrt(5.0))
    k = np.arange(400)
    zs = 1 - 2 * (k + 0.5) / len(k)
    dirs = np.stack([np.sqrt(1 - zs ** 2) * np.cos(golden * k), np.sqrt(1 - zs ** 2) * np.sin(golden * k), zs], 1)
    for a, b in geometry.rod_caps:
        for me, partner in ((a, b), (b, a)):
            if seen[me]:
                continue
            if not seen[partner]:
                x[me] = previous[me] if previous is not None else centroid
                continue
            cand = x[partner] + geometry.rod_length_m * dirs
            cand = cand[cand[:, 2] >= geometry.sphere_radius_m - 0.005]
            if exclude and me in exclude:
                cand = cand[np.linalg.norm(cand - exclude[me], axis=1) > exclude_radius_m]
            if len(cand) == 0:
                x[me] = x[partner] + (x[partner] - centroid)
                continue
            cost = np.zeros(len(cand))
            used = False
            if strain_m is not None:
                for t, (i, j) in enumerate(geometry.tendon_pairs):
                    other = j if i == me else i if j == me else None
                    if other is None or not seen[other] or not np.isfinite(strain_m[t]):
                        continue
                    d = np.linalg.norm(cand - x[other], axis=1) - geometry.tendon_offset_m
                    cost += (d - strain_m[t]) ** 2
                    used = True
            if not used:
                ref = previous[me] if previous is not None else x[partner] + (x[partner] - centroid)
                cost = np.linalg.norm(cand - ref, axis=1)
            x[me] = cand[int(np.argmin(cost))]
    return x


def solve(fits: tuple[CapFit | None, ...], strain_m: np.ndarray | None, geometry: RobotGeometry,
          config: TrackerConfig, previous: np.ndarray | None = None, start: np.ndarray | None = None) -> JointResult:
    """Optimise the six caps (from `start`, default initial_guess); ok is False (with a reason) on
    optimiser failure or inconsistency."""
    problem = JointProblem(fits, strain_m, geometry, config)
    if start is None:
        x0 = initial_guess(fits, strain_m, geometry, previous)
    else:
        x0 = np.asarray(start, float)
    nan_caps = np.full((6, 3), np.nan)
    try:
        res = least_squares(problem.residuals, x0.ravel(), jac=problem.jacobian, method="trf",
                            x_scale=0.01, xtol=1e-10, ftol=1e-10, max_nfev=60)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return JointResult(nan_caps, False, f"optimiser failed: {exc}", np.inf, np.inf, np.full(6, np.inf))
    caps = res.x.reshape(6, 3)
    if res.status <= 0 or not np.all(np.isfinite(caps)):
        return JointResult(caps, False, f"optimiser failed: {res.message}", np.inf, np.inf, np.full(6, np.inf))
    rod_d, _ = _distance_terms(caps, problem.rods)
    rod_err = float(np.max(np.abs(rod_d - geometry.rod_length_m)))
    if len(problem.tendons):
        td, _ = _distance_terms(caps, problem.tendons)
        strain_rms = float(np.sqrt(np.mean((td - geometry.tendon_offset_m - problem.strain) ** 2)))
    else:
        strain_rms = 0.0
    shift = np.zeros(6)
    for k, i in enumerate(problem.seen):
        shift[i] = float(np.linalg.norm(caps[i] - problem.targets[k]))
    reason = ""
    if rod_err > config.max_rod_error_m:
        reason = (f"rod length off by {rod_err * 1000:.1f} mm after the fit: a cap mis-fitted, or the camera's "
                  "intrinsics or depth scale are wrong (camera.json)")
    elif strain_rms > config.strain_gate_m:
        reason = (f"caps disagree with the strain lengths (rms {strain_rms * 1000:.1f} mm, gate "
                  f"{config.strain_gate_m * 1000:.1f} mm = {config.strain_gate_sigma:g} x the sensors' calibration "
                  "residual): a cap hidden or mislabelled, or the strain calibration is off")
    elif np.max(shift) > config.max_cap_shift_m:
        worst = int(np.argmax(shift))
        colour = geometry.colour_of_rod[geometry.rod_of_cap[worst]]
        reason = (f"cap {worst} ({colour}) seen {np.max(shift) * 1000:.0f} mm from where the rods and tendons put "
                  "it: a stray blob of its colour, a partly hidden cap, or a wrong camera pose")
    return JointResult(caps, reason == "", reason, rod_err, strain_rms, shift)
