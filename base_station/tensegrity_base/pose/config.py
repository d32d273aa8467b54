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
    min_cap_height_m: a blob whose points sit lower than this above the floor seen in the same
    frame is paint on the floor, not a cap. cap_sigma_m / rod_sigma_m / strain_sigma_m:
    standard deviations of the cap fit, the rod length and a strain-sensor tendon length in the
    joint optimisation. strain_residual_mm: the strain sensors' calibration residual (one standard
    deviation, mm; `calibrate-strain` prints it); the strain gates are strain_gate_sigma times
    it (combined with the cap-fit noise for the labelling). tendon_range_m: shortest and longest
    tendon the robot can have (a labelling with a tendon outside it does not fit).
    motion_sigma_m: kept for old files; the motion prior now only breaks ties between labellings
    that fit the geometry. max_rod_error_m / max_cap_shift_m: validity thresholds after the
    optimisation. min_confidence: a cap fit below this is discarded; low_confidence: a cap
    below this is used but cannot make a frame valid unless the rods and tendons pin it (it is
    treated as unseen for the checks). widen_hue / widen_sat / widen_val: how far a colour's
    range may be widened when a colour's caps go missing (re-detection; 0 turns it off).
    max_floor_offset_m: the floor seen in the depth image must lie this close to z = 0, or the
    camera pose is wrong. lost_after_frames: after this many invalid frames the tracker forgets
    the last estimate. track_max_gap_s: the last estimate guides the labelling only if it is at
    most this old.
    """

    hsv: dict[str, HsvRange] = field(default_factory=default_hsv_ranges)
    min_blob_px: int = 4
    merge_radius_m: float = 0.045
    depth_gate_m: float = 0.03
    min_cap_height_m: float = 0.012
    cap_sigma_m: float = 0.003
    rod_sigma_m: float = 0.0005
    strain_sigma_m: float = 0.006
    strain_residual_mm: float = 2.0
    strain_gate_sigma: float = 3.0
    # Centre to centre, the robot file's tendon-length convention (80-235 mm between the cap surfaces).
    tendon_range_m: tuple[float, float] = (0.115, 0.270)
    floor_sigma_m: float = 0.001
    motion_sigma_m: float = 0.05
    max_rod_error_m: float = 0.005
    max_cap_shift_m: float = 0.02
    min_confidence: float = 0.05
    low_confidence: float = 0.2
    widen_hue: int = 8
    widen_sat: int = 40
    widen_val: int = 40
    max_floor_offset_m: float = 0.05
    lost_after_frames: int = 3
    track_max_gap_s: float = 0.5

    @property
    def strain_gate_m(self) -> float:
        """Largest rms disagreement (m) between the caps and the strain lengths after the fit."""
        return self.strain_gate_sigma * self.strain_residual_mm / 1000.0

    @property
    def strain_label_sigma_m(self) -> float:
        """Standard deviation (m) of one tendon's length from two cap fits and its sensor."""
        return float((self.strain_residual_mm / 1000.0) ** 2 + 2.0 * self.cap_sigma_m ** 2) ** 0.5


# key -> (type, low, high): the checks applied to a settings file (ranges inclusive)
_NUMBER_RANGES: dict[str, tuple[type, float, float]] = {
    "min_blob_px": (int, 1, 10_000), "merge_radius_m": (float, 0.0, 0.3), "depth_gate_m": (float, 0.001, 0.5),
    "min_cap_height_m": (float, 0.0, 0.1), "cap_sigma_m": (float, 1e-5, 0.05), "rod_sigma_m": (float, 1e-5, 0.05),
    "strain_sigma_m": (float, 1e-5, 0.1), "strain_residual_mm": (float, 0.05, 50.0),
    "strain_gate_sigma": (float, 1.0, 10.0), "floor_sigma_m": (float, 1e-5, 0.05),
    "motion_sigma_m": (float, 1e-4, 5.0), "max_rod_error_m": (float, 1e-4, 0.1),
    "max_cap_shift_m": (float, 1e-3, 0.2), "min_confidence": (float, 0.0, 1.0), "low_confidence": (float, 0.0, 1.0),
    "widen_hue": (int, 0, 30), "widen_sat": (int, 0, 120), "widen_val": (int, 0, 120),
    "max_floor_offset_m": (float, 0.005, 1.0), "lost_after_frames": (int, 1, 1000),
    "track_max_gap_s": (float, 0.0, 60.0),
}


def _number(path: Path, key: str, value: object) -> float | int:
    kind, lo, hi = _NUMBER_RANGES[key]
    ok_type = isinstance(value, int) if kind is int else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type:
        want = "a whole number" if kind is int else "a number"
        raise InputError(f"{path}: field '{key}' must be {want}, got {value!r}")
    if not lo <= value <= hi or value != value:
        raise InputError(f"{path}: field '{key}' is {value!r}, outside {lo:g} .. {hi:g}")
    return kind(value)


def _hsv_range(path: Path, colour: str, rng: object) -> HsvRange:
    where = f"{path}: field 'hsv.{colour}'"
    if not (isinstance(rng, (list, tuple)) and len(rng) == 2
            and all(isinstance(b, (list, tuple)) and len(b) == 3 for b in rng)):
        raise InputError(f"{where} must be [[h, s, v], [h, s, v]]")
    out = []
    for bound in rng:
        for name, v, top in zip("hsv", bound, (180, 255, 255), strict=True):
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= top:
                raise InputError(f"{where}: {name} must be a whole number 0..{top}, got {v!r}")
        out.append(tuple(int(v) for v in bound))
    (lo, hi) = out
    if lo[1] > hi[1] or lo[2] > hi[2]:
        raise InputError(f"{where}: low saturation/value above high ({lo} .. {hi})")
    return (lo, hi)  # type: ignore[return-value]


def tracker_config_from_dict(data: object, path: Path | str = "tracker config") -> TrackerConfig:
    """TrackerConfig from a parsed settings document; every key's type and range is checked and a
    bad one raises InputError naming the key."""
    path = Path(path)
    if not isinstance(data, dict) or data.get("version") != CONFIG_VERSION:
        raise InputError(f"{path}: field 'version' must be {CONFIG_VERSION}")
    names = {f.name for f in fields(TrackerConfig)}
    cfg = TrackerConfig()
    updates: dict[str, object] = {}
    for key, value in data.items():
        if key in ("version", "notes"):
            continue
        if key == "max_strain_rms_m":
            raise InputError(f"{path}: field 'max_strain_rms_m' is gone: the strain gate is now "
                             "strain_gate_sigma x strain_residual_mm (the sensors' calibration residual); set those")
        if key not in names:
            raise InputError(f"{path}: unknown field '{key}'")
        if key == "hsv":
            if not isinstance(value, dict):
                raise InputError(f"{path}: field 'hsv' must map colour names to ranges")
            hsv = dict(cfg.hsv)
            for colour, rng in value.items():
                if colour not in hsv:
                    raise InputError(f"{path}: field 'hsv.{colour}' is not one of {', '.join(hsv)}")
                hsv[colour] = _hsv_range(path, colour, rng)
            updates[key] = hsv
        elif key == "tendon_range_m":
            if not (isinstance(value, (list, tuple)) and len(value) == 2
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
                    and 0 < value[0] < value[1] < 1.0):
                raise InputError(f"{path}: field 'tendon_range_m' must be [shortest, longest] in metres, "
                                 f"0 < shortest < longest < 1, got {value!r}")
            updates[key] = (float(value[0]), float(value[1]))
        else:
            updates[key] = _number(path, key, value)
    cfg = replace(cfg, **updates)
    if cfg.low_confidence < cfg.min_confidence:
        raise InputError(f"{path}: field 'low_confidence' ({cfg.low_confidence}) must not be below "
                         f"'min_confidence' ({cfg.min_confidence})")
    return cfg


def load_tracker_config(path: Path | str | None) -> TrackerConfig:
    """TrackerConfig from a JSON/YAML file (None = defaults); unknown fields, bad types and values
    out of range are refused with the key named."""
    if path is None:
        return TrackerConfig()
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: tracker config file not found")
    try:
        text = path.read_text()
        if path.suffix in (".yaml", ".yml"):
            import yaml  # only settings files in YAML need it

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: cannot parse ({exc})") from exc
    except Exception as exc:  # yaml.YAMLError without importing yaml for JSON files
        if type(exc).__module__.startswith("yaml"):
            raise InputError(f"{path}: cannot parse ({exc})") from exc
        raise
    return tracker_config_from_dict(data, path)


def strain_residual_from_calibration(path: Path | str) -> float:
    """The strain sensors' calibration residual (mm) recorded by `calibrate-strain`: the largest
    `max_residual_mm` over the tendons' fits in a robot file's `strain_calibration.fits` (or a
    calibration file's `fits`). The largest point-to-line distance of a 5-point fit is used as one
    sigma, which errs towards a looser gate. Raises InputError when the file records no fits."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: strain calibration file not found")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from exc
    cal = data.get("strain_calibration", data) if isinstance(data, dict) else None
    fits = cal.get("fits") if isinstance(cal, dict) else None
    if not isinstance(fits, dict) or not fits:
        raise InputError(f"{path}: no 'strain_calibration.fits' with residuals (run calibrate-strain, which records "
                         "them), or give the residual with --strain-residual-mm")
    values = []
    for tendon, fit in fits.items():
        value = fit.get("max_residual_mm") if isinstance(fit, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 100:
            raise InputError(f"{path}: field 'strain_calibration.fits.{tendon}.max_residual_mm' must be a number "
                             f"of mm, got {value!r}")
        values.append(float(value))
    return max(0.5, max(values))
