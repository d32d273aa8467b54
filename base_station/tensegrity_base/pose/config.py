"""Tracker settings: HSV ranges, blob sizes, weights and validity thresholds.

Defaults come from `data/reference/robot_3bar.json` (`camera.hsv_ranges_opencv`), with one
deliberate change: red's published range [160, 180] ignores the hue wrap-around, so the default red
range here runs from hue 160 through 180 to 10 (written lo hue 160 > hi hue 10, which means
"wraps across 0"). A file (JSON or YAML, `version: 1`) may override any field.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import yaml

from tensegrity_base.errors import InputError
from tensegrity_base.pose.geometry import robot_reference

CONFIG_VERSION = 1
RED_WRAP_HI_HUE = 10

HsvRange = tuple[tuple[int, int, int], tuple[int, int, int]]


def default_hsv_ranges() -> dict[str, HsvRange]:
    """OpenCV HSV ranges (hue 0..180) per colour; red wraps across hue 0."""
    ref = robot_reference()["camera"]["hsv_ranges_opencv"]
    out: dict[str, HsvRange] = {}
    for colour in ("red", "green", "blue"):
        lo, hi = (tuple(int(v) for v in ref[colour][0]), tuple(int(v) for v in ref[colour][1]))
        if colour == "red" and hi[0] >= 179:
            hi = (RED_WRAP_HI_HUE, hi[1], hi[2])
        out[colour] = (lo, hi)  # type: ignore[assignment]
    return out


@dataclass(frozen=True)
class TrackerConfig:
    """Settings of the pose estimator (SI units; pixels where named _px).

    hsv: per-colour ((h, s, v) low, (h, s, v) high), hue 0..180, low hue > high hue wraps across 0.
    min_blob_px: smallest colour blob kept. merge_radius_m: blobs of one colour whose points lie
    closer than this are one cap (a cap cut in two by a rod or tendon). depth_gate_m: points
    further than this from a blob's median depth are dropped (floor seen at the cap's rim).
    cap_sigma_m / rod_sigma_m / strain_sigma_m: standard deviations of the cap fit, the rod
    length and a strain-sensor tendon length in the joint optimisation. motion_sigma_m: expected
    motion between frames used to prefer the labelling closest to the last valid estimate.
    max_rod_error_m / max_strain_rms_m / max_cap_shift_m: validity thresholds after the optimisation.
    lost_after_frames: after this many invalid frames the tracker forgets the last estimate.
    track_max_gap_s: the last estimate guides the labelling only if it is at most this old (a robot
    seen once per primitive has moved too far for a motion prior).
    """

    hsv: dict[str, HsvRange] = field(default_factory=default_hsv_ranges)
    min_blob_px: int = 4
    merge_radius_m: float = 0.045
    depth_gate_m: float = 0.03
    cap_sigma_m: float = 0.003
    rod_sigma_m: float = 0.0005
    strain_sigma_m: float = 0.006
    floor_sigma_m: float = 0.001
    motion_sigma_m: float = 0.05
    max_rod_error_m: float = 0.005
    max_strain_rms_m: float = 0.02
    max_cap_shift_m: float = 0.02
    min_confidence: float = 0.05
    lost_after_frames: int = 3
    track_max_gap_s: float = 0.5


def load_tracker_config(path: Path | str | None) -> TrackerConfig:
    """TrackerConfig from a JSON/YAML file (None = defaults); unknown fields and versions are refused."""
    if path is None:
        return TrackerConfig()
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: tracker config file not found")
    try:
        data = yaml.safe_load(path.read_text()) if path.suffix in (".yaml", ".yml") else json.loads(path.read_text())
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"{path}: cannot parse ({exc})") from exc
    if not isinstance(data, dict) or data.get("version") != CONFIG_VERSION:
        raise InputError(f"{path}: field 'version' must be {CONFIG_VERSION}")
    names = {f.name for f in fields(TrackerConfig)}
    cfg = TrackerConfig()
    updates = {}
    for key, value in data.items():
        if key == "version":
            continue
        if key not in names:
            raise InputError(f"{path}: unknown field '{key}'")
        if key == "hsv":
            hsv = dict(cfg.hsv)
            for colour, rng in value.items():
                if colour not in hsv:
                    raise InputError(f"{path}: field 'hsv.{colour}' is not one of red, green, blue")
                try:
                    lo, hi = rng
                    hsv[colour] = (tuple(int(v) for v in lo), tuple(int(v) for v in hi))
                    assert len(hsv[colour][0]) == 3 and len(hsv[colour][1]) == 3
                except (TypeError, ValueError, AssertionError) as exc:
                    raise InputError(f"{path}: field 'hsv.{colour}' must be [[h, s, v], [h, s, v]]") from exc
            value = hsv
        updates[key] = value
    return replace(cfg, **updates)
