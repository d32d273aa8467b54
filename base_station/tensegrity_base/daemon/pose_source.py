"""What the loop needs from a camera: a pose reading with its capture time.

Real cameras (RealSense, replay) and the SIL camera all give `PoseReading`s; the loop never uses
a reading captured before the moment it asks from, or older than its configured age.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True)
class PoseReading:
    """One pose estimate.

    t: capture time (time.monotonic() s). valid: the estimator trusts it. pose: (x_m, y_m,
    heading_rad) world frame, None when invalid. face: ground face 'a,b,c' or None. confidence:
    0..1. truth: the SIL plant's true pose (None on a real robot). compute_s: time the estimate took.
    sim_s: time a simulator spent making the frame (SIL renderer; 0 for a real camera). reason:
    why an invalid reading is invalid.
    """

    t: float
    valid: bool
    pose: tuple[float, float, float] | None
    face: str | None = None
    confidence: float = 1.0
    truth: tuple[float, float, float] | None = None
    compute_s: float = 0.0
    sim_s: float = 0.0
    reason: str = ""


class PoseSource(Protocol):
    """A camera + estimator."""

    def read(self) -> PoseReading:
        """Capture and estimate one pose now (blocking for at most about one frame)."""
        ...
