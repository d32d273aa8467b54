"""The SIL camera: the plant's pose as the overhead camera would report it.

Two kinds (the `--sil-camera` option):
  render  the synthetic renderer of the pose issue draws the robot at the plant's pose and ground
          face (render.resting.endcaps_at_pose + render.renderer.render_frame) and the pose
          estimator measures it, so the loop sees real estimator error and latency (the time spent
          drawing the frame is reported apart as `sim_s`: a real camera delivers frames, it does not
          draw them);
  truth   the plant's pose plus Gaussian noise (default sigma 3 mm and 0.3 deg, the published
          tracker's accuracy on rendered frames, shared/reference/README.md), and the plant's face.
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from tensegrity_base.daemon.pose_source import PoseReading
from tensegrity_base.sil.plant import PrimitivePlant, wrap_angle


class TruthCamera:
    """Plant pose + noise (see module docstring)."""

    def __init__(self, plant: PrimitivePlant, rng: np.random.Generator, pos_sigma_m: float = 0.003,
                 ang_sigma_rad: float = math.radians(0.3), invalid_fraction: float = 0.0):
        self.plant, self.rng = plant, rng
        self.pos_sigma_m, self.ang_sigma_rad = pos_sigma_m, ang_sigma_rad
        self.invalid_fraction = invalid_fraction

    def read(self) -> PoseReading:
        t = time.monotonic()
        x, y, h = self.plant.pose
        face = self.plant.face
        if self.invalid_fraction > 0 and self.rng.random() < self.invalid_fraction:
            return PoseReading(t, False, None, None, 0.0, (x, y, h))
        ex, ey = self.rng.normal(0.0, self.pos_sigma_m, 2)
        eh = self.rng.normal(0.0, self.ang_sigma_rad)
        return PoseReading(t, True, (x + float(ex), y + float(ey), wrap_angle(h + float(eh))), face, 1.0, (x, y, h),
                           time.monotonic() - t)


class RenderCamera:
    """Renderer + estimator on the plant's pose (see module docstring)."""

    def __init__(self, plant: PrimitivePlant, course: Any, camera_model: Any | None = None, seed: int = 0):
        from tensegrity_base.render.renderer import render_frame  # noqa: F401 (fails early if missing)
        from tensegrity_base.render.resting import endcaps_at_pose  # noqa: F401
        from tensegrity_base.sil import render_glue
        self.plant = plant
        self._glue = render_glue.RenderEstimate(course, camera_model, seed)

    def read(self) -> PoseReading:
        t = time.monotonic()
        x, y, h = self.plant.pose
        face = self.plant.face
        est = self._glue.measure(x, y, h, face)
        # The frame shows the plant at the moment drawing finished (the robot is at rest while the
        # loop asks for a pose), so that is its capture time: drawing is the simulator's cost, and a
        # real camera delivers frames without it. Age then counts only the estimator's time.
        t_capture = t + est.render_s
        return PoseReading(t_capture, est.valid, est.pose, est.face, est.confidence, (x, y, h), est.estimate_s,
                           sim_s=est.render_s, reason=est.reason)
