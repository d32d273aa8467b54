"""Camera frames into the run log: JPEG-encoded, subsampled, with the detected end caps.

The SIL camera hands over each newly drawn frame (a robot at rest is one image filmed 30 times a
second, so only new images come); `FrameTap` keeps at most `max_hz` of them per second and gives
them to `RunLog.frame`, which passes them to the observers (run.mcap's /camera/image, the live
view). log.jsonl does not hold images.
"""
from __future__ import annotations

import sys
import time
from typing import Any

DEFAULT_MAX_HZ = 2.0


class FrameTap:
    """Callable(t_capture, rgb, measurement) for `sil.camera.RenderCamera.on_frame`."""

    def __init__(self, log: Any, max_hz: float = DEFAULT_MAX_HZ, quality: int = 80):
        if max_hz <= 0:
            raise ValueError("FrameTap: max_hz must be > 0")
        self.log, self.period_s, self.quality = log, 1.0 / max_hz, int(quality)
        self._last_t = -float("inf")
        self.kept = 0
        self._failed = False

    def __call__(self, t_capture: float, rgb: Any, m: Any) -> None:
        if self._failed or t_capture - self._last_t < self.period_s:
            return
        try:
            import cv2

            t0 = time.perf_counter()
            ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                                   [cv2.IMWRITE_JPEG_QUALITY, self.quality])
            if not ok:
                raise RuntimeError("OpenCV could not encode the frame as JPEG")
            meta = {"camera": int(getattr(m, "camera", 0)), "valid": bool(getattr(m, "valid", False)),
                    "pose": getattr(m, "pose", None), "face": getattr(m, "face", None),
                    "caps_px": getattr(m, "caps_px", None), "width": int(rgb.shape[1]),
                    "height": int(rgb.shape[0]), "encode_s": round(time.perf_counter() - t0, 4)}
            self.log.frame(t_capture, buf.tobytes(), meta)
            self._last_t = t_capture
            self.kept += 1
        except Exception as exc:  # noqa: BLE001 - the camera thread must go on measuring poses
            self._failed = True
            print(f"camera frames: no longer saved ({exc!r}); the run goes on", file=sys.stderr)


def attach_frames(camera: Any, log: Any, max_hz: float = DEFAULT_MAX_HZ) -> FrameTap | None:
    """Give `camera`'s new frames to `log` if the camera offers them (the SIL render camera)."""
    if not hasattr(camera, "on_frame"):
        return None
    tap = FrameTap(log, max_hz)
    camera.on_frame = tap
    return tap
