"""Open the pose source of `tensegrity-base run --robot udp`: a RealSense or a replayed frames
folder, with the pose estimator, as a started CameraPoseSource.

Everything a user can get wrong is checked here, before any strut is contacted, and reported as
an InputError naming the option and file: a missing or invalid camera.json, frames folder or
tracker config, pyrealsense2 not installed (camera.sources' message), a camera that delivers no
frame at all.
"""
from __future__ import annotations

from pathlib import Path

from tensegrity_base.daemon.camera_pose import CameraFailed, CameraPoseSource
from tensegrity_base.errors import InputError

FIRST_FRAME_TIMEOUT_S = 10.0


def open_robot_camera(kind: str, camera_config: str | Path | None = None, frames: str | Path | None = None,
                      tracker_config: str | Path | None = None, max_rate_hz: float = 30.0,
                      first_frame_timeout_s: float = FIRST_FRAME_TIMEOUT_S) -> CameraPoseSource:
    """A started CameraPoseSource for `kind` "realsense" (camera_config required: its T_world_camera;
    intrinsics and depth scale come from the device) or "replay" (frames folder; camera_config
    defaults to FRAMES/camera.json; frames play at the pace they were recorded).

    Waits for the first frame (at most `first_frame_timeout_s`) so a dead camera is reported
    before the run starts. Raises InputError."""
    from tensegrity_base.camera.sources import open_source
    from tensegrity_base.pose.config import load_tracker_config
    from tensegrity_base.pose.estimator import PoseEstimator

    tracker = load_tracker_config(tracker_config)
    if kind == "realsense":
        if camera_config is None:
            raise InputError("--camera realsense needs --camera-config CAMERA.json (the calibrated camera "
                             "position, from `tensegrity-base calibrate-camera`)")
        if frames is not None:
            raise InputError("--frames is for --camera replay; a RealSense delivers its own frames")
        source = open_source("realsense", camera_file=camera_config)
        name, pace = "realsense camera", "live"
    elif kind == "replay":
        if frames is None:
            raise InputError("--camera replay needs --frames DIR (a frames folder: color/, depth/, camera.json)")
        source = open_source("replay", camera_file=camera_config, frames_dir=frames)
        name, pace = f"replay of {frames}", "stamps"
    else:
        raise InputError(f"--camera {kind}: the robot's pose source is realsense or replay")
    pose = CameraPoseSource(source, PoseEstimator(source.camera, tracker), name=name, pace=pace,
                            max_rate_hz=max_rate_hz)
    try:
        first = pose.wait_first(first_frame_timeout_s)
    except CameraFailed as exc:
        pose.close()
        if isinstance(pose.cause, InputError):  # a damaged first frame: the file's own message
            raise InputError(str(pose.cause)) from None
        raise InputError(str(exc)) from None
    if first is None:
        pose.close()
        raise InputError(f"{name}: no frame within {first_frame_timeout_s:.0f} s")
    return pose
