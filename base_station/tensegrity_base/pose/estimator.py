"""The pose estimator: one RGB-D frame (+ optional strain lengths) -> six end caps and SE(2) pose.

Pipeline per frame: floor check (the depth image's floor must lie at z = 0) -> HSV segmentation
(red across hue 0; blobs flat on the floor dropped; a colour that goes missing is searched again
with a widened range) -> depth back-projection -> sphere fit per cap -> labelling that must fit
the rods and tendons (strain lengths within the sensor model's gate, or the physical tendon range),
the last valid estimate of a stamped sequence only breaking ties -> faint caps set aside unless
the constraints pin them -> joint optimisation under rod-length and strain residuals -> validity
checks whose reasons name the likely cause (camera pose, colours, occlusion). A frame that does not show the robot (or shows too little of it) gives
`valid: False` with a reason, never a guess. After `lost_after_frames` invalid frames the tracker
forgets its last estimate and re-initialises from the image alone.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from tensegrity_base.camera.model import CameraModel
from tensegrity_base.pose.assign import choose_pair, label_caps
from tensegrity_base.pose.config import TrackerConfig
from tensegrity_base.pose.geometry import RobotGeometry, default_geometry
from tensegrity_base.pose.joint import initial_guess, solve
from tensegrity_base.pose.register import CapFit, fit_sphere
from tensegrity_base.pose.se2 import ground_face, pose_from_endcaps
from tensegrity_base.pose.segment import find_candidates, floor_height, widened

MAX_CAP_HEIGHT_M = 0.6


@dataclass
class PoseEstimate:
    """Output for one frame. endcaps_m (6, 3) world metres, confidence (6,) image support of each
    cap in [0, 1] (0 = not seen, placed by the constraints), pose (x m, y m, heading rad),
    ground_face sorted cap triple. When valid is False, endcaps_m / pose / ground_face are None."""

    frame: int
    timestamp_s: float
    valid: bool
    reason: str = ""
    endcaps_m: np.ndarray | None = None
    confidence: np.ndarray = field(default_factory=lambda: np.zeros(6))
    pose: tuple[float, float, float] | None = None
    ground_face: tuple[int, int, int] | None = None
    time_ms: float = 0.0

    def to_json_dict(self) -> dict:
        return {
            "frame": self.frame, "timestamp_s": self.timestamp_s, "valid": self.valid, "reason": self.reason,
            "endcaps_m": None if self.endcaps_m is None else np.round(self.endcaps_m, 5).tolist(),
            "confidence": np.round(self.confidence, 3).tolist(),
            "pose": None if self.pose is None else [round(v, 5) for v in self.pose],
            "ground_face": None if self.ground_face is None else list(self.ground_face),
            "time_ms": round(self.time_ms, 2),
        }


class PoseEstimator:
    """Stateful tracker for one camera. Not thread-safe; one instance per camera stream."""

    def __init__(self, camera: CameraModel, config: TrackerConfig | None = None,
                 geometry: RobotGeometry | None = None):
        self.camera = camera
        self.config = TrackerConfig() if config is None else config
        self.geometry = default_geometry() if geometry is None else geometry
        self._last: np.ndarray | None = None
        self._last_stamp = -np.inf
        self._invalid_run = 0

    def reset(self) -> None:
        """Forget the last estimate (the next frame initialises from the image alone)."""
        self._last, self._invalid_run, self._last_stamp = None, 0, -np.inf

    @property
    def tracking(self) -> bool:
        """True while a recent valid estimate guides the labelling."""
        return self._last is not None

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, strain_mm: np.ndarray | None = None,
                 frame: int = 0, timestamp_s: float | None = None) -> PoseEstimate:
        """Estimate the pose in one frame: rgb (H, W, 3) uint8 RGB, depth (H, W) uint16 camera
        units, strain_mm (9,) tendon lengths in mm (NaN = missing) or None. timestamp_s: the
        capture time; without one the frame is independent of the ones before (no motion prior),
        because an invented stamp would let the last estimate pick the labelling of an unrelated
        frame."""
        t0 = time.perf_counter()
        stamp = float(frame) / 30.0 if timestamp_s is None else float(timestamp_s)
        if timestamp_s is None or (self._last is not None
                                   and not 0.0 <= stamp - self._last_stamp <= self.config.track_max_gap_s):
            self._last = None
        out = self._estimate(rgb, depth, strain_mm, frame, stamp)
        out.time_ms = (time.perf_counter() - t0) * 1000.0
        if out.valid:
            self._last, self._invalid_run, self._last_stamp = out.endcaps_m.copy(), 0, stamp
        else:
            self._invalid_run += 1
            if self._invalid_run >= self.config.lost_after_frames:
                self._last = None
        return out

    def _invalid(self, frame: int, stamp: float, reason: str, conf: np.ndarray | None = None) -> PoseEstimate:
        return PoseEstimate(frame, stamp, False, reason, confidence=np.zeros(6) if conf is None else conf)

    def _fits(self, candidates: dict) -> dict[str, list[CapFit]]:
        cam, g, cfg = self.camera, self.geometry, self.config
        return {colour: [f for f in (fit_sphere(c.points, g.sphere_radius_m, cam.position_world, cam.fx)
                                     for c in candidates.get(colour, []) if len(c.points))
                         if f.confidence >= cfg.min_confidence]
                for colour in g.colour_of_rod}

    def _detect(self, depth: np.ndarray, hsv: np.ndarray, floor_z: float) -> tuple[list[list[CapFit]], list[str]]:
        """Cap fits per rod. A colour with fewer than two confident caps is searched again with its
        range widened within the config's limits (re-detection when the lighting or paint drifts);
        the wider search is kept only when it finds more confident caps. Returns the fits per rod
        and the colours re-detected."""
        cam, g, cfg = self.camera, self.geometry, self.config
        fits = self._fits(find_candidates(None, depth, cam, cfg, floor_z, hsv))
        redetected = []
        if cfg.widen_hue or cfg.widen_sat or cfg.widen_val:
            def good(fs: list[CapFit]) -> int:
                return min(2, sum(f.confidence >= cfg.low_confidence for f in choose_pair(fs, g.rod_length_m)))

            weak = [c for c in g.colour_of_rod if good(fits[c]) < 2]
            if weak:
                wide = {c: widened(cfg.hsv[c], cfg.widen_hue, cfg.widen_sat, cfg.widen_val) for c in weak}
                again = self._fits(find_candidates(None, depth, cam, cfg, floor_z, hsv, wide))
                for c in weak:
                    # A widened range may reach a neighbouring colour: a blob that another colour
                    # already owns is not this colour's cap.
                    owned = [f.centre for other in g.colour_of_rod if other != c for f in fits[other]]
                    mine = [f for f in again[c] if all(np.linalg.norm(f.centre - o) > cfg.merge_radius_m
                                                       for o in owned)]
                    if good(mine) > good(fits[c]):
                        fits[c] = mine
                        redetected.append(c)
        return [choose_pair(fits[c], g.rod_length_m) for c in g.colour_of_rod], redetected

    def _label(self, per_rod: list[list[CapFit]], strain_m: np.ndarray | None):
        """The labelling of the fits (assign.label_caps). With strain lengths, when no labelling fits
        with every blob, one blob at a time is set aside (a cap mis-fitted because it is partly hidden,
        or a stray blob of a cap's colour): the rest must then fit, and the frame is judged without it."""
        g, cfg = self.geometry, self.config

        def label(rods):
            return label_caps(rods, g, strain_m, cfg.strain_label_sigma_m, self._last,
                              strain_gate_sigma=cfg.strain_gate_sigma + 1.0, tendon_range_m=cfg.tendon_range_m)

        best = label(per_rod)
        if best is not None or strain_m is None:
            return best
        for rod, fits in enumerate(per_rod):
            for k in range(len(fits)):
                fewer = [f if r != rod else f[:k] + f[k + 1:] for r, f in enumerate(per_rod)]
                found = label(fewer)
                if found is not None and not found.ambiguous and (best is None or found.cost < best.cost):
                    best = found
        return best

    def _unseen_reason(self, fits: tuple, strain_m: np.ndarray | None, conf: np.ndarray) -> str:
        """Why caps that are missing (or too faint to count) stop the frame, in words."""
        g, cfg = self.geometry, self.config
        parts = []
        for i, f in enumerate(fits):
            colour = g.colour_of_rod[g.rod_of_cap[i]]
            if f is None:
                parts.append(f"cap {i} ({colour}) not seen")
            elif f.confidence < cfg.low_confidence:
                parts.append(f"cap {i} ({colour}) seen only faintly (confidence {f.confidence:.2f})")
        problem = self._placeable(tuple(None if conf[i] < cfg.low_confidence else f for i, f in enumerate(fits)),
                                  strain_m)
        return (f"{'; '.join(parts)}: hidden, outside the view, motion-blurred, or its colour range misses it "
                f"(run calibrate-colours); {problem}")

    def _estimate(self, rgb: np.ndarray, depth: np.ndarray, strain_mm: np.ndarray | None, frame: int,
                  stamp: float) -> PoseEstimate:
        cam, g, cfg = self.camera, self.geometry, self.config
        if rgb.shape[:2] != (cam.height, cam.width) or depth.shape != (cam.height, cam.width):
            return self._invalid(frame, stamp, f"image size {rgb.shape[1]}x{rgb.shape[0]} / depth "
                                 f"{depth.shape[1]}x{depth.shape[0]} does not match the camera's "
                                 f"{cam.width}x{cam.height}")
        if not np.any(depth):
            return self._invalid(frame, stamp, "depth image is all zero (no depth readings)")
        strain_m = None
        if strain_mm is not None:
            strain_m = np.asarray(strain_mm, dtype=float).ravel() / 1000.0
            if strain_m.size != 9:
                raise ValueError(f"strain_mm must hold 9 tendon lengths, got {strain_m.size}")
            if not np.any(np.isfinite(strain_m)):
                strain_m = None
        floor_z = floor_height(depth, cam)
        if not math.isfinite(floor_z):
            return self._invalid(frame, stamp, "too few depth readings to see the floor (depth camera covered?)")
        if abs(floor_z) > cfg.max_floor_offset_m:
            return self._invalid(frame, stamp, f"the floor is at z = {floor_z * 100:+.1f} cm in camera.json's world, "
                                 "not 0: the camera pose is wrong (camera moved, or re-run calibrate-camera)")
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        per_rod, _ = self._detect(depth, hsv, floor_z)
        if not any(per_rod):
            return self._invalid(frame, stamp, "robot not seen (no end-cap colour blobs with depth standing above "
                                 "the floor): out of view, or the colour ranges miss its caps (run calibrate-colours)")
        labelling = self._label(per_rod, strain_m)
        if labelling is None:
            what = "strain lengths" if strain_m is not None else "tendon lengths the robot can have"
            return self._invalid(frame, stamp, f"no labelling of the seen caps fits the rods and the {what}: a stray "
                                 "blob taken for a cap, a wrong camera pose, or strain lengths from another moment")
        conf = np.array([0.0 if f is None else f.confidence for f in labelling.fits])
        if labelling.ambiguous and self._placeable(labelling.fits, strain_m):
            return self._invalid(frame, stamp, self._unseen_reason(labelling.fits, strain_m, conf), conf)
        if labelling.ambiguous:
            return self._invalid(frame, stamp, labelling.ambiguous, conf)
        # A faint cap (blurred, mostly hidden) is used for nothing but the labelling: the frame must
        # be placeable without it, from the rods and tendons.
        fits = tuple(None if conf[i] < cfg.low_confidence else f for i, f in enumerate(labelling.fits))
        if self._placeable(fits, strain_m):
            return self._invalid(frame, stamp, self._unseen_reason(labelling.fits, strain_m, conf), conf)
        result = solve(fits, strain_m, g, cfg, self._last)
        if not result.ok and np.max(result.cap_shift_m) > cfg.max_cap_shift_m and np.isfinite(result.rod_error_m):
            # One cap disagrees with the rest (a mis-fit or a stray blob): drop it and try once more.
            worst = int(np.argmax(result.cap_shift_m))
            fewer = tuple(None if i == worst else f for i, f in enumerate(fits))
            if not self._placeable(fewer, strain_m):
                retry = solve(fewer, strain_m, g, cfg, self._last)
                if retry.ok:
                    result, fits = retry, fewer
                    conf[worst] = 0.0
        if not result.ok:
            return self._invalid(frame, stamp, result.reason, conf)
        ambiguous = self._ambiguous(fits, strain_m, result.caps, result.strain_rms_m)
        if ambiguous:
            return self._invalid(frame, stamp, ambiguous, conf)
        caps = result.caps
        if np.min(caps[:, 2]) < g.sphere_radius_m - 0.01 or np.max(caps[:, 2]) > MAX_CAP_HEIGHT_M:
            return self._invalid(frame, stamp, "end caps are not resting on the floor: the camera pose is wrong "
                                 "(re-run calibrate-camera) or a cap is mislabelled", conf)
        x, y, heading = pose_from_endcaps(caps)
        if not all(math.isfinite(v) for v in (x, y, heading)):
            return self._invalid(frame, stamp, "pose is not finite", conf)
        return PoseEstimate(frame, stamp, True, "", caps, conf, (x, y, heading), ground_face(caps))

    def _ambiguous(self, fits: tuple, strain_m: np.ndarray | None, caps: np.ndarray, rms: float) -> str:
        """Non-empty when an unseen cap has a second placement, far from the first, that fits as well."""
        hidden = [i for i, f in enumerate(fits) if f is None]
        if not hidden:
            return ""
        g, cfg = self.geometry, self.config
        for cap in hidden:
            start = initial_guess(fits, strain_m, g, exclude={cap: caps[cap]}, exclude_radius_m=0.05)
            other = solve(fits, strain_m, g, cfg, start=start)
            if other.ok and np.linalg.norm(other.caps[cap] - caps[cap]) > 0.02 \
                    and other.strain_rms_m < 1.5 * rms + 0.002:
                return (f"cap {cap} not seen and two placements fit the strain lengths "
                        f"(rms {rms * 1000:.1f} vs {other.strain_rms_m * 1000:.1f} mm)")
        return ""

    def _placeable(self, fits: tuple, strain_m: np.ndarray | None) -> str:
        """Empty string when the unseen caps can be placed from what was seen; else the reason."""
        hidden = [i for i, f in enumerate(fits) if f is None]
        if not hidden:
            return ""
        names = ", ".join(str(i) for i in hidden)
        if strain_m is None:
            return f"cap(s) {names} not seen and no strain lengths to place them"
        if len(hidden) > 1:
            # Two unseen caps share tendons with each other and the system has mirror solutions.
            return f"caps {names} not seen: at most one unseen cap can be placed from strain lengths"
        for cap in hidden:
            known = 0
            for t, (i, j) in enumerate(self.geometry.tendon_pairs):
                other = j if i == cap else i if j == cap else None
                if other is not None and fits[other] is not None and np.isfinite(strain_m[t]):
                    known += 1
            partner = [c for pair in self.geometry.rod_caps if cap in pair for c in pair if c != cap][0]
            if known + (fits[partner] is not None) < 3:
                return f"cap {cap} not seen and too few seen neighbours with strain lengths to place it"
        return ""
