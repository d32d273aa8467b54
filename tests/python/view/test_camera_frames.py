"""Camera frames into the run log (run.mcap, the live view): the robot's threaded camera hands
each estimated frame to the FrameTap, which keeps at most --frame-hz of them as JPEG with the
detected end caps at the right pixels."""
import time

import cv2
import numpy as np
from tensegrity_base.camera.model import default_overhead_camera
from tensegrity_base.camera.sources import SyntheticSource
from tensegrity_base.daemon.camera_pose import CameraPoseSource
from tensegrity_base.pose.estimator import PoseEstimator
from tensegrity_base.render.resting import endcaps_at_pose
from tensegrity_base.view.frames import attach_frames

CAMERA = default_overhead_camera((1.0, 0.6), 2.4)
CAPS = endcaps_at_pose(0.9, 0.5, 0.4, (0, 2, 5))


class FakeLog:
    def __init__(self):
        self.frames = []

    def frame(self, t, jpeg, meta):
        self.frames.append((t, jpeg, meta))


def test_robot_camera_frames_are_kept_at_the_chosen_rate_with_the_caps_where_they_are():
    source = SyntheticSource(CAMERA, lambda i: (CAPS, None, time.monotonic()), rng=np.random.default_rng(1))
    log = FakeLog()
    cam = CameraPoseSource(source, PoseEstimator(CAMERA), name="synthetic", max_rate_hz=20.0)
    tap = attach_frames(cam, log, max_hz=4.0)
    with cam:
        deadline = time.monotonic() + 30
        while len(log.frames) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        estimated = cam.frames_estimated
    assert tap is not None and len(log.frames) >= 3 and len(log.frames) <= estimated
    ts = [t for t, _, _ in log.frames]
    assert all(b - a >= 0.25 - 1e-9 for a, b in zip(ts, ts[1:], strict=False))  # never more than 4 a second
    t, jpeg, meta = log.frames[-1]
    img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (CAMERA.height, CAMERA.width, 3) and meta["valid"]
    want = CAMERA.project(CAPS)[0]
    got = np.array(meta["caps_px"])
    assert got.shape == (6, 2)
    # the detected caps (in the estimator's labelling) are the true caps' pixels, to a few pixels
    assert max(np.min(np.hypot(*(want - g).T)) for g in got) < 4.0
