"""The base-station side of the twin: its cameras and the loop's hooks, read from the plant process.

Both cameras are `PoseSource`s (daemon/pose_source.py) stamped with the simulated time of the plant
tick they show: the daemon's clock in the twin is the plant's (a SteppedClock the plant advances,
twin/run.py), so a reading's age is simulated seconds and rendering takes none of them. `TwinRenderCamera` (the default) renders the simulated end caps and runs the robot's pose
estimator on the frame; `TwinCamera` is the plant's true SE(2) pose and ground face plus Gaussian
noise (sigma 3 mm and 0.3 deg by default, the published tracker's accuracy on rendered frames, as
the SIL truth camera).

`TwinHooks` fills the loop's RobotHooks: on_start remembers the true pose, on_done waits until the
physics has come to rest (the robot may still roll after the struts reach their last step), then
reports the true poses, faces and whether the robot's outline touched an obstacle.
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from tensegrity_base.clock import Clock
from tensegrity_base.daemon.pose_source import PoseReading
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import tables
from tensegrity_base.sil.contact import contact
from tensegrity_base.sil.plant import wrap_angle

from tensegrity_sim.twin.plant_process import SharedTruth


def resting_face(face: str | None) -> str | None:
    """`face` if it is one of the robot's resting faces (gaits tables), else None: three touching caps
    that are not a face triangle (e.g. both ends of one rod, "0,1,2") are a pose between faces, and
    the overhead tracker reports no face for it."""
    return face if face in tables.FACE_MAPPING else None



def wait_for_tick(shared: SharedTruth, not_before: float | None, stall_s: float, poll_s: float,
                  clock: Clock) -> dict | None:
    """The plant's newest snapshot taken at or after ``not_before`` (simulated time, the daemon's
    clock; default now), or None when the plant publishes no such tick within ``stall_s`` of it."""
    since = clock.now() if not_before is None else float(not_before)
    deadline = clock.now() + stall_s
    while True:
        snap = shared.snapshot()
        if snap["seq"] > 0 and snap["sim_t"] >= since - 1e-9:
            return snap
        if clock.now() > deadline:
            return None
        clock.sleep(poll_s)

class TwinCamera:
    """Truth + noise from the plant process (see module docstring)."""

    name = "twin-truth"

    def __init__(self, shared: SharedTruth, seed: int, clock: Clock, pos_sigma_m: float = 0.003,
                 ang_sigma_rad: float = math.radians(0.3), stall_s: float = 2.0, poll_s: float = 0.005):
        self.shared, self.rng, self.clock = shared, np.random.default_rng(seed), clock
        self.pos_sigma_m, self.ang_sigma_rad = pos_sigma_m, ang_sigma_rad
        self.stall_s, self.poll_s = stall_s, poll_s

    def read(self, not_before: float | None = None) -> PoseReading:
        snap = wait_for_tick(self.shared, not_before, self.stall_s, self.poll_s, self.clock)
        if snap is None:
            return PoseReading(self.clock.now(), False, None, reason=f"twin plant: no new tick for {self.stall_s:.1f} s")
        x, y, h = snap["pose"]
        ex, ey = self.rng.normal(0.0, self.pos_sigma_m, 2)
        eh = self.rng.normal(0.0, self.ang_sigma_rad)
        return PoseReading(snap["sim_t"], True, (x + float(ex), y + float(ey), wrap_angle(h + float(eh))),
                           resting_face(snap["face"]), 1.0, (x, y, h))


class TwinHooks:
    """on_start / on_done / on_aborted of the navigation loop for the twin (see module docstring).

    rest_speed_mps, rest_turn_rps: the robot is at rest when its pose moved less than this over
    `rest_window_s` of simulated time; settle_limit_s: give up waiting (simulated seconds).
    """

    # 0.6 s of stillness: in lockstep, planning and rendering take no simulated time, so the robot
    # rests only as long as this between primitives (the wall-paced twin gave it 0.5-0.7 s more).
    # With 0.2 s, short_flat.yaml failed 3 of 4 seeds (SENSOR_RANGE after repeated rolls from 1,2,5);
    # with 0.6 s seeds 0 and 2 reached the goal (24 Dec).
    def __init__(self, shared: SharedTruth, course: Any, clock: Clock, rest_window_s: float = 0.6,
                 rest_speed_mps: float = 0.01, rest_turn_rps: float = math.radians(3.0), settle_limit_s: float = 3.0):
        self.shared, self.course, self.clock = shared, course, clock
        self.rest_window_s, self.rest_speed_mps, self.rest_turn_rps = rest_window_s, rest_speed_mps, rest_turn_rps
        self.settle_limit_s = settle_limit_s
        self.before: dict[str, Any] | None = None
        self.settle_sim_s: list[float] = []

    def on_start(self, name: str) -> None:
        self.before = self.shared.snapshot()

    def on_aborted(self, name: str) -> None:
        self.before = None

    def wait_rest(self) -> dict[str, Any]:
        """The first snapshot at which the pose moved less than the rest thresholds over the window."""
        first = prev = self.shared.snapshot()
        while True:
            self.clock.sleep(self.rest_window_s / 4)
            snap = self.shared.snapshot()
            dt = snap["sim_t"] - prev["sim_t"]
            if dt >= self.rest_window_s:
                (x0, y0, h0), (x1, y1, h1) = prev["pose"], snap["pose"]
                if (math.hypot(x1 - x0, y1 - y0) <= self.rest_speed_mps * dt and
                        abs(wrap_angle(h1 - h0)) <= self.rest_turn_rps * dt):
                    break
                prev = snap
            if snap["sim_t"] - first["sim_t"] > self.settle_limit_s:
                break
        self.settle_sim_s.append(snap["sim_t"] - first["sim_t"])
        return snap

    def on_done(self, name: str) -> dict[str, Any]:
        after = self.wait_rest()
        face = after["face"]
        try:  # between faces: judged on the start face's outline (the outlines differ by a few cm)
            collided = bool(contact(self.course, after["pose"], resting_face(face) or "0,2,5"))
        except (KeyError, ValueError, InputError):
            collided = bool(contact(self.course, after["pose"], "0,2,5"))
        out: dict[str, Any] = {"collided": collided, "face_after": face, "truth_after": list(after["pose"]),
                               "settle_sim_s": self.settle_sim_s[-1]}
        if self.before is not None:
            out.update(face_before=self.before["face"], truth_before=list(self.before["pose"]))
        self.before = None
        return out


class TwinRenderCamera:
    """The simulated end caps rendered and measured by the robot's pose estimator.

    Each read() takes the plant's first tick at or after `not_before`, draws its six end caps (the
    physics' shape, not a resting template) with the nearest overhead camera of the SIL camera grid
    (sil/render_glue.py: renderer, obstacles, sensor noise), gives the estimator the strain sensors'
    tendon lengths (the simulated caps' tendon lengths in the estimator's geometry + 2 mm noise) and
    returns its estimate, stamped with the
    tick's simulated time. Drawing and estimating take 0.1-0.4 s of CPU and no simulated time: the
    plant waits for the daemon (with --realtime too, which only keeps it from running ahead of the
    wall clock).
    """

    name = "twin-render"

    def __init__(self, shared: SharedTruth, course: Any, seed: int, clock: Clock, stall_s: float = 2.0,
                 poll_s: float = 0.005):
        from tensegrity_base.render.renderer import render_frame
        from tensegrity_base.sil.render_glue import Drawn, RenderEstimate

        self.shared, self.stall_s, self.poll_s, self.clock = shared, stall_s, poll_s, clock
        self.glue = RenderEstimate(course, seed=seed)
        self._render_frame, self._drawn = render_frame, Drawn
        self.frames_estimated = 0

    def read(self, not_before: float | None = None) -> PoseReading:
        snap = wait_for_tick(self.shared, not_before, self.stall_s, self.poll_s, self.clock)
        if snap is None:
            return PoseReading(self.clock.now(), False, None, reason=f"twin plant: no new tick for {self.stall_s:.1f} s")
        return self.measure(snap)

    def measure(self, snap: dict) -> PoseReading:
        """Render the plant snapshot `snap` and estimate the pose on it (also the 30 Hz stream's
        frame, twin/stream_camera.py)."""
        g = self.glue
        t0 = time.monotonic()
        x, y, h = snap["pose"]
        k = int(np.argmin(np.hypot(g.centres[:, 0] - x, g.centres[:, 1] - y)))
        rgb, depth = self._render_frame(g.cameras[k], snap["caps_m"], g.obstacles, rng=g.rng)
        # The strain lengths are the physics' caps measured in the robot file's tendon-length convention
        # (the estimator's geometry applies it, tensegrity_base.tendon_length), + 2 mm noise, as the
        # SIL render camera does.
        strain_mm = g.geometry.tendon_lengths(snap["caps_m"]) * 1000.0 + g.rng.normal(0.0, 2.0, 9)
        drawn = self._drawn(k, rgb, depth, strain_mm, time.monotonic() - t0)
        m = g.estimate(drawn)
        self.frames_estimated += 1
        return PoseReading(snap["sim_t"], m.valid, m.pose, resting_face(m.face), m.confidence, (x, y, h),
                           m.estimate_s, sim_s=drawn.render_s, reason=m.reason)
