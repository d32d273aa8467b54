"""The SIL camera: the plant's pose as the overhead camera would report it.

Two kinds (the `--sil-camera` option):
  render  a camera stream (`RenderCamera`): a camera thread takes a frame every 1/fps s (30 fps),
          stamped with its capture time, of the plant as it is at that moment; the synthetic
          renderer of the pose issue draws it (render.resting.endcaps_at_pose +
          render.renderer.render_frame) and the pose estimator measures it, so the loop sees real
          estimator error and latency. `read(not_before)` gives the first reading of a frame
          captured at or after `not_before`, as the real cameras' threaded PoseSource does.
          Drawing (about 0.1-0.4 s of CPU here) is the simulator's cost, not the camera's: a
          drawing thread draws each new scene once, ahead of time when it can (`prerender`: the
          plant's prepared outcome of the primitive now running, drawn while the struts work),
          and a frame of a scene not drawn yet waits for it (that wait is the reading's `sim_s`).
          Frames of an unchanged scene reuse its valid estimate (same image, same estimate: no CPU
          spent on a robot at rest); after an invalid estimate the next frame is drawn anew (new
          sensor noise and lighting), as a real camera's next frame would be.
  truth   the plant's pose plus Gaussian noise (default sigma 3 mm and 0.3 deg, the published
          tracker's accuracy on rendered frames, data/reference/README.md), and the plant's face,
          taken when read() is called.
"""
from __future__ import annotations

import math
import queue
import threading
import time
from collections import OrderedDict
from dataclasses import replace
from typing import Any

import numpy as np
from tensegrity_base.clock import REAL_CLOCK
from tensegrity_base.daemon.pose_source import PoseReading, wait_for_reading
from tensegrity_base.sil.plant import PrimitivePlant, wrap_angle


class TruthCamera:
    """Plant pose + noise (see module docstring)."""

    def __init__(self, plant: PrimitivePlant, rng: np.random.Generator, pos_sigma_m: float = 0.003,
                 ang_sigma_rad: float = math.radians(0.3), invalid_fraction: float = 0.0, clock: Any = None):
        self.plant, self.rng = plant, rng
        self.clock = clock or REAL_CLOCK  # the run's: a reading's time and age are in its seconds
        self.pos_sigma_m, self.ang_sigma_rad = pos_sigma_m, ang_sigma_rad
        self.invalid_fraction = invalid_fraction

    def read(self, not_before: float | None = None) -> PoseReading:
        """A reading taken now (so captured after `not_before`, which only the streaming camera needs)."""
        t = self.clock.now()
        t_wall = time.monotonic()
        x, y, h = self.plant.pose
        face = self.plant.face
        if self.invalid_fraction > 0 and self.rng.random() < self.invalid_fraction:
            return PoseReading(t, False, None, None, 0.0, (x, y, h))
        ex, ey = self.rng.normal(0.0, self.pos_sigma_m, 2)
        eh = self.rng.normal(0.0, self.ang_sigma_rad)
        return PoseReading(t, True, (x + float(ex), y + float(ey), wrap_angle(h + float(eh))), face, 1.0, (x, y, h),
                           time.monotonic() - t_wall)


class RenderCamera:
    """The rendered SIL camera as a stream of frames (see module docstring).

    plant: the PrimitivePlant it films. fps: frame rate. stall_s: a read() that waits this long
    for a frame returns an invalid reading. glue: a render_glue.RenderEstimate (made from `course`
    and `seed` when None). on_frame: None, or a callable(t_capture, rgb, measurement) given every
    newly drawn and estimated frame (view.frames.FrameTap saves them, subsampled, for the run log).
    """

    def __init__(self, plant: PrimitivePlant, course: Any, camera_model: Any | None = None, seed: int = 0,
                 fps: float = 30.0, stall_s: float = 2.0, glue: Any = None):
        from tensegrity_base.sil import render_glue

        if fps <= 0 or stall_s <= 0:
            raise ValueError("RenderCamera: fps and stall_s must be > 0")
        self.plant = plant
        self._glue = glue or render_glue.RenderEstimate(course, camera_model, seed)
        self.period_s = 1.0 / fps
        self.stall_s = stall_s
        self.frames = 0  # frames delivered
        self.estimates = 0  # frames the estimator ran on (a new scene)
        self._cond = threading.Condition()
        self._drawn: OrderedDict[tuple, Any] = OrderedDict()  # scene -> Drawn (a few, newest last)
        self._wanted: queue.Queue[tuple | None] = queue.Queue()
        self._queued: set[tuple] = set()
        self._latest: PoseReading | None = None
        self._scene: tuple | None = None  # scene of the last estimate
        self._failure: BaseException | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.on_frame: Any = None

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> RenderCamera:
        """Start the drawing and the camera threads (idempotent)."""
        if not self._threads:
            self._threads = [threading.Thread(target=self._draw_loop, name="sil-camera-draw", daemon=True),
                             threading.Thread(target=self._camera_loop, name="sil-camera", daemon=True)]
            for t in self._threads:
                t.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._wanted.put(None)
        with self._cond:
            self._cond.notify_all()
        for t in self._threads:
            t.join(timeout=5.0)

    # ------------------------------------------------------------------ the loop's side
    def prerender(self, pose: tuple[float, float, float], face: str) -> None:
        """Draw the scene with the robot at `pose` on `face` ahead of time (the plant's prepared
        outcome of the primitive now running); frames show it only once the plant gets there."""
        self._want((tuple(pose), face))

    def read(self, not_before: float | None = None) -> PoseReading:
        """The first reading of a frame captured at or after `not_before` (default now); an
        invalid reading after `stall_s` without one."""
        self.start()
        return wait_for_reading(self._cond, lambda: self._latest, self._failed, self._stop.is_set, not_before,
                                self.stall_s, "SIL camera")

    def _failed(self) -> BaseException | None:
        """The error `read()` raises once the drawing or estimating thread has died."""
        if self._failure is None:
            return None
        exc = RuntimeError(f"SIL camera failed: {self._failure!r}")
        exc.__cause__ = self._failure
        return exc

    # ------------------------------------------------------------------ threads
    def _want(self, scene: tuple) -> None:
        with self._cond:
            if scene in self._drawn or scene in self._queued:
                return
            self._queued.add(scene)
        self._wanted.put(scene)

    def _draw_loop(self) -> None:
        while not self._stop.is_set():
            scene = self._wanted.get()
            if scene is None:
                return
            try:
                drawn = self._glue.draw(*scene[0], scene[1])
            except Exception as exc:  # noqa: BLE001 - reaches the loop through read()
                with self._cond:
                    self._failure = exc
                    self._cond.notify_all()
                return
            with self._cond:
                self._drawn[scene] = drawn
                self._queued.discard(scene)
                while len(self._drawn) > 4:
                    self._drawn.popitem(last=False)
                self._cond.notify_all()

    def _frame_of(self, scene: tuple) -> tuple[Any, float]:
        """The drawn frame of `scene` (waiting for the drawing thread) and the seconds waited."""
        with self._cond:
            if scene in self._drawn:
                return self._drawn[scene], 0.0  # drawn ahead: no wait
        t0 = time.monotonic()
        self._want(scene)
        with self._cond:
            while scene not in self._drawn and self._failure is None and not self._stop.is_set():
                self._cond.wait(timeout=0.1)
            return self._drawn.get(scene), time.monotonic() - t0

    def _camera_loop(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            if self._stop.wait(max(0.0, next_t - time.monotonic())):
                return
            next_t += self.period_s
            t_capture = time.monotonic()  # the frame shows the plant as read right after this
            _, pose, face = self.plant.snapshot()
            scene = (pose, face)
            if scene != self._scene or self._latest is None or not self._latest.valid:
                if scene == self._scene:  # the estimator failed on this image: the next frame is a new one
                    with self._cond:
                        self._drawn.pop(scene, None)
                drawn, waited = self._frame_of(scene)
                if drawn is None:
                    return  # stopping, or the drawing thread failed (read() says so)
                t0 = time.monotonic()
                m = self._glue.estimate(drawn)
                reading = PoseReading(t_capture, m.valid, m.pose, m.face, m.confidence, pose,
                                      time.monotonic() - t0, sim_s=waited, reason=m.reason)
                self._scene = scene
                self.estimates += 1
                if self.on_frame is not None:
                    self.on_frame(t_capture, drawn.rgb, m)
            else:  # the same scene: the same image, so the same estimate, captured again
                reading = replace(self._latest, t=t_capture, compute_s=0.0, sim_s=0.0)
            with self._cond:
                self._latest = reading
                self.frames += 1
                self._cond.notify_all()
            if next_t < time.monotonic():  # busy: frames were skipped, as a camera drops them
                next_t = time.monotonic() + self.period_s
