"""Colour calibration without hand tuning: find the six caps by shape and depth, then their colours.

Per frame: pixels that are saturated and stand above the floor (world height from the depth image,
measured from the floor seen in the same frame) form blobs; a blob is a cap when its size and
roundness match a sphere of the robot's cap radius at its distance. Blobs are paired by hue into
rods at the rod length (two caps of one colour, 0.295 m apart); a frame counts when exactly three
such pairs of clearly different hues are found. Over all counted frames the three hue groups are
assigned to the robot file's colour names by nearest nominal hue, and each colour's range is the
observed spread of its pixels plus margins. Red (or any colour) across hue 0 is handled by working
on the hue circle throughout.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from tensegrity_base.camera.calibration import fit_floor_plane
from tensegrity_base.camera.model import CameraModel
from tensegrity_base.errors import InputError
from tensegrity_base.pose.geometry import RobotGeometry

#: OpenCV hue (0..180) of colour names a robot file may use for its rods
NOMINAL_HUE = {"red": 0, "orange": 12, "yellow": 28, "lime": 45, "green": 60, "cyan": 90, "teal": 85,
               "blue": 120, "purple": 140, "violet": 135, "magenta": 150, "pink": 165}
MIN_SATURATION = 90
MIN_VALUE = 35
MIN_HEIGHT_M = 0.008
PAIR_HUE_TOL = 12  # hue units: the two caps of one rod
MIN_HUE_SEPARATION = 20  # hue units between the three rods' colours
ROD_TOLERANCE_M = 0.025


def hue_diff(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Signed smallest difference a - b on the OpenCV hue circle (period 180), in [-90, 90)."""
    return (np.asarray(a, float) - np.asarray(b, float) + 90.0) % 180.0 - 90.0


def circular_mean(h: np.ndarray) -> float:
    ang = np.asarray(h, float) * (2 * math.pi / 180.0)
    return float(math.atan2(np.sin(ang).mean(), np.cos(ang).mean()) * 180.0 / (2 * math.pi)) % 180.0


@dataclass
class CapBlob:
    """A sphere-like saturated blob: centre estimate (3,) in camera coordinates (m), its pixels' H, S, V values."""

    centre: np.ndarray
    hue: float
    pixels_hsv: np.ndarray


def find_cap_blobs(rgb: np.ndarray, depth: np.ndarray, camera: CameraModel, geometry: RobotGeometry,
                   min_px: int = 6) -> list[CapBlob]:
    """Saturated blobs standing above the floor whose size and roundness match a cap sphere (only the
    camera's intrinsics and depth scale are used). Raises InputError when the depth image is too
    sparse to fit the floor."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    vs, us = np.nonzero(depth)
    z = depth[vs, us].astype(float) / camera.depth_scale
    # Camera frame throughout, with the floor plane fitted to this depth image: only the intrinsics
    # are needed, so colours can be calibrated before (or without) calibrate-camera.
    world = np.stack([(us - camera.cx) / camera.fx * z, (vs - camera.cy) / camera.fy * z, z], 1)
    normal, offset = fit_floor_plane(depth, camera)
    height = np.full(depth.shape, np.nan)
    height[vs, us] = world @ normal + offset
    with np.errstate(invalid="ignore"):
        mask = ((hsv[..., 1] >= MIN_SATURATION) & (hsv[..., 2] >= MIN_VALUE)
                & (height > MIN_HEIGHT_M) & (height < 0.6)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    world_img = np.full(depth.shape + (3,), np.nan)
    world_img[vs, us] = world
    out = []
    cam_pos = np.zeros(3)
    for k in range(1, n):
        area = int(stats[k, cv2.CC_STAT_AREA])
        if area < min_px:
            continue
        x0, y0, w, h = (int(stats[k, i]) for i in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH,
                                                     cv2.CC_STAT_HEIGHT))
        ys, xs = np.nonzero(labels[y0:y0 + h, x0:x0 + w] == k)
        ys, xs = ys + y0, xs + x0
        pts = world_img[ys, xs]
        pts = pts[np.isfinite(pts[:, 0])]
        if len(pts) < 3:
            continue
        dist = float(np.linalg.norm(np.median(pts, axis=0) - cam_pos))
        r_px = camera.fx * geometry.sphere_radius_m / dist
        (_, _), rc = cv2.minEnclosingCircle(np.stack([xs, ys], 1).astype(np.float32))
        fill = area / (math.pi * max(rc, 0.5) ** 2)
        if not (0.6 * r_px <= rc + 0.5 <= 1.4 * r_px + 1.0) or fill < 0.45:
            continue
        vals = hsv[ys, xs].astype(float)
        centre = np.median(pts, axis=0)
        centre = centre + geometry.sphere_radius_m * 0.5 * (centre - cam_pos) / dist
        out.append(CapBlob(centre, circular_mean(vals[:, 0]), vals))
    return out


def pair_rods(blobs: list[CapBlob], geometry: RobotGeometry) -> list[tuple[CapBlob, CapBlob]] | None:
    """Three disjoint pairs of blobs, each of one hue and at the rod length, the three hues well
    apart; None unless exactly one best such set exists among the blobs."""
    pairs = []
    for a, b in itertools.combinations(range(len(blobs)), 2):
        d = float(np.linalg.norm(blobs[a].centre - blobs[b].centre))
        dh = abs(float(hue_diff(blobs[a].hue, blobs[b].hue)))
        if abs(d - geometry.rod_length_m) < ROD_TOLERANCE_M and dh < PAIR_HUE_TOL:
            pairs.append((a, b, dh))
    best, best_cost = None, math.inf
    for trio in itertools.combinations(pairs, 3):
        used = {i for p in trio for i in p[:2]}
        if len(used) != 6:
            continue
        hues = [circular_mean(np.array([blobs[p[0]].hue, blobs[p[1]].hue])) for p in trio]
        if min(abs(float(hue_diff(x, y))) for x, y in itertools.combinations(hues, 2)) < MIN_HUE_SEPARATION:
            continue
        cost = sum(p[2] for p in trio)
        if cost < best_cost:
            best, best_cost = trio, cost
    if best is None:
        return None
    return [(blobs[a], blobs[b]) for a, b, _ in best]


@dataclass(frozen=True)
class ColourResult:
    """Calibrated ranges per colour name, the mean hue seen, pixel counts and frames used."""

    hsv: dict[str, tuple[tuple[int, int, int], tuple[int, int, int]]]
    mean_hue: dict[str, float]
    pixels: dict[str, int]
    frames_used: int
    frames_seen: int


def assign_names(group_hues: list[float], names: tuple[str, ...]) -> list[str]:
    """The permutation of rod colour names whose nominal hues are closest to the groups' hues."""
    for n in names:
        if n not in NOMINAL_HUE:
            raise InputError(f"robot file: rod colour {n!r} is not one of {', '.join(sorted(NOMINAL_HUE))}")
    best = min(itertools.permutations(names),
               key=lambda p: sum(abs(float(hue_diff(h, NOMINAL_HUE[n]))) for h, n in zip(group_hues, p, strict=True)))
    return list(best)


def _range(values: np.ndarray, centre: float, lo_cut: float, hi_cut: float) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    dev = hue_diff(values[:, 0], centre)
    # Rim pixels mix a cap's colour with the floor's and a rod's: the central 90 % and a margin of
    # half that spread (at least 5 hue units) cover lighting changes without taking in the rim.
    lo_d, hi_d = np.percentile(dev, 5), np.percentile(dev, 95)
    margin = max(5.0, 0.5 * (hi_d - lo_d))
    lo_d, hi_d = max(lo_d - margin, lo_cut), min(hi_d + margin, hi_cut)
    h_lo, h_hi = int(math.floor(centre + lo_d)) % 180, int(math.ceil(centre + hi_d)) % 180
    s_lo = int(max(50, 0.7 * np.percentile(values[:, 1], 5)))
    v_lo = int(max(25, 0.5 * np.percentile(values[:, 2], 5)))
    return (h_lo, s_lo, v_lo), (h_hi, 255, 255)


def calibrate_colours(frames, camera: CameraModel, geometry: RobotGeometry) -> ColourResult:
    """Colour ranges from frames (iterable of (rgb, depth)); raises InputError when the caps
    cannot be found in any frame or two rods' colours are too close to tell apart."""
    found: list[list[tuple[float, np.ndarray]]] = []
    seen = 0
    for rgb, depth in frames:
        seen += 1
        pairs = pair_rods(find_cap_blobs(rgb, depth, camera, geometry), geometry)
        if pairs is not None:
            found.append([(circular_mean(np.array([a.hue, b.hue])), np.vstack([a.pixels_hsv, b.pixels_hsv]))
                          for a, b in pairs])
    if not found:
        raise InputError(f"no frame of {seen} shows six caps (three colour pairs at the rod length "
                         f"{geometry.rod_length_m} m, standing on the floor, fully in view); record frames "
                         "with the whole robot in view and nothing covering its caps")
    # Group the pairs of every frame by hue around the first frame's three hues (two passes).
    centres = sorted(h for h, _ in found[0])
    for _ in range(2):
        groups: list[list[np.ndarray]] = [[], [], []]
        hues: list[list[float]] = [[], [], []]
        for frame in found:
            for h, px in frame:
                k = int(np.argmin([abs(float(hue_diff(h, c))) for c in centres]))
                groups[k].append(px)
                hues[k].append(h)
        centres = [circular_mean(np.array(h)) if h else c for h, c in zip(hues, centres, strict=True)]
    names = assign_names(centres, geometry.colour_of_rod)
    hsv, mean_hue, pixels = {}, {}, {}
    for k in range(3):
        diffs = [float(hue_diff(centres[j], centres[k])) for j in range(3) if j != k]
        # Never reach past half-way to a neighbouring colour on the hue circle.
        lo_cut = 0.5 * max(d if d < 0 else d - 180.0 for d in diffs)
        hi_cut = 0.5 * min(d if d > 0 else d + 180.0 for d in diffs)
        values = np.vstack(groups[k])
        name = names[k]
        hsv[name] = _range(values, centres[k], lo_cut + 1.0, hi_cut - 1.0)
        mean_hue[name], pixels[name] = centres[k], len(values)
    for (a, ha), (b, hb) in itertools.combinations(mean_hue.items(), 2):
        if abs(float(hue_diff(ha, hb))) < MIN_HUE_SEPARATION:
            raise InputError(f"the {a} and {b} caps' hues ({ha:.0f} and {hb:.0f}) are too close to tell apart; "
                             "paint them further apart")
    return ColourResult(hsv, mean_hue, pixels, len(found), seen)
