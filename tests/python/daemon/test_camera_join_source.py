"""CameraPoseSource and FrameClock: the threaded camera + estimator behind `run --robot udp`.

What the loop relies on: a read returns an estimate from a frame captured after the moment asked
for; capture times are on time.monotonic() whatever clock the camera stamps frames with; a dead
camera or a failing estimator raises CameraFailed naming the camera, the frame and the cause; a
stalled camera gives invalid readings that say so; a replay plays at its recorded pace.
"""
import threading
import time

import numpy as np
import pytest
from tensegrity_base.camera.clock import FrameClock
from tensegrity_base.camera.frames import Frame
from tensegrity_base.camera.model import default_overhead_camera
from tensegrity_base.camera.sources import SyntheticSource
from tensegrity_base.daemon.camera_pose import CameraFailed, CameraPoseSource
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.render.renderer import render_frame
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.sil.plant import wrap_angle

CAMERA = default_overhead_camera((1.0, 0.6), 2.4)
POSE = (0.9, 0.5, 0.4)
CAPS = endcaps_at_pose(*POSE, (0, 2, 5))


def _frame(index: int, stamp: float, strain=None) -> Frame:
    rgb, depth = render_frame(CAMERA, CAPS, (), None, np.random.default_rng(index))
    return Frame(index, stamp, rgb, depth, strain, CAPS)


def test_frame_clock_maps_wall_monotonic_and_device_stamps_to_monotonic():
    wall = FrameClock()
    now = time.monotonic()
    # A wall-clock stamp of 50 ms before `now`, made from `now` itself: reading time.time() after
    # `now` instead would put however long this process was descheduled in between into the
    # expected value (a busy machine stalls it for tens of ms).
    stamp = now + (time.time() - time.monotonic()) - 0.05
    assert abs(wall.to_monotonic(stamp, now) - (now - 0.05)) < 0.005
    assert wall.kind == "wall"
    mono = FrameClock()
    assert mono.to_monotonic(now - 0.1, now) == pytest.approx(now - 0.1)
    assert mono.kind == "monotonic"
    dev = FrameClock()  # a device clock starting at 0: offset = least delay seen
    assert dev.to_monotonic(0.0, 100.05) == pytest.approx(100.05)
    assert dev.to_monotonic(0.1, 100.12) == pytest.approx(100.12)  # 30 ms less delay: the new offset
    assert dev.to_monotonic(0.2, 100.29) == pytest.approx(100.22)  # a late frame keeps its own time
    assert dev.kind == "device"
    assert dev.to_monotonic(float("nan"), 101.0) == 101.0
    with pytest.raises(ValueError, match="kind"):
        FrameClock("gps")


def test_a_read_returns_an_estimate_from_a_frame_captured_after_it_was_asked_for():
    source = SyntheticSource(CAMERA, lambda i: (CAPS, None, time.monotonic()), rng=np.random.default_rng(1))
    with CameraPoseSource(source, PoseEstimator(CAMERA), name="synthetic", max_rate_hz=10.0) as cam:
        for _ in range(3):
            asked = time.monotonic()
            r = cam.read()
            assert r.t >= asked and r.t <= time.monotonic()
            assert r.valid and r.compute_s > 0
            assert np.hypot(r.pose[0] - POSE[0], r.pose[1] - POSE[1]) < 0.01
            assert abs(wrap_angle(r.pose[2] - POSE[2])) < np.radians(2.0)
            assert np.hypot(r.truth[0] - POSE[0], r.truth[1] - POSE[1]) < 1e-6  # the frame's recorded truth
        later = time.monotonic() + 0.3
        assert cam.read(not_before=later).t >= later


def test_a_dead_camera_raises_camera_failed_naming_it_and_the_cause():
    def frames():
        yield _frame(0, time.monotonic())
        raise OSError("USB device unplugged")

    class Dying:
        camera = CAMERA

        def frames(self):
            return frames()

    with CameraPoseSource(Dying(), PoseEstimator(CAMERA), name="realsense camera") as cam:
        assert cam.wait_first(10.0) is not None
        with pytest.raises(CameraFailed, match="realsense camera.*USB device unplugged"):
            for _ in range(50):
                cam.read()


def test_an_estimator_exception_raises_camera_failed_naming_the_frame():
    class BadStrain:  # the estimator refuses strain lengths that are not nine
        camera = CAMERA

        def frames(self):
            yield _frame(7, time.monotonic(), strain=np.full(8, 200.0))

    with CameraPoseSource(BadStrain(), PoseEstimator(CAMERA), name="camera") as cam:
        with pytest.raises(CameraFailed, match="pose estimator failed on frame 7.*9 tendon lengths"):
            cam.read(not_before=0.0)


def test_a_stalled_camera_gives_invalid_readings_that_say_so():
    release = threading.Event()

    class Stalling:
        camera = CAMERA

        def frames(self):
            yield _frame(0, time.monotonic())
            release.wait(30)

    cam = CameraPoseSource(Stalling(), PoseEstimator(CAMERA), name="camera", stall_s=0.3).start()
    try:
        assert cam.wait_first(10.0).valid
        r = cam.read()
        assert not r.valid and "no new frame for 0.3 s" in r.reason
    finally:
        release.set()
        cam.close()


def test_a_replay_plays_at_the_pace_it_was_recorded():
    frames = [_frame(i, 10.0 + 0.5 * i) for i in range(3)]

    class Replay:
        camera = CAMERA

        def frames(self):
            yield from frames

    with CameraPoseSource(Replay(), PoseEstimator(CAMERA), name="replay", pace="stamps") as cam:
        times = []
        while len(times) < 2 or times[-1] - times[0] < 0.99:
            r = cam.read(not_before=times[-1] + 1e-6 if times else 0.0)
            assert r.t <= time.monotonic()  # not handed out before its time
            times.append(r.t)
        steps = np.diff(times) / 0.5  # whole recorded periods apart (a slow reader may skip a frame)
        assert np.all(steps > 0.5) and np.allclose(steps, np.round(steps), atol=1e-6)
        with pytest.raises(CameraFailed, match="recording ended"):
            cam.read()
