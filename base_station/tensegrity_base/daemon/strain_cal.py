"""Strain-sensor calibration: fit each tendon sensor's line C[pF] = m * L[mm] + b from readings at
known lengths, judge the fit, and store it.

Readings: the struts' TELEMETRY raw_counts (MPR121 filtered counts) turned into capacitance with
the robot's charge settings, C = I * T * 1024 / (counts * Vdd) = 13033 / counts for 42 uA, 1 us,
3.3 V (robot_3bar.json strain_sensors.capacitance_from_mpr121). Published calibration points:
220..100 mm for actuated tendons, 330..250 mm for passive ones (strain_sensors.calibration_points_mm).

A fit is refused when R^2 is below `min_r2` or a point lies more than `max_residual_mm` off the
line (residuals are reported in mm: (C - (m L + b)) / m), or the slope is not positive.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tensegrity_base.errors import InputError
from tensegrity_base.tendon_length import TendonLength, check_calibration, tendon_length

COUNTS_TO_PF = 42.0 * 1.0 * 1024.0 / 3.3  # I[uA] * T[us] * 1024 / Vdd


@dataclass
class LineFit:
    """One sensor's fit: slope m (pF/mm), intercept b (pF), R^2, residuals (mm) per point."""

    tendon: int
    m: float
    b: float
    r2: float
    residuals_mm: list[float]
    lengths_mm: list[float]
    capacitance_pf: list[float]
    accepted: bool
    why: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"tendon": self.tendon, "m": self.m, "b": self.b, "r2": self.r2, "residuals_mm": self.residuals_mm,
                "lengths_mm": self.lengths_mm, "capacitance_pf": self.capacitance_pf, "accepted": self.accepted,
                "why": self.why}


#: Weakest believable sensor: 30 times below the weakest tendon of the reference calibration
#: (data/reference/strain_calibration_open_source_platform.json, 0.029 pF/mm). A flat reading
#: fits a slope of ~1e-17 with R^2 = 1 (zero over zero), which the strut would refuse as CONFIG.
MIN_SLOPE_PF_PER_MM = 0.001


def fit_line(tendon: int, lengths_mm: list[float], capacitance_pf: list[float], min_r2: float = 0.99,
             max_residual_mm: float = 5.0) -> LineFit:
    """Least-squares line through (L, C) with the acceptance checks of the module docstring."""
    L = np.asarray(lengths_mm, dtype=float)
    C = np.asarray(capacitance_pf, dtype=float)
    if L.size < 3 or L.size != C.size:
        raise InputError(f"tendon {tendon}: need at least 3 (length, capacitance) points, got {L.size}")
    if np.ptp(L) <= 0:
        raise InputError(f"tendon {tendon}: all calibration points have the same length")
    m, b = np.polyfit(L, C, 1)
    pred = m * L + b
    ss_res = float(np.sum((C - pred) ** 2))
    ss_tot = float(np.sum((C - C.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 0.0
    res_mm = ((C - pred) / m).tolist() if m != 0 else [float("inf")] * L.size
    why = ""
    if m <= 0:
        why = f"slope {m:.4g} pF/mm is not positive (sensor reading does not grow with length)"
    elif m < MIN_SLOPE_PF_PER_MM:
        why = (f"slope {m:.4g} pF/mm is below {MIN_SLOPE_PF_PER_MM} pF/mm: the reading hardly changes with "
               "length (was the tendon really held at each length?)")
    elif r2 < min_r2:
        why = f"R^2 {r2:.4f} is below {min_r2}"
    elif max(abs(r) for r in res_mm) > max_residual_mm:
        why = f"a point lies {max(abs(r) for r in res_mm):.1f} mm off the line (limit {max_residual_mm} mm)"
    return LineFit(tendon, float(m), float(b), float(r2), [float(r) for r in res_mm], L.tolist(), C.tolist(),
                   why == "", why)


def read_capacitance(link: Any, strut: int, electrode: int, duration_s: float = 0.8) -> float:
    """Mean capacitance (pF) of one electrode over `duration_s` of telemetry (fresh frames only)."""
    t0 = time.monotonic()
    seen: list[float] = []
    last_t = None
    while time.monotonic() - t0 < duration_s or not seen:
        h = link.health.get(strut)
        if h is not None and h.telemetry is not None and h.telemetry_rx_t != last_t and h.telemetry_rx_t > t0:
            last_t = h.telemetry_rx_t
            counts = h.telemetry["raw_counts"][electrode]
            if counts > 0:
                seen.append(COUNTS_TO_PF / counts)
        if time.monotonic() - t0 > duration_s + 3.0:
            raise InputError(f"strut {strut}: no telemetry with a reading of electrode {electrode} for 3 s")
        time.sleep(0.01)
    return float(np.mean(seen))


def update_robot_file(path: Path, fits: list[LineFit], base: dict[str, list[float]],
                      convention: TendonLength | None = None) -> dict[str, Any]:
    """Write the accepted lines into the robot file's "strain_calibration" (keeping other tendons),
    with the tendon-length convention they were measured in (`tendon_length`; default the
    platform robot file's). A file calibrated to another convention is refused, so one file never
    mixes two."""
    convention = convention or tendon_length()
    data: dict[str, Any] = {}
    if path.is_file():
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not JSON ({exc.msg}); refusing to overwrite it") from None
        if data.get("version", 1) != 1:
            raise InputError(f"{path}: field 'version' is {data.get('version')!r}; this tool writes version 1")
    cal = data.get("strain_calibration") or {"m": list(base["m"]), "b": list(base["b"])}
    check_calibration(cal.get("tendon_length"), f"{path}: strain_calibration", convention)
    cal["tendon_length"] = convention.describe()
    fitted = dict(cal.get("fits", {}))
    for f in fits:
        if f.accepted:
            cal["m"][f.tendon], cal["b"][f.tendon] = f.m, f.b
            fitted[str(f.tendon)] = {"r2": f.r2, "max_residual_mm": max(abs(r) for r in f.residuals_mm),
                                     "points": len(f.lengths_mm), "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    cal["fits"] = fitted
    data.update({"version": 1, "strain_calibration": cal})
    path.write_text(json.dumps(data, indent=1))
    return data
