"""Pinhole camera model and the `camera.json` file.

camera.json (version 1): `width`, `height` (pixels), `fx`, `fy`, `cx`, `cy` (pixels), `depth_scale`
(depth-image units per metre, e.g. 1000 for millimetres, 4000 for an L515) and `T_world_camera`
(4 x 4 row-major world-from-camera transform; world z up with the floor at z = 0; camera frame as
OpenCV: x right, y down, z forward along the optical axis).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tensegrity_base.errors import InputError

CAMERA_VERSION = 1


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics (pixels), depth scale (units per metre) and world-from-camera extrinsic (4, 4)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    depth_scale: float = 1000.0
    T_world_camera: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def K(self) -> np.ndarray:
        """3x3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def T_camera_world(self) -> np.ndarray:
        """Camera-from-world (4, 4)."""
        return np.linalg.inv(self.T_world_camera)

    @property
    def position_world(self) -> np.ndarray:
        """Camera centre (3,) in world metres."""
        return np.asarray(self.T_world_camera)[:3, 3].copy()

    def world_to_camera(self, points_world: np.ndarray) -> np.ndarray:
        """Points (N, 3) world -> camera frame (N, 3)."""
        T = self.T_camera_world
        return np.asarray(points_world, dtype=float) @ T[:3, :3].T + T[:3, 3]

    def camera_to_world(self, points_cam: np.ndarray) -> np.ndarray:
        """Points (N, 3) camera frame -> world (N, 3)."""
        T = np.asarray(self.T_world_camera)
        return np.asarray(points_cam, dtype=float) @ T[:3, :3].T + T[:3, 3]

    def project(self, points_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) (u right, v down) and camera depth z (N,) of world points (N, 3)."""
        pc = self.world_to_camera(np.atleast_2d(points_world))
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.fx * pc[:, 0] / z + self.cx, self.fy * pc[:, 1] / z + self.cy], axis=1)
        return uv, z

    def pixel_rays_camera(self) -> np.ndarray:
        """Unit-z ray directions (H, W, 3) in the camera frame for every pixel centre."""
        u = (np.arange(self.width) - self.cx) / self.fx
        v = (np.arange(self.height) - self.cy) / self.fy
        uu, vv = np.meshgrid(u, v)
        return np.stack([uu, vv, np.ones_like(uu)], axis=-1)

    def backproject(self, u: np.ndarray, v: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
        """World points (N, 3) of pixels (u, v) with camera depth z in metres."""
        z = np.asarray(depth_m, dtype=float)
        pc = np.stack([(np.asarray(u) - self.cx) / self.fx * z, (np.asarray(v) - self.cy) / self.fy * z, z], axis=1)
        return self.camera_to_world(pc)

    def with_extrinsic(self, T_world_camera: np.ndarray) -> CameraModel:
        """Copy with another world-from-camera transform."""
        return CameraModel(self.width, self.height, self.fx, self.fy, self.cx, self.cy, self.depth_scale,
                           np.asarray(T_world_camera, dtype=float))

    def to_json_dict(self) -> dict:
        return {
            "version": CAMERA_VERSION, "width": int(self.width), "height": int(self.height),
            "fx": float(self.fx), "fy": float(self.fy), "cx": float(self.cx), "cy": float(self.cy),
            "depth_scale": float(self.depth_scale),
            "T_world_camera": [[float(v) for v in row] for row in np.asarray(self.T_world_camera)],
        }


def look_at(eye: np.ndarray, target: np.ndarray, up_hint: np.ndarray = (0.0, 1.0, 0.0)) -> np.ndarray:
    """World-from-camera (4, 4) of a camera at `eye` looking at `target` (OpenCV axes).

    `up_hint` is the world direction that should appear towards the top of the image (-y camera).
    """
    eye = np.asarray(eye, dtype=float)
    z = np.asarray(target, dtype=float) - eye
    z /= np.linalg.norm(z)
    up = np.asarray(up_hint, dtype=float)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: up_hint is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def default_overhead_camera(center_xy: tuple[float, float] = (0.0, 0.0), height_m: float = 2.4,
                            tilt_rad: float = 0.0, depth_scale: float = 4000.0) -> CameraModel:
    """A 640x480 L515-like camera (intrinsics from robot_3bar.json) looking down from `height_m`."""
    cx, cy = center_xy
    eye = np.array([cx, cy - height_m * math.tan(tilt_rad), height_m])
    T = look_at(eye, np.array([cx, cy, 0.0]))
    return CameraModel(640, 480, 607.69, 607.99, 326.55, 250.66, depth_scale, T)


def _number(data: dict, key: str, path: Path, positive: bool = True) -> float:
    if key not in data:
        raise InputError(f"{path}: missing field '{key}'")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{path}: field '{key}' must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise InputError(f"{path}: field '{key}' must be positive, got {value!r}")
    return float(value)


def camera_from_dict(data: dict, path: Path | str = "camera.json") -> CameraModel:
    """Validate a parsed camera.json; raises InputError naming the file and field."""
    path = Path(path)
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object")
    if data.get("version") != CAMERA_VERSION:
        raise InputError(f"{path}: field 'version' is {data.get('version')!r}, this reader knows {CAMERA_VERSION}")
    width, height = _number(data, "width", path), _number(data, "height", path)
    if width != int(width) or height != int(height):
        raise InputError(f"{path}: fields 'width' and 'height' must be whole numbers")
    fx, fy = _number(data, "fx", path), _number(data, "fy", path)
    cx, cy = _number(data, "cx", path, positive=False), _number(data, "cy", path, positive=False)
    depth_scale = _number(data, "depth_scale", path)
    if not 10.0 <= depth_scale <= 100000.0:
        raise InputError(f"{path}: field 'depth_scale' is {depth_scale} units per metre; expected 10..100000 "
                         "(1000 = millimetres, 4000 = L515 quarter-millimetres)")
    try:
        T = np.asarray(data["T_world_camera"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: field 'T_world_camera' must be a 4 x 4 list of numbers") from exc
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError(f"{path}: field 'T_world_camera' must be a 4 x 4 list of finite numbers, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or not np.allclose(T[3], [0, 0, 0, 1]) \
            or np.linalg.det(R) < 0:
        raise InputError(f"{path}: field 'T_world_camera' is not a rigid transform (rotation + translation)")
    return CameraModel(int(width), int(height), fx, fy, cx, cy, depth_scale, T)


def load_camera(path: Path | str) -> CameraModel:
    """Read camera.json; raises InputError naming the file and field on any problem."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: camera file not found")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from exc
    return camera_from_dict(data, path)


def save_camera(camera: CameraModel, path: Path | str) -> None:
    """Write camera.json (version 1)."""
    Path(path).write_text(json.dumps(camera.to_json_dict(), indent=2) + "\n")
