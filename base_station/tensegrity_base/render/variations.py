"""Randomly varied scenes for robustness tests: a robot painted and lit differently from ours.

`random_variation(rng, camera, kind)` draws one scene of the issue-18 benchmark: cap colours anywhere
within +-20 degrees of their nominal hue (red 0, green 120, blue 240 degrees; red crosses hue 0),
brightness 0.6-1.4 x, depth noise 2-5 mm at the robot's distance, and per `kind` one cap hidden, the robot partly out
of view, red distractors on the floor or motion blur. `render_variation` renders it.
"""
from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, field, replace

import numpy as np

from tensegrity_base.camera.model import CameraModel
from tensegrity_base.render.dataset import floor_extent, random_endcaps
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.renderer import render_frame_visibility
from tensegrity_base.render.resting import place, reference_shapes
from tensegrity_base.render.scene import FloorDecal, Scene

NOMINAL_HUE_DEG = {"red": 0.0, "green": 120.0, "blue": 240.0}
KINDS = ("clean", "occluded", "out_of_view", "distractors", "motion_blur")


def painted_caps(rng: np.random.Generator, spread_deg: float = 20.0) -> dict[str, tuple[int, int, int]]:
    """Cap albedos (RGB 0..255) with hues drawn within +-spread_deg of nominal, saturation 0.7-0.95
    and value 0.55-0.85."""
    out = {}
    for name, hue in NOMINAL_HUE_DEG.items():
        h = ((hue + rng.uniform(-spread_deg, spread_deg)) % 360.0) / 360.0
        r, g, b = colorsys.hsv_to_rgb(h, rng.uniform(0.7, 0.95), rng.uniform(0.55, 0.85))
        out[name] = (int(round(255 * r)), int(round(255 * g)), int(round(255 * b)))
    return out


def red_distractors(rng: np.random.Generator, camera: CameraModel, count: int = 3) -> list[FloorDecal]:
    """Flat red squares (tape, paper) on the floor in view, of cap size or larger."""
    xmin, xmax, ymin, ymax = floor_extent(camera, 40)
    out = []
    for _ in range(count):
        hue = rng.uniform(-20, 20) % 360 / 360.0
        rgb = np.array(colorsys.hsv_to_rgb(hue, rng.uniform(0.7, 0.95), rng.uniform(0.6, 0.9))) * 255
        img = np.broadcast_to(rgb.astype(np.uint8), (8, 8, 3)).copy()
        out.append(FloorDecal(img, (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)), rng.uniform(0.03, 0.08),
                              rng.uniform(0, math.pi)))
    return out


@dataclass
class Variation:
    """One varied scene: true caps (6, 3), cap albedos, noise, extra scene, hidden caps, kind."""

    caps: np.ndarray
    cap_rgb: dict[str, tuple[int, int, int]]
    noise: NoiseModel
    kind: str
    scene: Scene = field(default_factory=Scene)
    hidden: tuple[int, ...] = ()
    visible: np.ndarray = field(default_factory=lambda: np.zeros(6))

    @property
    def fully_visible(self) -> bool:
        """Every cap shows at least half of a whole sphere's pixels (rendered truth)."""
        return bool(np.all(self.visible >= 0.5))


def _edge_caps(rng: np.random.Generator, camera: CameraModel) -> np.ndarray:
    """A robot straddling an image edge: its centroid just inside, some caps outside the view."""
    xmin, xmax, ymin, ymax = floor_extent(camera, 0)
    side = int(rng.integers(4))
    along = rng.uniform(0.2, 0.8)
    inset = rng.uniform(0.1, 0.2)  # one or two caps outside the view, not the whole robot
    x = {0: xmin + inset, 1: xmax - inset}.get(side, xmin + along * (xmax - xmin))
    y = {2: ymin + inset, 3: ymax - inset}.get(side, ymin + along * (ymax - ymin))
    shapes = list(reference_shapes().values())
    return place(shapes[int(rng.integers(len(shapes)))], x, y, rng.uniform(-math.pi, math.pi))


def random_variation(rng: np.random.Generator, camera: CameraModel, kind: str,
                     cap_rgb: dict[str, tuple[int, int, int]] | None = None) -> Variation:
    """Draw one scene of `kind` (one of KINDS); cap_rgb fixes the paint (a sequence keeps its robot)."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r} is not one of {', '.join(KINDS)}")
    gain = rng.uniform(0.6, 1.4)
    # 2-5 mm of depth noise where the robot is (NoiseModel's sigma is quoted at 1 m and grows with depth)
    at_robot = float(NoiseModel(depth_sigma_m=1.0).depth_sigma(np.array(camera.position_world[2])))
    noise = replace(NoiseModel(), depth_sigma_m=rng.uniform(0.002, 0.005) / at_robot, light_gain=(gain, gain))
    paint = painted_caps(rng) if cap_rgb is None else cap_rgb
    caps = _edge_caps(rng, camera) if kind == "out_of_view" else random_endcaps(rng, camera)
    v = Variation(caps, paint, noise, kind)
    if kind == "occluded":
        v.hidden = (int(rng.integers(6)),)
    elif kind == "distractors":
        v.scene = Scene(decals=red_distractors(rng, camera, int(rng.integers(2, 5))))
    elif kind == "motion_blur":
        v.noise = replace(noise, motion_blur_px=rng.uniform(4.0, 12.0))
    return v


def render_variation(camera: CameraModel, v: Variation, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(rgb, depth) of a varied scene; the caps' visible shares go to v.visible."""
    rgb, depth, v.visible = render_frame_visibility(camera, v.caps, noise=v.noise, rng=rng, scene=v.scene,
                                                    cap_rgb=v.cap_rgb, hidden_caps=v.hidden)
    return rgb, depth
