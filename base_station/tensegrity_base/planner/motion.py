"""SE(2) helpers and primitive motions precomputed for the search.

A primitive's motion between its start and end is modelled as a straight line in the start frame
with the heading changing linearly; the collision checker tests it at poses no more than
``step`` apart (a body point within the footprint's circumscribed radius moves at most
|translation| + radius * |dtheta| over the whole primitive).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tensegrity_base.planner.library import PrimitiveLibrary


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi if isinstance(a, np.ndarray) else (
        (a + math.pi) % (2 * math.pi) - math.pi)


def compose(pose: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """pose (..., 3) (+) delta (..., 3), delta in pose's frame; heading wrapped. Shape broadcast (..., 3)."""
    pose, delta = np.asarray(pose, dtype=float), np.asarray(delta, dtype=float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x = pose[..., 0] + c * delta[..., 0] - s * delta[..., 1]
    y = pose[..., 1] + s * delta[..., 0] + c * delta[..., 1]
    return np.stack([x, y, wrap_angle(pose[..., 2] + delta[..., 2])], axis=-1)


def relative(pose_a: np.ndarray, pose_b: np.ndarray) -> np.ndarray:
    """The change that takes pose_a to pose_b, in pose_a's frame (inverse of :func:`compose`)."""
    a, b = np.asarray(pose_a, dtype=float), np.asarray(pose_b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[..., 2] - a[..., 2])], axis=-1)


@dataclass(frozen=True)
class MotionTable:
    """Per-primitive data the search needs, precomputed once.

    ``means`` (P, 3); ``costs`` (P,) seconds; ``samples`` (P, K, 3): poses along each motion in the
    start frame at fractions 1/K .. 1 (the last is the end pose); ``speed`` m/s: the largest
    translation per second of cost, which turns the heuristic's metres into seconds.
    """

    names: tuple[str, ...]
    means: np.ndarray
    costs: np.ndarray
    samples: np.ndarray
    speed: float

    @classmethod
    def build(cls, library: PrimitiveLibrary, reach_m: float, step_m: float, turn_penalty_s: float = 0.0
              ) -> MotionTable:
        means = library.means()
        costs = library.durations() + np.array([turn_penalty_s if p.gait != "roll" else 0.0
                                                for p in library.primitives])
        sweep = np.hypot(means[:, 0], means[:, 1]) + reach_m * np.abs(means[:, 2])
        k = max(1, int(math.ceil(float(sweep.max()) / step_m)))
        frac = np.arange(1, k + 1) / k
        samples = means[:, None, :] * frac[None, :, None]
        # straight line in the start frame, heading linear: fine for the small dtheta of a primitive
        speed = float(np.max(np.hypot(means[:, 0], means[:, 1]) / costs))
        return cls(tuple(library.names), means, costs, samples, speed)
