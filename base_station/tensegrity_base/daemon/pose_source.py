"""What the loop needs from a camera: a pose reading with its capture time.

Real cameras (RealSense, replay) and the SIL camera all give `PoseReading`s; the loop never uses
a reading captured before the moment it asks from, or older than its configured age.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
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

    def read(self, not_before: float | None = None) -> PoseReading:
        """The first estimate from a frame captured at or after `not_before` (default: now); a
        source that has none within its stall time returns an invalid reading saying so."""
        ...


def wait_for_reading(cond: threading.Condition, latest: Callable[[], PoseReading | None],
                     failure: Callable[[], BaseException | None], stopped: Callable[[], bool],
                     not_before: float | None, stall_s: float, name: str) -> PoseReading:
    """The streaming sources' `read()`: under `cond` (notified on every new reading), wait for
    `latest()` to be a reading captured at or after `not_before` (default: now) and return it;
    raise `failure()` once it is not None; after `stall_s` (or once `stopped()`) return an invalid
    reading that says the camera `name` gave no new frame."""
    now = time.monotonic()
    since = now if not_before is None else float(not_before)
    deadline = now + stall_s
    with cond:
        while True:
            r = latest()
            if r is not None and r.t >= since:
                return r
            exc = failure()
            if exc is not None:
                raise exc
            left = deadline - time.monotonic()
            if left <= 0 or stopped():
                break
            cond.wait(timeout=left)
    return PoseReading(time.monotonic(), False, None, reason=f"{name}: no new frame for {stall_s:.1f} s")
