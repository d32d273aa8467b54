"""The --realtime twin's camera stream (twin/stream_camera.py), on a stepped clock advanced as the
wall-paced plant would: frames are taken every 1/30 s of the daemon's clock, of the plant as it is
then, stamped with their capture time; read(not_before) gives the first frame captured after it;
frames the drawing cannot keep up with are dropped; a dead drawing thread is an error, not a hang."""
from __future__ import annotations

import threading
import time

import pytest
from tensegrity_base.clock import SteppedClock
from tensegrity_base.daemon.pose_source import PoseReading
from tensegrity_sim.twin.stream_camera import TwinStreamCamera


class Plant:
    """The plant's shared snapshot: pose x grows 1 m per simulated second."""

    def __init__(self, clock):
        self.clock = clock

    def snapshot(self):
        t = self.clock.now()
        return {"seq": 1 + int(t * 200), "sim_t": t, "pose": (t, 0.0, 0.0), "face": "0,2,5"}


class Drawing:
    """Stands in for TwinRenderCamera.measure: costs `cost_s` of simulated time (the plant runs on)."""

    def __init__(self, clock, cost_s=0.0, fail=False):
        self.clock, self.cost_s, self.fail = clock, cost_s, fail

    def measure(self, snap):
        if self.fail:
            raise ValueError("renderer broke")
        if self.cost_s:
            self.clock.sleep(self.cost_s)
        return PoseReading(snap["sim_t"], True, snap["pose"], snap["face"], 1.0, snap["pose"])


def paced(clock, stop, dt=0.005):
    """The wall-paced plant: the clock moves dt every dt of wall time."""
    while not stop.is_set():
        clock.advance(dt)
        time.sleep(dt)


def stream(cost_s=0.0, fail=False):
    clock = SteppedClock()
    cam = TwinStreamCamera(Plant(clock), None, 0, clock, stall_s=1.0, drawing=Drawing(clock, cost_s, fail))
    stop = threading.Event()
    threading.Thread(target=paced, args=(clock, stop), daemon=True).start()
    return clock, cam, stop


def test_frames_every_thirtieth_of_a_second_stamped_at_capture():
    clock, cam, stop = stream()
    try:
        r = cam.read(not_before=0.2)
        assert r.valid and r.t >= 0.2 and r.pose[0] == pytest.approx(r.t)  # the plant as it was at capture
        t_end = clock.now() + 0.5
        while clock.now() < t_end:
            time.sleep(0.01)
        # frames at t = 0, 1/30, 2/30, ...: at most 30 t + 1 by t (the first is at t = 0), + 1 for one
        # captured between the two reads below
        now, frames = clock.now(), cam.frames
        assert 20 * now <= frames <= 30 * now + 2, (frames, now)
    finally:
        cam.close()
        stop.set()


def test_a_slow_drawing_drops_frames_and_the_readings_age_shows_it():
    clock, cam, stop = stream(cost_s=0.1)
    try:
        r = cam.read(not_before=0.3)
        assert r.valid and clock.now() - r.t >= 0.09  # drawn 0.1 s after its capture
        assert cam.dropped > 0 and cam.frames <= clock.now() / 0.1 + 1
    finally:
        cam.close()
        stop.set()


def test_a_broken_drawing_is_raised_in_the_daemon():
    clock, cam, stop = stream(fail=True)
    try:
        with pytest.raises(RuntimeError, match="twin camera failed.*renderer broke"):
            cam.read(not_before=0.1)
    finally:
        cam.close()
        stop.set()
