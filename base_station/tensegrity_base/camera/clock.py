"""Map a frame's timestamp to the base station's clock (time.monotonic() seconds).

The loop compares capture times with the moment a primitive ended, so every frame's time must be
on the daemon's clock. Camera timestamps come in one of three kinds, told apart by the first frame:

  wall       seconds since the Unix epoch (a RealSense in its default global / system time domain,
             `Frame.timestamp_s` = get_timestamp() / 1000): capture = stamp - (time.time() - time.monotonic());
  monotonic  already time.monotonic() seconds (the synthetic renderer stamps frames this way);
  device     anything else (a camera's own hardware clock, a replayed folder's index / 30): the offset
             is estimated as the least (arrival - stamp) seen so far, as the struts estimate the base
             clock from the least-delayed heartbeat (protocol SPEC section 4). A capture time so
             mapped is never later than the frame's arrival, and it is late by at most the
             camera's smallest delivery latency.

A stamp that is not finite is replaced by the arrival time.
"""
from __future__ import annotations

import math
import time

#: a first stamp within this many seconds of a clock's "now" is taken to be on that clock
CLOCK_MATCH_S = 5.0


class FrameClock:
    """Stateful stamp -> time.monotonic() mapping for one camera stream (see module docstring)."""

    def __init__(self, kind: str | None = None):
        if kind not in (None, "wall", "monotonic", "device"):
            raise ValueError(f"FrameClock: kind {kind!r} is not wall, monotonic or device")
        self.kind = kind
        self._offset = math.inf  # device clock: least (arrival - stamp) so far

    def _detect(self, stamp: float, arrival: float) -> str:
        if abs(stamp - (arrival + (time.time() - time.monotonic()))) < CLOCK_MATCH_S:
            return "wall"
        if abs(stamp - arrival) < CLOCK_MATCH_S:
            return "monotonic"
        return "device"

    def to_monotonic(self, stamp_s: float, arrival_s: float | None = None) -> float:
        """Capture time (time.monotonic() s) of a frame stamped `stamp_s` that arrived at `arrival_s`
        (default: now). Never later than the arrival."""
        arrival = time.monotonic() if arrival_s is None else float(arrival_s)
        stamp = float(stamp_s)
        if not math.isfinite(stamp):
            return arrival
        if self.kind is None:
            self.kind = self._detect(stamp, arrival)
        if self.kind == "wall":
            t = stamp - (time.time() - time.monotonic())
        elif self.kind == "monotonic":
            t = stamp
        else:
            self._offset = min(self._offset, arrival - stamp)
            t = stamp + self._offset
        return min(t, arrival)
