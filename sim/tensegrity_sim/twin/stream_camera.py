"""The twin's rendered camera as a 30 Hz stream, for `tensegrity-sim twin --realtime`.

With --realtime the plant paces simulated time to the wall clock, so the camera behaves as the
robot's does: a camera thread takes a frame every 1/fps s of simulated time (the daemon's clock),
of the plant as it is at that moment, renders the simulated end caps and runs the pose estimator
on it (twin.robot.TwinRenderCamera.measure); a reading is stamped with its capture time, so its age
at use includes the drawing and estimating, as a real camera's latency would. A frame the thread
cannot keep up with is dropped, as a camera drops frames (drawing costs 0.1-0.4 s of CPU here, so
on 2 cores the stream delivers fewer than 30 estimates a second). `read(not_before)` gives the first
reading of a frame captured at or after `not_before`. Stepped mode keeps TwinRenderCamera, which
renders on demand (a fresh frame for each read, so at least one after every primitive) and takes
no simulated time.
"""
from __future__ import annotations

import threading
from typing import Any

from tensegrity_base.clock import Clock
from tensegrity_base.daemon.pose_source import PoseReading

from tensegrity_sim.twin.plant_process import SharedTruth
from tensegrity_sim.twin.robot import TwinRenderCamera


class TwinStreamCamera:
    """A 30 fps stream of rendered, estimated frames of the plant (module docstring)."""

    name = "twin-render-stream"

    def __init__(self, shared: SharedTruth, course: Any, seed: int, clock: Clock, fps: float = 30.0,
                 stall_s: float = 2.0, poll_s: float = 0.005, drawing: Any = None):
        if fps <= 0:
            raise ValueError("TwinStreamCamera: fps must be > 0")
        self.shared, self.clock, self.period_s = shared, clock, 1.0 / fps
        self.stall_s, self.poll_s = stall_s, poll_s
        # drawing: what renders and estimates one snapshot (tests stand in for the renderer)
        self._render = drawing or TwinRenderCamera(shared, course, seed, clock)
        self._lock = threading.Lock()
        self._latest: PoseReading | None = None
        self._failure: BaseException | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames = 0  # frames estimated
        self.dropped = 0  # frame times skipped because the last frame was still being drawn

    @property
    def frames_estimated(self) -> int:
        return self.frames

    def start(self) -> TwinStreamCamera:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="twin-camera", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        next_t = self.clock.now()
        try:
            while not self._stop.is_set():
                wait = next_t - self.clock.now()
                if wait > 0:
                    self.clock.sleep(wait)  # this thread is not one the plant waits for
                snap = self.shared.snapshot()
                if snap["seq"] == 0:
                    next_t = self.clock.now() + self.period_s
                    continue
                reading = self._render.measure(snap)
                with self._lock:
                    self._latest = reading
                    self.frames += 1
                next_t += self.period_s
                if next_t < self.clock.now():  # busy: the frames due meanwhile are dropped, the next
                    late = int((self.clock.now() - next_t) / self.period_s) + 1  # is the next frame slot
                    self.dropped += late
                    next_t += late * self.period_s
        except BaseException as exc:  # noqa: BLE001 - read() raises it in the daemon
            self._failure = exc

    def read(self, not_before: float | None = None) -> PoseReading:
        """The first reading of a frame captured at or after `not_before` (default now); invalid
        after `stall_s` of simulated time without one."""
        self.start()
        since = self.clock.now() if not_before is None else float(not_before)
        deadline = self.clock.now() + self.stall_s
        while True:
            if self._failure is not None:
                raise RuntimeError(f"twin camera failed: {self._failure!r}") from self._failure
            with self._lock:
                r = self._latest
            if r is not None and r.t >= since - 1e-9:
                return r
            if self.clock.now() > deadline:
                return PoseReading(self.clock.now(), False, None,
                                   reason=f"twin camera: no frame for {self.stall_s:.1f} s")
            self.clock.sleep(self.poll_s)
