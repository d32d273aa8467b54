"""The nine tendon lengths the struts' strain sensors report, for the pose estimator's strain term.

Each strut's TELEMETRY (protocol SPEC: 20 Hz, running or not) carries `length_dmm`, the lengths of
the three tendons whose sensors it reads, in the order of `motors.sensors_read_by_strut` in
`data/reference/robot_3bar.json` (link.provision.sensors_of). A strut whose last telemetry is
older than `max_age_s`, or a sensor that reads 0 (a strut without a strain calibration reports
nothing), leaves its tendons missing (NaN), which the estimator treats as unknown.
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from tensegrity_base.link.provision import sensors_of

STRUTS = (0, 1, 2)


class TelemetryStrain:
    """Callable: the newest lengths (9,) in mm (NaN = missing), or None when no tendon is known.

    link: a StrutLink (anything with `health: {strut: StrutHealth}`). max_age_s: oldest telemetry
    used; the robot is at rest when the loop asks for a pose, so half a second (10 frames) is fresh.
    """

    def __init__(self, link: Any, max_age_s: float = 0.5, robot: dict[str, Any] | None = None):
        if not max_age_s > 0 or not math.isfinite(max_age_s):
            raise ValueError(f"TelemetryStrain: max_age_s must be a positive number of seconds, got {max_age_s}")
        self.link, self.max_age_s = link, float(max_age_s)
        self.tendons = {s: sensors_of(s, robot) for s in STRUTS}

    def __call__(self) -> np.ndarray | None:
        out = np.full(9, np.nan)
        now = time.monotonic()
        for s, tendons in self.tendons.items():
            h = self.link.health.get(s)
            if h is None or h.telemetry is None or h.telemetry_rx_t is None or now - h.telemetry_rx_t > self.max_age_s:
                continue
            lengths = h.telemetry["length_dmm"]  # one dict, replaced whole by the link's receive thread
            for tendon, dmm in zip(tendons, lengths, strict=True):
                if dmm > 0:
                    out[tendon] = dmm / 10.0
        return out if np.isfinite(out).any() else None
