"""HSV colour segmentation of the end caps, red handled across hue 0, and per-cap point sets."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from tensegrity_base.camera.model import CameraModel
from tensegrity_base.pose.config import HsvRange, TrackerConfig

MAX_BLOBS_PER_COLOUR = 16


def hsv_mask(hsv: np.ndarray, rng: HsvRange) -> np.ndarray:
    """uint8 mask (0/255) of pixels of an OpenCV HSV image inside a range; low hue > high hue wraps."""
    lo, hi = rng
    if lo[0] <= hi[0]:
        return cv2.inRange(hsv, np.array(lo, np.uint8), np.array(hi, np.uint8))
    upper = cv2.inRange(hsv, np.array(lo, np.uint8), np.array((180, hi[1], hi[2]), np.uint8))
    lower = cv2.inRange(hsv, np.array((0, lo[1], lo[2]), np.uint8), np.array(hi, np.uint8))
    return cv2.bitwise_or(upper, lower)


def colour_masks(rgb: np.ndarray, config: TrackerConfig) -> dict[str, np.ndarray]:
    """Masks per colour name for an RGB uint8 image (H, W, 3)."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    return {colour: hsv_mask(hsv, rng) for colour, rng in config.hsv.items()}


def widened(rng: HsvRange, hue: int, sat: int, val: int) -> HsvRange:
    """An HSV range widened by `hue` on each side (wrapping across 0) and with its saturation and
    value floors lowered by `sat` and `val` (never below 45 and 25: a grey floor and black shadows stay out)."""
    (h0, s0, v0), (h1, s1, v1) = rng
    span = (h1 - h0) % 180 if h0 > h1 else h1 - h0
    if span + 2 * hue >= 179:
        return rng
    lo_h, hi_h = (h0 - hue) % 180, (h1 + hue) % 180
    if h0 <= h1 and h0 - hue >= 0 and h1 + hue <= 180:
        lo_h, hi_h = h0 - hue, h1 + hue
    return ((lo_h, max(min(s0, 45), s0 - sat), max(min(v0, 25), v0 - val)), (hi_h, s1, v1))


def floor_height(depth: np.ndarray, camera: CameraModel, step: int = 8) -> float:
    """Median world z (m) of every `step`-th depth pixel: the floor's height in camera.json's world
    (0 when the camera pose is right; the robot covers a few percent of the image). NaN without depth."""
    sub = depth[::step, ::step]
    vs, us = np.nonzero(sub)
    if len(vs) < 50:
        return float("nan")
    z = sub[vs, us].astype(float) / camera.depth_scale
    return float(np.median(camera.backproject(us * step, vs * step, z)[:, 2]))


@dataclass
class CapCandidate:
    """World points (N, 3) of one colour blob cluster, believed to be one end cap; pixel_uv (2,) is
    the mean pixel (u, v) of its blob(s)."""

    colour: str
    points: np.ndarray
    pixels: int
    pixel_uv: np.ndarray

    @property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)


def _blob_points(ys: np.ndarray, xs: np.ndarray, depth: np.ndarray, camera: CameraModel,
                 gate_m: float) -> np.ndarray:
    z = depth[ys, xs].astype(float) / camera.depth_scale
    ok = z > 0
    if not np.any(ok):
        return np.zeros((0, 3))
    zs = z[ok]
    # Keep the near surface: the rim of a blob often sees the floor or a rod behind the cap.
    near = np.abs(zs - np.median(zs)) < gate_m
    return camera.backproject(xs[ok][near], ys[ok][near], zs[near])


def find_candidates(rgb: np.ndarray | None, depth: np.ndarray, camera: CameraModel, config: TrackerConfig,
                    floor_z: float = 0.0, hsv: np.ndarray | None = None,
                    ranges: dict[str, HsvRange] | None = None) -> dict[str, list[CapCandidate]]:
    """Cap candidates per colour: blobs with depth, merged when closer than config.merge_radius_m,
    largest first. Blobs without any depth reading, and blobs lying flat on the floor (median height
    above `floor_z` under config.min_cap_height_m: paint, tape, a decal) are dropped. `hsv` (the
    image already in OpenCV HSV) and `ranges` (default config.hsv) save work on a second pass."""
    out: dict[str, list[CapCandidate]] = {}
    if hsv is None:
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    ranges = config.hsv if ranges is None else ranges
    for colour, rng in ranges.items():
        mask = hsv_mask(hsv, rng)
        # Label only the bounding box of the mask's pixels: the robot covers a few percent of the
        # image, and labelling the whole frame three times was most of the estimator's time.
        bx, by, bw, bh = cv2.boundingRect(mask)
        if bw == 0 or bh == 0:
            out[colour] = []
            continue
        _, labels, stats, _ = cv2.connectedComponentsWithStats(mask[by:by + bh, bx:bx + bw], connectivity=8)
        stats[:, cv2.CC_STAT_LEFT] += bx
        stats[:, cv2.CC_STAT_TOP] += by
        clusters: list[CapCandidate] = []
        # The largest blobs only: a cap is among them, and a noisy frame can hold thousands of specks.
        for k in np.argsort(-stats[1:, cv2.CC_STAT_AREA])[:MAX_BLOBS_PER_COLOUR] + 1:
            area = int(stats[k, cv2.CC_STAT_AREA])
            if area < config.min_blob_px:
                break
            x0, y0 = stats[k, cv2.CC_STAT_LEFT], stats[k, cv2.CC_STAT_TOP]
            w, h = stats[k, cv2.CC_STAT_WIDTH], stats[k, cv2.CC_STAT_HEIGHT]
            ys, xs = np.nonzero(labels[y0 - by:y0 - by + h, x0 - bx:x0 - bx + w] == k)
            pts = _blob_points(ys + y0, xs + x0, depth, camera, config.depth_gate_m)
            uv = np.array([xs.mean() + x0, ys.mean() + y0])
            if len(pts) == 0 or np.median(pts[:, 2]) - floor_z < config.min_cap_height_m:
                continue
            for cl in clusters:
                if np.linalg.norm(cl.centroid - pts.mean(axis=0)) < config.merge_radius_m:
                    cl.pixel_uv = (cl.pixel_uv * cl.pixels + uv * area) / (cl.pixels + area)
                    cl.points = np.vstack([cl.points, pts])
                    cl.pixels += area
                    break
            else:
                clusters.append(CapCandidate(colour, pts, area, uv))
        out[colour] = sorted(clusters, key=lambda c: -c.pixels)
    return out
