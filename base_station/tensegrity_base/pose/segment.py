"""HSV colour segmentation of the end caps, red handled across hue 0, and per-cap point sets."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from tensegrity_base.camera.model import CameraModel
from tensegrity_base.pose.config import HsvRange, TrackerConfig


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


def find_candidates(rgb: np.ndarray, depth: np.ndarray, camera: CameraModel,
                    config: TrackerConfig) -> dict[str, list[CapCandidate]]:
    """Cap candidates per colour: blobs with depth, merged when closer than config.merge_radius_m,
    largest first. Blobs without any depth reading are dropped."""
    out: dict[str, list[CapCandidate]] = {}
    for colour, mask in colour_masks(rgb, config).items():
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
        for k in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1:
            area = int(stats[k, cv2.CC_STAT_AREA])
            if area < config.min_blob_px:
                break
            x0, y0 = stats[k, cv2.CC_STAT_LEFT], stats[k, cv2.CC_STAT_TOP]
            w, h = stats[k, cv2.CC_STAT_WIDTH], stats[k, cv2.CC_STAT_HEIGHT]
            ys, xs = np.nonzero(labels[y0 - by:y0 - by + h, x0 - bx:x0 - bx + w] == k)
            pts = _blob_points(ys + y0, xs + x0, depth, camera, config.depth_gate_m)
            uv = np.array([xs.mean() + x0, ys.mean() + y0])
            if len(pts) == 0:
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
