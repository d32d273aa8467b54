"""Noise model of the synthetic RGB-D camera (depth noise and quantisation, missing depth at edges,
colour noise, lighting change)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoiseModel:
    """Sensor imperfections applied by `render_frame`.

    depth_sigma_m: depth noise sigma at 1 m; it grows with depth as sigma * (1 + z^2) / 2 (so at
    2.4 m it is about 3.4 x the 1 m value). Quantisation to 1 / depth_scale always applies.
    edge_dropout: probability that a pixel at a depth edge (jump over `edge_jump_m` to a
    neighbour) reads 0. random_dropout: probability that any pixel reads 0.
    colour_sigma: Gaussian colour noise in 8-bit levels. light_gain: range of a global brightness
    factor drawn per frame; light_tilt_rad: largest tilt of the light from straight down.
    blur_sigma_px: optical blur of the colour image (mixes colours at edges).
    motion_blur_px: length of a straight motion-blur streak in the colour image, in a random
    direction per frame (0 = none; the depth image is left sharp, as a short-exposure depth camera).
    """

    depth_sigma_m: float = 0.0015
    edge_dropout: float = 0.6
    edge_jump_m: float = 0.02
    random_dropout: float = 0.005
    colour_sigma: float = 3.0
    light_gain: tuple[float, float] = (0.8, 1.2)
    light_tilt_rad: float = 0.35
    blur_sigma_px: float = 0.6
    motion_blur_px: float = 0.0

    @classmethod
    def none(cls) -> NoiseModel:
        """A perfect sensor (still quantised to the depth scale)."""
        return cls(0.0, 0.0, 0.02, 0.0, 0.0, (1.0, 1.0), 0.0, 0.0)

    def depth_sigma(self, z_m: np.ndarray) -> np.ndarray:
        """Depth noise sigma (m) at camera depth z (m)."""
        return self.depth_sigma_m * (1.0 + np.square(z_m)) / 2.0
