"""Camera sources behind one interface: RealSense (optional pyrealsense2), replay of a frames
folder, and the synthetic renderer (SIL).

A source has a `camera` (CameraModel), yields `Frame`s from `frames()` and is closed with
`close()` (sources are also context managers). Consumers (the pose command, the daemon) only see
this interface.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Protocol

import numpy as np

from tensegrity_base.camera.frames import Frame, FramesFolder
from tensegrity_base.camera.model import CameraModel
from tensegrity_base.errors import InputError


class CameraSource(Protocol):
    camera: CameraModel

    def frames(self) -> Iterator[Frame]: ...

    def close(self) -> None: ...


class _Closable:
    def close(self) -> None:
        """Release the device (nothing to release by default)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ReplaySource(_Closable):
    """Frames of a recorded folder, in index order."""

    def __init__(self, folder: Path | str, camera: CameraModel | Path | str | None = None):
        self.folder = FramesFolder(folder, camera)
        self.camera = self.folder.camera

    def frames(self) -> Iterator[Frame]:
        yield from self.folder


# scene_at(index) -> (end caps (6, 3) or None, strain lengths (9,) mm or None, timestamp s)
SceneFn = Callable[[int], tuple[np.ndarray | None, np.ndarray | None, float]]


class SyntheticSource(_Closable):
    """Rendered frames of a robot whose end caps `scene_at(index)` gives (the SIL camera)."""

    def __init__(self, camera: CameraModel, scene_at: SceneFn, count: int | None = None, noise=None,
                 rng: np.random.Generator | None = None, obstacles=(), scene=None):
        self.camera, self.scene_at, self.count = camera, scene_at, count
        self.noise, self.obstacles, self.scene = noise, tuple(obstacles), scene
        self.rng = np.random.default_rng(0) if rng is None else rng

    def render(self, index: int) -> Frame:
        """Render frame `index`."""
        from tensegrity_base.render.renderer import render_frame

        caps, strain, stamp = self.scene_at(index)
        rgb, depth = render_frame(self.camera, caps, self.obstacles, self.noise, self.rng, self.scene)
        return Frame(index, float(stamp), rgb, depth, None if strain is None else np.asarray(strain, float),
                     None if caps is None else np.asarray(caps, float))

    def frames(self) -> Iterator[Frame]:
        index = 0
        while self.count is None or index < self.count:
            yield self.render(index)
            index += 1


class RealSenseSource(_Closable):
    """A RealSense camera through pyrealsense2 (optional extra `realsense`), depth aligned to colour.

    Intrinsics and the depth scale come from the device; the extrinsic T_world_camera comes from
    a calibrated camera.json (`tensegrity-base calibrate-camera`).
    """

    def __init__(self, T_world_camera: np.ndarray, width: int = 640, height: int = 480, fps: int = 30):
        try:
            import pyrealsense2 as rs  # optional dependency, imported only when a camera is used
        except ImportError as exc:
            raise InputError("the RealSense source needs pyrealsense2: pip install 'tensegrity-base[realsense]'") from exc
        self._rs = rs
        self.pipeline = rs.pipeline()
        cfg = rs.config()
        cfg.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        cfg.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        profile = self.pipeline.start(cfg)
        self.align = rs.align(rs.stream.color)
        depth_units_m = profile.get_device().first_depth_sensor().get_depth_scale()
        intr = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self.camera = CameraModel(intr.width, intr.height, intr.fx, intr.fy, intr.ppx, intr.ppy,
                                  1.0 / depth_units_m, np.asarray(T_world_camera, dtype=float))
        self._t0 = time.monotonic()

    def frames(self) -> Iterator[Frame]:
        index = 0
        while True:
            fs = self.align.process(self.pipeline.wait_for_frames())
            colour, depth = fs.get_color_frame(), fs.get_depth_frame()
            if not colour or not depth:
                continue
            yield Frame(index, fs.get_timestamp() / 1000.0, np.asanyarray(colour.get_data()).copy(),
                        np.asanyarray(depth.get_data()).copy())
            index += 1

    def close(self) -> None:
        self.pipeline.stop()


def open_source(kind: str, camera_file: Path | str | None = None, frames_dir: Path | str | None = None,
                **synthetic) -> CameraSource:
    """Open a source by name: 'replay' (frames_dir, camera_file optional), 'realsense'
    (camera_file gives T_world_camera), or 'sim' (camera_file plus SyntheticSource keywords)."""
    from tensegrity_base.camera.model import load_camera

    if kind == "replay":
        if frames_dir is None:
            raise InputError("replay camera: a frames folder is needed")
        return ReplaySource(frames_dir, camera_file)
    if kind == "realsense":
        if camera_file is None:
            raise InputError("realsense camera: a calibrated camera.json is needed for T_world_camera")
        return RealSenseSource(load_camera(camera_file).T_world_camera)
    if kind == "sim":
        if camera_file is None:
            raise InputError("sim camera: a camera.json is needed")
        return SyntheticSource(load_camera(camera_file), **synthetic)
    raise InputError(f"camera kind {kind!r} is not one of replay, realsense, sim")
