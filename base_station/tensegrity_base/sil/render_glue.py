"""The renderer + estimator behind `--sil-camera render`.

One 640x480 overhead camera at 2.4 m (the lab's, robot_3bar.json) sees about 2.5 m x 1.9 m of
floor, less than a 4 m course, so the SIL camera is a row/grid of such cameras, each with its own
pose estimator (one tracker per camera stream), spaced to cover the course boundary with overlap.
The camera for a frame is the one whose view centre is nearest the robot (chosen from the plant's
true position: that choice is the only use of the truth; the pose itself is measured).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from tensegrity_base.camera.model import CameraModel, default_overhead_camera
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.pose.geometry import default_geometry
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.render.scene import Obstacle

# Usable floor per camera (m), a little inside the 2.5 m x 1.9 m view so the robot is seen whole.
TILE_M = (2.0, 1.6)
HEIGHT_M = 2.4


@dataclass
class Measurement:
    valid: bool
    pose: tuple[float, float, float] | None
    face: str | None
    confidence: float
    reason: str = ""
    camera: int = 0
    render_s: float = 0.0
    estimate_s: float = 0.0
    caps_px: list[list[float]] | None = None  # the detected end caps in the image (u, v pixels)


@dataclass
class Drawn:
    """One rendered frame: which camera, colour (H, W, 3) uint8, depth (H, W) uint16, the strain
    sensors' tendon lengths (9,) mm, and the drawing time (s)."""

    camera: int
    rgb: np.ndarray
    depth: np.ndarray
    strain_mm: np.ndarray
    render_s: float


def camera_grid(course: Any) -> list[CameraModel]:
    """Overhead cameras whose views cover the course boundary."""
    b = course.boundary
    nx = max(1, math.ceil((b.xmax - b.xmin) / TILE_M[0]))
    ny = max(1, math.ceil((b.ymax - b.ymin) / TILE_M[1]))
    cams = []
    for i in range(nx):
        for j in range(ny):
            cx = b.xmin + (i + 0.5) * (b.xmax - b.xmin) / nx
            cy = b.ymin + (j + 0.5) * (b.ymax - b.ymin) / ny
            cams.append(default_overhead_camera((cx, cy), HEIGHT_M))
    return cams


class RenderEstimate:
    """Render the robot at a pose and measure it with the pose estimator."""

    def __init__(self, course: Any, camera_model: CameraModel | None = None, seed: int = 0):
        self.cameras = [camera_model] if camera_model is not None else camera_grid(course)
        self.centres = np.array([c.position_world[:2] for c in self.cameras])
        self.estimators = [PoseEstimator(c) for c in self.cameras]
        self.obstacles = [Obstacle.from_course(o.to_dict()) for o in course.obstacles]
        self.rng = np.random.default_rng(seed)
        self.geometry = default_geometry()
        self.frame = 0

    def draw(self, x: float, y: float, heading: float, face: str) -> Drawn:
        """Render the robot at (x m, y m, heading rad) on `face` with the nearest camera."""
        t0 = time.perf_counter()
        k = int(np.argmin(np.hypot(self.centres[:, 0] - x, self.centres[:, 1] - y)))
        caps = endcaps_at_pose(x, y, heading, tuple(int(c) for c in face.split(",")))
        rgb, depth = render_frame(self.cameras[k], caps, self.obstacles, rng=self.rng)
        # The strain sensors, calibrated, measure the tendon lengths of the shape drawn (+- 2 mm).
        strain_mm = self.geometry.tendon_lengths(caps) * 1000.0 + self.rng.normal(0.0, 2.0, 9)
        return Drawn(k, rgb, depth, strain_mm, time.perf_counter() - t0)

    def estimate(self, drawn: Drawn) -> Measurement:
        """Run camera `drawn.camera`'s pose estimator on a drawn frame."""
        t1 = time.perf_counter()
        self.frame += 1
        est = self.estimators[drawn.camera].estimate(drawn.rgb, drawn.depth, strain_mm=drawn.strain_mm,
                                                     frame=self.frame)
        t2 = time.perf_counter()
        k = drawn.camera
        if not est.valid or est.pose is None:
            return Measurement(False, None, None, 0.0, est.reason, k, drawn.render_s, t2 - t1)
        f = ",".join(str(c) for c in sorted(est.ground_face)) if est.ground_face else None
        uv, _ = self.cameras[k].project(est.endcaps_m)
        return Measurement(True, tuple(float(v) for v in est.pose), f, float(np.mean(est.confidence)), "", k,
                           drawn.render_s, t2 - t1, np.round(uv, 1).tolist())

    def measure(self, x: float, y: float, heading: float, face: str) -> Measurement:
        """Draw and estimate in one go."""
        return self.estimate(self.draw(x, y, heading, face))
