"""Random robot scenes and synthetic frames folders (with truth/ and strain/) for tests and benchmarks."""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tensegrity_base.camera.frames import FramesWriter
from tensegrity_base.camera.model import CameraModel
from tensegrity_base.pose.geometry import default_geometry
from tensegrity_base.pose.se2 import ground_face, pose_from_endcaps
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import place, reference_shapes


def floor_extent(camera: CameraModel, margin_px: int = 60) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the floor seen at least `margin_px` inside the image edges."""
    us = np.array([margin_px, camera.width - margin_px, camera.width - margin_px, margin_px], float)
    vs = np.array([margin_px, margin_px, camera.height - margin_px, camera.height - margin_px], float)
    rays = np.stack([(us - camera.cx) / camera.fx, (vs - camera.cy) / camera.fy, np.ones(4)], 1)
    T = np.asarray(camera.T_world_camera)
    d = rays @ T[:3, :3].T
    t = -T[2, 3] / d[:, 2]
    pts = T[:3, 3] + t[:, None] * d
    return float(pts[:, 0].min()), float(pts[:, 0].max()), float(pts[:, 1].min()), float(pts[:, 1].max())


def random_endcaps(rng: np.random.Generator, camera: CameraModel, margin_px: int = 60) -> np.ndarray:
    """A reference shape (any primitive's start or end, any symmetric relabelling) at a random
    floor position inside the view and a random heading: (6, 3) metres."""
    shapes = list(reference_shapes().values())
    xmin, xmax, ymin, ymax = floor_extent(camera, margin_px)
    caps = shapes[int(rng.integers(len(shapes)))]
    return place(caps, rng.uniform(xmin + 0.2, xmax - 0.2), rng.uniform(ymin + 0.2, ymax - 0.2),
                 rng.uniform(-np.pi, np.pi))


def strain_from_endcaps(endcaps_m: np.ndarray, rng: np.random.Generator | None = None,
                        sigma_mm: float = 2.0) -> np.ndarray:
    """Tendon lengths (9,) in mm that strain sensors would report (geometry plus Gaussian noise)."""
    lengths = default_geometry().tendon_lengths(endcaps_m) * 1000.0
    if rng is not None and sigma_mm > 0:
        lengths = lengths + rng.normal(0.0, sigma_mm, 9)
    return lengths


def write_synthetic_folder(folder: Path | str, camera: CameraModel, scenes: Iterable[np.ndarray | None],
                           noise: NoiseModel | None = None, rng: np.random.Generator | None = None,
                           strain_sigma_mm: float = 2.0, obstacles=(), progress: bool = False,
                           cap_rgb: dict[str, tuple[int, int, int]] | None = None,
                           rate_hz: float | None = None) -> int:
    """Render every scene (end caps (6, 3), or None for an empty floor) into a frames folder with
    truth/ and strain/; returns the number of frames written. cap_rgb paints the caps (default
    ours). rate_hz: stamp frame k at k / rate_hz (a sequence); None writes no stamps (independent
    scenes, as random poses are)."""
    rng = np.random.default_rng(0) if rng is None else rng
    writer = FramesWriter(folder, camera)
    count = 0
    for index, caps in enumerate(tqdm(list(scenes), desc="render", disable=not progress)):
        rgb, depth = render_frame(camera, caps, obstacles, noise, rng, cap_rgb=cap_rgb)
        stamp = None if rate_hz is None else index / rate_hz
        if caps is None:
            writer.write(index, rgb, depth, timestamp_s=stamp)
        else:
            x, y, h = pose_from_endcaps(caps)
            writer.write(index, rgb, depth, strain_from_endcaps(caps, rng, strain_sigma_mm), caps, timestamp_s=stamp,
                         pose=[x, y, h], ground_face=list(ground_face(caps)))
        count += 1
    return count
