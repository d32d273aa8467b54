"""A PoseSource for real cameras: capture + pose estimation on a background thread.

`CameraPoseSource(source, estimator)` takes frames from a camera source (camera.sources: RealSense,
replay, synthetic), maps each frame's timestamp to time.monotonic() (camera.clock), estimates the
pose (pose.estimator) and keeps the newest `PoseReading`. `read()` blocks until an estimate from a
frame captured at or after the moment it was called (or `not_before`) is there, so after a
primitive ends the loop gets the first pose of the robot at rest, never one from before.

Strain lengths: a frame's own (a recorded folder's strain/ files, the SIL renderer's) win; else
`strain()` (daemon.telemetry_strain.TelemetryStrain, the struts' telemetry) when attached.

Failures: an exception in the camera or the estimator (or a replay running out of frames) stops
the thread, and the next `read()` raises `CameraFailed` naming the camera, the frame and the
cause; the daemon's session turns that into ESTOP and a logged reason. A camera that delivers no
frame for `stall_s` gives invalid readings ("no frame for ... s"), so the loop's
invalid-pose limit ends the run.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
from tensegrity_base.camera.clock import FrameClock
from tensegrity_base.daemon.pose_source import PoseReading, wait_for_reading


class CameraFailed(RuntimeError):
    """The camera or the pose estimator stopped; the message says which, at which frame and why."""


class CameraPoseSource:
    """Threaded camera + estimator (see module docstring).

    source: a camera.sources CameraSource (its `frames()` iterator is consumed on the thread).
    estimator: a pose.estimator.PoseEstimator for that camera (used only on the thread).
    name: how messages name the camera ("realsense camera", "replay of DIR").
    strain: callable -> (9,) tendon lengths mm or None, used when a frame has none.
    pace: "stamps" plays frames at the pace of their timestamps (a replay, as recorded; capture
    time = when the frame is due), "live" takes them as the source delivers them.
    max_rate_hz: at most this many frames per second are estimated (0 = no limit).
    stall_s: a read() that waits this long for a new frame returns an invalid reading.
    on_frame: None, or a callable(t_capture, rgb, facts) given every estimated frame (facts: valid,
    pose, face, caps_px: the detected caps in the image); view.frames.FrameTap keeps some for the
    run log (run.mcap, the live view). Set it before start().
    """

    def __init__(self, source: Any, estimator: Any, name: str = "camera",
                 strain: Callable[[], np.ndarray | None] | None = None, pace: str = "live",
                 max_rate_hz: float = 0.0, stall_s: float = 2.0, clock: FrameClock | None = None):
        if pace not in ("live", "stamps"):
            raise ValueError(f"CameraPoseSource: pace {pace!r} is not 'live' or 'stamps'")
        if max_rate_hz < 0 or stall_s <= 0:
            raise ValueError("CameraPoseSource: max_rate_hz must be >= 0 and stall_s > 0")
        self.source, self.estimator, self.name = source, estimator, name
        self.strain = strain
        self.pace, self.min_period_s = pace, (1.0 / max_rate_hz if max_rate_hz > 0 else 0.0)
        self.stall_s = float(stall_s)
        self.clock = clock or FrameClock()
        self.frames_estimated = 0
        self.failure: CameraFailed | None = None
        self._cause: BaseException | None = None
        self._latest: PoseReading | None = None
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.on_frame: Any = None
        self._caps_px: list[list[float]] | None = None

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> CameraPoseSource:
        """Start the capture thread (idempotent)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=f"pose:{self.name}", daemon=True)
            self._thread.start()
        return self

    def attach_strain(self, strain: Callable[[], np.ndarray | None] | None) -> None:
        """Use `strain()` for frames without their own strain lengths (set once the link is up)."""
        self.strain = strain

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop the thread and close the camera source."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=timeout_s)
        close = getattr(self.source, "close", None)
        if close is not None:
            close()

    def __enter__(self) -> CameraPoseSource:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ------------------------------------------------------------------ reading
    def wait_first(self, timeout_s: float) -> PoseReading | None:
        """The first reading (valid or not) within `timeout_s`, or None; raises CameraFailed."""
        self.start()
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._latest is None and self.failure is None and time.monotonic() < deadline:
                self._cond.wait(timeout=max(0.0, deadline - time.monotonic()))
            if self._latest is None and self.failure is not None:
                raise self.failure
            return self._latest

    @property
    def cause(self) -> BaseException | None:
        """The exception that stopped the thread (None while it runs)."""
        return self._cause

    def read(self, not_before: float | None = None) -> PoseReading:
        """The first estimate from a frame captured at or after `not_before` (default: now).

        Blocks for at most `stall_s`; then returns an invalid reading saying so. Raises CameraFailed
        once the camera or the estimator has stopped."""
        self.start()
        return wait_for_reading(self._cond, lambda: self._latest, lambda: self.failure, self._stop.is_set,
                                not_before, self.stall_s, self.name)

    # ------------------------------------------------------------------ the thread
    def _fail(self, message: str, cause: BaseException | None) -> None:
        with self._cond:
            self._cause = cause
            self.failure = CameraFailed(message)
            self._cond.notify_all()

    def _run(self) -> None:
        index = -1
        try:
            frames = iter(self.source.frames())
        except Exception as exc:  # noqa: BLE001 - any camera failure must reach the loop as a reason
            self._fail(f"{self.name}: cannot start ({exc})", exc)
            return
        play_start: float | None = None
        first_stamp = 0.0
        last_start = -float("inf")
        while not self._stop.is_set():
            if self.min_period_s > 0:
                self._stop.wait(max(0.0, last_start + self.min_period_s - time.monotonic()))
            last_start = time.monotonic()
            try:
                frame = next(frames)
            except StopIteration:
                self._fail(f"{self.name}: no more frames after frame {index} (the recording ended)", None)
                return
            except Exception as exc:  # noqa: BLE001
                self._fail(f"{self.name}: frame after {index} could not be read ({exc})", exc)
                return
            index = frame.index
            if self.pace == "stamps":
                if play_start is None:
                    play_start, first_stamp = time.monotonic(), float(frame.timestamp_s)
                t_capture = play_start + max(0.0, float(frame.timestamp_s) - first_stamp)
                if self._stop.wait(max(0.0, t_capture - time.monotonic())):
                    return
            else:
                t_capture = self.clock.to_monotonic(frame.timestamp_s)
            try:
                reading = self._estimate(frame, t_capture)
            except Exception as exc:  # noqa: BLE001
                self._fail(f"{self.name}: pose estimator failed on frame {index} ({exc!r})", exc)
                return
            with self._cond:
                self._latest = reading
                self.frames_estimated += 1
                self._cond.notify_all()
            if self.on_frame is not None:
                self.on_frame(t_capture, frame.rgb, SimpleNamespace(camera=0, valid=reading.valid, pose=reading.pose,
                                                                    face=reading.face, caps_px=self._caps_px))

    def _estimate(self, frame: Any, t_capture: float) -> PoseReading:
        from tensegrity_base.pose.se2 import pose_from_endcaps

        strain = frame.strain_mm
        if strain is None and self.strain is not None:
            strain = self.strain()
        t0 = time.monotonic()
        est = self.estimator.estimate(frame.rgb, frame.depth, strain, frame=frame.index, timestamp_s=t_capture)
        compute_s = time.monotonic() - t0
        truth = None
        if frame.truth_endcaps_m is not None:
            truth = tuple(float(v) for v in pose_from_endcaps(frame.truth_endcaps_m))
        self._caps_px = None
        if not est.valid or est.pose is None:
            return PoseReading(t_capture, False, None, None, 0.0, truth, compute_s, reason=est.reason)
        camera = getattr(self.estimator, "camera", None)
        if camera is not None and est.endcaps_m is not None:
            self._caps_px = np.round(camera.project(est.endcaps_m)[0], 1).tolist()
        face = ",".join(str(c) for c in sorted(est.ground_face)) if est.ground_face else None
        return PoseReading(t_capture, True, tuple(float(v) for v in est.pose), face, float(np.mean(est.confidence)),
                           truth, compute_s)
