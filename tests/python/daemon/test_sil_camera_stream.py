"""The rendered SIL camera as a stream (sil.camera.RenderCamera) and the plant's prepared outcomes.

What a user would notice: the loop never gets a frame of the robot where it was before a primitive
ended; a scene drawn ahead of time costs the loop no drawing wait; a scene not drawn yet makes the
loop wait, and that wait is reported as the simulator's (`sim_s`), not the camera's; an aborted
primitive leaves the robot where it was. The renderer is replaced by a stand-in with a known
drawing time so the tests look at the stream's logic, not at pixels (test_sil_end_to_end.py runs
the real renderer and estimator).
"""
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from tensegrity_base.gaits import next_face_after
from tensegrity_base.planner.library import load_library
from tensegrity_base.sil.camera import RenderCamera
from tensegrity_base.sil.noise import noise_model
from tensegrity_base.sil.plant import PrimitivePlant
from tensegrity_base.sil.render_glue import Measurement

REF = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "reference"


class StandInGlue:
    """draw() takes `draw_s` and remembers the scene; estimate() measures it exactly."""

    def __init__(self, draw_s: float = 0.0):
        self.draw_s, self.drawn = draw_s, []

    def draw(self, x, y, heading, face):
        time.sleep(self.draw_s)
        self.drawn.append(((x, y, heading), face))
        return SimpleNamespace(camera=0, pose=(x, y, heading), face=face, render_s=self.draw_s)

    def estimate(self, d):
        return Measurement(True, d.pose, d.face, 1.0, "", 0, d.render_s, 0.0)


def plant(seed=0, noise="flat"):
    lib = load_library(REF / "primitive_tables.json")
    return PrimitivePlant((0.5, 0.5, 0.0), "0,2,5", {p.name: tuple(p.mean) for p in lib.primitives},
                          noise_model(noise), np.random.default_rng(seed), next_face_after)


def wait_drawn(glue, n, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while len(glue.drawn) < n and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(glue.drawn) >= n, "the drawing thread never drew the scene"


@pytest.fixture
def stream():
    cams = []

    def make(p, glue, fps=30.0):
        cam = RenderCamera(p, None, glue=glue, fps=fps, stall_s=10.0).start()
        cams.append(cam)
        return cam
    yield make
    for c in cams:
        c.close()


def test_frames_stream_with_capture_times_and_a_still_scene_is_drawn_once(stream):
    p, glue = plant(), StandInGlue()
    cam = stream(p, glue)
    r = cam.read(not_before=time.monotonic())
    times = [r.t]
    for _ in range(5):
        r = cam.read(not_before=r.t + 1e-6)  # the next frame
        times.append(r.t)
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
    assert r.valid and r.pose == p.pose
    assert len(glue.drawn) == 1 and cam.estimates == 1 and cam.frames >= 6  # robot at rest: one image


def test_after_a_primitive_no_frame_shows_the_robot_where_it_was(stream):
    p, glue = plant(seed=2), StandInGlue(draw_s=0.05)
    cam = stream(p, glue)
    before = cam.read(not_before=time.monotonic()).pose
    step = p.prepare("roll_120_120")
    cam.prerender(step.after, step.face_after)  # while the struts work
    wait_drawn(glue, 2)
    assert cam.read(not_before=time.monotonic()).pose == before  # not applied yet: still the old scene
    p.apply("roll_120_120")
    t_rest = time.monotonic()
    r = cam.read(not_before=t_rest)
    assert r.t >= t_rest
    assert r.pose == step.after and r.truth == step.after and r.face == step.face_after
    assert r.sim_s == 0.0  # drawn ahead: the loop waited for no drawing
    assert len(glue.drawn) == 2


def test_a_scene_not_drawn_ahead_makes_the_loop_wait_and_says_it_was_the_simulator(stream):
    p, glue = plant(seed=3), StandInGlue(draw_s=0.3)
    cam = stream(p, glue)
    cam.read(not_before=time.monotonic())
    p.apply("ccw")  # no prepare / prerender
    t_rest = time.monotonic()
    r = cam.read(not_before=t_rest)
    assert r.pose == p.pose
    assert r.sim_s >= 0.25  # the 0.3 s drawing, counted as the simulator's


def test_a_prepared_outcome_happens_on_apply_and_an_aborted_one_never():
    a, b = plant(seed=7), plant(seed=7)
    start = a.pose
    prepared = a.prepare("roll_100_140")
    assert a.pose == start and a.version == 0  # drawn, not moved
    a.discard()
    assert a.pose == start
    step = a.prepare("roll_100_140")
    done = a.apply("roll_100_140")
    assert done == step and a.pose == step.after and a.version == 1
    assert prepared.after != step.after  # each primitive gets its own noise draw
    # the same draws as a plant that never prepared: prepare only moves the draw earlier
    b.apply("roll_100_140")
    assert b.pose == prepared.after


class FailsFirstGlue(StandInGlue):
    """The estimator fails on the first image of every scene (an unlucky frame), not on later ones."""

    def estimate(self, d):
        if sum(1 for scene in self.drawn if scene == (d.pose, d.face)) == 1:
            return Measurement(False, None, None, 0.0, "caps disagree with the strain lengths", 0, d.render_s, 0.0)
        return super().estimate(d)


def test_an_unlucky_frame_is_followed_by_a_new_one_not_the_same_failure(stream):
    p, glue = plant(), FailsFirstGlue()
    cam = stream(p, glue)
    r = cam.read(not_before=time.monotonic())
    for _ in range(20):
        if r.valid:
            break
        r = cam.read(not_before=r.t + 1e-6)
    assert r.pose == p.pose
    assert len(glue.drawn) == 2  # the failed image was drawn again, with new noise
