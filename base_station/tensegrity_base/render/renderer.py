"""Synthetic RGB-D renderer of the robot, floor, decals and obstacles (numpy + OpenCV, no torch).

`render_frame(camera, endcaps_m, ...)` ray-casts, per pixel, the floor, floor decals, obstacles,
the six coloured end-cap spheres, the rod bodies (bare rod, two motor assemblies, electronics
housing; sizes from robot_3bar.json) and the nine tendons, shades them with one tilted light, and
applies the noise model. Each primitive is only traced inside its projected bounding box, which
keeps a 640x480 frame at a few tens of milliseconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from tensegrity_base.camera.model import CameraModel
from tensegrity_base.pose.geometry import RobotGeometry, default_geometry, robot_reference
from tensegrity_base.render import raycast
from tensegrity_base.render.noise import NoiseModel
from tensegrity_base.render.scene import (
    CAP_ALBEDO_RGB,
    HOUSING_RGB,
    MOTOR_RGB,
    ROD_RGB,
    TENDON_RGB,
    FloorDecal,
    Obstacle,
    Scene,
)

TENDON_RADIUS_M = 0.0012
HOUSING_RADIUS_M = 0.022
AMBIENT = 0.35


@dataclass(frozen=True)
class RodBody:
    """Rod body parts along the rod axis (metres, measured from the rod centre)."""

    bare_radius_m: float = 0.0016
    motor_radius_m: float = 0.020
    motor_length_m: float = 0.055
    motor_offset_m: float = 0.1039
    housing_length_m: float = 0.143
    housing_radius_m: float = HOUSING_RADIUS_M

    @classmethod
    def from_reference(cls) -> RodBody:
        parts = robot_reference()["rod_mass_parts_kg"]
        return cls(float(parts["bare_rod_radius_m"]), float(parts["motor_assembly_radius_m"]),
                   float(parts["motor_assembly_length_m"]), float(parts["motor_assembly_offset_from_centre_m"]),
                   float(parts["electronics_housing_length_m"]))


@lru_cache(maxsize=8)
def _rays(width: int, height: int, fx: float, fy: float, cx: float, cy: float, rot: bytes) -> np.ndarray:
    R = np.frombuffer(rot, dtype=float).reshape(3, 3)
    u = (np.arange(width) - cx) / fx
    v = (np.arange(height) - cy) / fy
    uu, vv = np.meshgrid(u, v)
    cam = np.stack([uu, vv, np.ones_like(uu)], axis=-1)
    return cam @ R.T


def world_rays(camera: CameraModel) -> np.ndarray:
    """(H, W, 3) world ray directions whose parameter t is the camera depth."""
    R = np.ascontiguousarray(np.asarray(camera.T_world_camera, dtype=float)[:3, :3])
    return _rays(camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, R.tobytes())


class _Buffers:
    """Z-buffer with normals and albedo; primitives write inside their pixel window only."""

    def __init__(self, camera: CameraModel):
        self.camera = camera
        self.o = camera.position_world
        self.d = world_rays(camera)
        h, w = camera.height, camera.width
        self.t = np.full((h, w), np.inf)
        self.n = np.zeros((h, w, 3))
        self.rgb = np.zeros((h, w, 3))
        self.owner = np.full((h, w), -1, np.int8)  # which end cap a pixel shows (-1: something else)

    def window(self, points: np.ndarray, pad_m: float) -> tuple[slice, slice] | None:
        corners = (points[:, None, :] + pad_m * np.array(
            [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])[None]).reshape(-1, 3)
        uv, z = self.camera.project(corners)
        h, w = self.camera.height, self.camera.width
        if np.any(z <= 1e-6):
            return slice(0, h), slice(0, w)
        u0, v0 = np.floor(uv.min(axis=0)).astype(int) - 2
        u1, v1 = np.ceil(uv.max(axis=0)).astype(int) + 3
        u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, w), min(v1, h)
        if u0 >= u1 or v0 >= v1:
            return None
        return slice(v0, v1), slice(u0, u1)

    def write(self, win: tuple[slice, slice], t: np.ndarray, n: np.ndarray, rgb: tuple[int, int, int],
              owner: int = -1) -> None:
        cur = self.t[win]
        closer = t < cur
        cur[closer] = t[closer]
        self.owner[win][closer] = owner
        self.n[win][closer] = n[closer]
        self.rgb[win][closer] = rgb

    def sphere(self, c: np.ndarray, r: float, rgb: tuple[int, int, int], owner: int = -1) -> None:
        win = self.window(c[None], r)
        if win is not None:
            t, n = raycast.sphere(self.o, self.d[win], c, r)
            self.write(win, t, n, rgb, owner)

    def cylinder(self, p0: np.ndarray, p1: np.ndarray, r: float, rgb: tuple[int, int, int],
                 closed: bool = False) -> None:
        win = self.window(np.stack([p0, p1]), r)
        if win is not None:
            t, n = raycast.cylinder(self.o, self.d[win], p0, p1, r, closed=closed)
            self.write(win, t, n, rgb)


def _floor(buf: _Buffers, scene: Scene) -> None:
    dz = buf.d[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -buf.o[2] / dz
    t = np.where((dz < 0) & (t > 0), t, np.inf)
    buf.t[:] = t
    buf.n[:] = (0.0, 0.0, 1.0)
    buf.rgb[:] = scene.floor_rgb
    for decal in scene.decals:
        _decal(buf, decal)


def _decal(buf: _Buffers, decal: FloorDecal) -> None:
    corners = decal.corners_world()
    win = buf.window(corners, 0.0)
    if win is None:
        return
    t = buf.t[win]
    p = buf.o + np.where(np.isfinite(t), t, 0.0)[..., None] * buf.d[win]
    c, s = math.cos(decal.yaw_rad), math.sin(decal.yaw_rad)
    rel = p[..., :2] - np.asarray(decal.center_xy)
    lx = rel[..., 0] * c + rel[..., 1] * s
    ly = -rel[..., 0] * s + rel[..., 1] * c
    img = decal.image if decal.image.ndim == 3 else np.repeat(decal.image[..., None], 3, axis=2)
    npx = img.shape[0]
    map_x = ((lx / decal.side_m + 0.5) * npx - 0.5).astype(np.float32)
    map_y = ((0.5 - ly / decal.side_m) * npx - 0.5).astype(np.float32)
    sampled = cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=(-1, -1, -1))
    inside = (np.abs(lx) < decal.side_m / 2) & (np.abs(ly) < decal.side_m / 2) & np.isfinite(t)
    buf.rgb[win][inside] = sampled[inside]


def _obstacle(buf: _Buffers, ob: Obstacle) -> None:
    cx, cy = ob.center
    if ob.kind == "box":
        half = np.array([ob.size[0] / 2, ob.size[1] / 2, ob.height_m / 2])
        c, s = math.cos(ob.yaw), math.sin(ob.yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        centre = np.array([cx, cy, ob.height_m / 2])
        win = buf.window(centre[None], float(np.linalg.norm(half)))
        if win is not None:
            t, n = raycast.box(buf.o, buf.d[win], centre, half, R)
            buf.write(win, t, n, ob.rgb)
    else:
        buf.cylinder(np.array([cx, cy, 0.0]), np.array([cx, cy, ob.height_m]), ob.radius, ob.rgb, closed=True)


def _robot(buf: _Buffers, caps: np.ndarray, geometry: RobotGeometry, body: RodBody,
           cap_rgb: dict[str, tuple[int, int, int]]) -> None:
    r = geometry.sphere_radius_m
    for rod, (a, b) in enumerate(geometry.rod_caps):
        colour = cap_rgb[geometry.colour_of_rod[rod]]
        buf.sphere(caps[a], r, colour, owner=a)
        buf.sphere(caps[b], r, colour, owner=b)
        mid = 0.5 * (caps[a] + caps[b])
        axis = caps[b] - caps[a]
        axis = axis / max(np.linalg.norm(axis), 1e-9)
        buf.cylinder(caps[a], caps[b], body.bare_radius_m, ROD_RGB)
        for sign in (-1.0, 1.0):
            mc = mid + sign * body.motor_offset_m * axis
            buf.cylinder(mc - 0.5 * body.motor_length_m * axis, mc + 0.5 * body.motor_length_m * axis,
                         body.motor_radius_m, MOTOR_RGB, closed=True)
        half = 0.5 * body.housing_length_m * axis
        buf.cylinder(mid - half, mid + half, body.housing_radius_m, HOUSING_RGB, closed=True)
    for i, j in geometry.tendon_pairs:
        u = caps[j] - caps[i]
        u = u / max(np.linalg.norm(u), 1e-9)
        buf.cylinder(caps[i] + r * u, caps[j] - r * u, TENDON_RADIUS_M, TENDON_RGB)


def render_frame(camera: CameraModel, endcaps_m: np.ndarray | None, obstacles: list[Obstacle] | tuple = (),
                 noise: NoiseModel | None = None, rng: np.random.Generator | None = None,
                 scene: Scene | None = None, geometry: RobotGeometry | None = None,
                 cap_rgb: dict[str, tuple[int, int, int]] | None = None,
                 hidden_caps: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Render one RGB-D frame.

    camera: intrinsics, depth scale and extrinsic. endcaps_m: (6, 3) world end-cap centres, or None
    for a frame without the robot. obstacles: extra obstacles (added to scene.obstacles). noise:
    sensor model (default NoiseModel()); rng: randomness (default seeded 0). hidden_caps: caps not
    drawn at all (as if covered), for occlusion tests.
    Returns (colour (H, W, 3) uint8 in RGB order, depth (H, W) uint16 in camera depth units, 0 = none).
    """
    rgb, depth, _ = render_frame_visibility(camera, endcaps_m, obstacles, noise, rng, scene, geometry, cap_rgb,
                                            hidden_caps)
    return rgb, depth


def render_frame_visibility(camera: CameraModel, endcaps_m: np.ndarray | None, obstacles=(),
                            noise: NoiseModel | None = None, rng: np.random.Generator | None = None,
                            scene: Scene | None = None, geometry: RobotGeometry | None = None,
                            cap_rgb: dict[str, tuple[int, int, int]] | None = None,
                            hidden_caps: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """render_frame plus the visible share (6,) of each end cap: its pixels in the image over the
    pixels a whole, unhidden sphere at its distance would cover (0 = hidden or out of view)."""
    noise = NoiseModel() if noise is None else noise
    rng = np.random.default_rng(0) if rng is None else rng
    scene = Scene() if scene is None else scene
    geometry = default_geometry() if geometry is None else geometry
    buf = _Buffers(camera)
    _floor(buf, scene)
    for ob in list(scene.obstacles) + list(obstacles):
        _obstacle(buf, ob)
    if endcaps_m is not None:
        caps = np.asarray(endcaps_m, dtype=float)
        if caps.shape != (6, 3):
            raise ValueError(f"render_frame: endcaps_m must be (6, 3), got {caps.shape}")
        colours = dict(CAP_ALBEDO_RGB if cap_rgb is None else cap_rgb)
        if hidden_caps:
            _robot_hidden(buf, caps, geometry, colours, hidden_caps)
        else:
            _robot(buf, caps, geometry, RodBody.from_reference(), colours)
    visible = np.zeros(6)
    if endcaps_m is not None:
        counts = np.bincount(buf.owner[buf.owner >= 0].ravel(), minlength=6)[:6]
        dist = np.linalg.norm(caps - camera.position_world, axis=1)
        visible = counts / (math.pi * (camera.fx * geometry.sphere_radius_m / dist) ** 2)
    rgb, depth = _shade_and_sense(buf, camera, noise, rng)
    return rgb, depth, visible


def _robot_hidden(buf: _Buffers, caps: np.ndarray, geometry: RobotGeometry,
                  colours: dict[str, tuple[int, int, int]], hidden: tuple[int, ...]) -> None:
    # Draw the robot, then paint the hidden caps' pixels as a floor-coloured cover lying on them.
    _robot(buf, caps, geometry, RodBody.from_reference(), colours)
    for cap in hidden:
        buf.sphere(caps[cap], geometry.sphere_radius_m * 1.35, (120, 120, 120), owner=-1)


def _shade_and_sense(buf: _Buffers, camera: CameraModel, noise: NoiseModel,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    tilt = rng.uniform(0.0, noise.light_tilt_rad)
    az = rng.uniform(0.0, 2 * math.pi)
    light = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
    gain = rng.uniform(*noise.light_gain)
    n = buf.n
    facing = np.einsum("hwk,hwk->hw", n, buf.d) > 0
    n = np.where(facing[..., None], -n, n)
    diffuse = np.clip(n @ light, 0.0, 1.0)
    colour = buf.rgb * ((AMBIENT + (1.0 - AMBIENT) * diffuse) * gain)[..., None]
    if noise.blur_sigma_px > 0:
        colour = cv2.GaussianBlur(colour.astype(np.float32), (0, 0), noise.blur_sigma_px)
    if noise.motion_blur_px >= 2:
        colour = _motion_blur(colour.astype(np.float32), noise.motion_blur_px, rng.uniform(0.0, math.pi))
    if noise.colour_sigma > 0:
        colour = colour + rng.normal(0.0, noise.colour_sigma, colour.shape)
    valid = np.isfinite(buf.t)
    colour[~valid] = 0
    colour_u8 = np.clip(np.rint(colour), 0, 255).astype(np.uint8)

    z = np.where(valid, buf.t, 0.0)
    if noise.depth_sigma_m > 0:
        z = z + rng.normal(0.0, 1.0, z.shape) * noise.depth_sigma(z)
    units = np.rint(z * camera.depth_scale)
    units[~valid | (units <= 0) | (units > 65535)] = 0
    drop = np.zeros(z.shape, bool)
    if noise.edge_dropout > 0:
        t = np.where(valid, buf.t, 1e3)
        jump = np.zeros(z.shape, bool)
        dv = np.abs(np.diff(t, axis=0)) > noise.edge_jump_m
        dh = np.abs(np.diff(t, axis=1)) > noise.edge_jump_m
        jump[1:] |= dv
        jump[:-1] |= dv
        jump[:, 1:] |= dh
        jump[:, :-1] |= dh
        drop |= jump & (rng.random(z.shape) < noise.edge_dropout)
    if noise.random_dropout > 0:
        drop |= rng.random(z.shape) < noise.random_dropout
    units[drop] = 0
    return colour_u8, units.astype(np.uint16)


def _motion_blur(colour: np.ndarray, length_px: float, angle_rad: float) -> np.ndarray:
    """Average along a straight streak of `length_px` pixels at `angle_rad` (a moving robot or camera)."""
    n = int(math.ceil(length_px)) | 1
    kernel = np.zeros((n, n), np.float32)
    c, s, mid = math.cos(angle_rad), math.sin(angle_rad), n // 2
    for t in np.linspace(-0.5 * length_px, 0.5 * length_px, 4 * n):
        kernel[int(round(mid + t * s)), int(round(mid + t * c))] = 1.0
    return cv2.filter2D(colour, -1, kernel / kernel.sum(), borderType=cv2.BORDER_REPLICATE)
