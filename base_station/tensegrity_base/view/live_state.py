"""What the live view shows, kept up to date from the run log (a RunLog observer) and, once the
struts are up, from the link's health table (`attach_link`).

`snapshot()` is one JSON-ready dict: the course, the latest pose (with its end caps), the path
driven so far, the current plan, each strut's health (link age, loss, state, faults, motor
commands, pack voltage when the telemetry has one), the recent faults and events, the latest
camera frame's number and detected caps, and the end record once the run is over.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from typing import Any

from tensegrity_base.view.faults import cause_name, flag_names

TRAIL_MAX = 5000
EVENTS_MAX = 30
# Telemetry fields that carry the pack voltage. TELEMETRY's battery_dv (0.1 V, 0 = not measured) is
# the firmware's (protocol version 2); the others are for other firmwares' logs.
VOLTAGE_FIELDS = ("pack_v", "pack_mv", "battery_v", "battery_mv", "vbat_mv")


def _voltage(tel: dict[str, Any]) -> float | None:
    dv = tel.get("battery_dv")
    if dv:  # 0: this strut has no divider, or has not sampled it yet
        return float(dv) / 10.0
    for k in VOLTAGE_FIELDS:
        if tel.get(k) is not None:
            v = float(tel[k])
            return v / 1000.0 if k.endswith("_mv") else v
    return None


class LiveState:
    """Thread-safe state of one run for the live view."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._t0 = time.monotonic()
        self.version = 0
        self.course: dict[str, Any] | None = None
        self.start: dict[str, Any] = {}
        self.pose: dict[str, Any] | None = None
        self.trail: deque[list[float]] = deque(maxlen=TRAIL_MAX)
        self.plan: dict[str, Any] | None = None
        self.struts: dict[str, dict[str, Any]] = {}
        self.faults: deque[dict[str, Any]] = deque(maxlen=EVENTS_MAX)
        self.events: deque[str] = deque(maxlen=EVENTS_MAX)
        self.primitives = 0
        self.end: dict[str, Any] | None = None
        self.frame_jpeg: bytes | None = None
        self.frame_meta: dict[str, Any] | None = None
        self.frame_n = 0
        self._link: Any = None
        self._last_t = 0.0  # the newest record's `t` (link age without a link: from the telemetry records)

    def attach_link(self, link: Any) -> None:
        """Read link age and loss from this StrutLink's health table (as the run goes)."""
        with self._lock:
            self._link = link

    # ------------------------------------------------------------------ RunLog observer
    def saved(self, name: str, data: Any) -> None:
        if name == "course.json" and isinstance(data, dict):
            with self._lock:
                self.course = data
                self.version += 1

    def record(self, rec: dict[str, Any]) -> None:
        kind = rec.get("kind")
        with self._lock:
            self.version += 1
            self._last_t = max(self._last_t, float(rec.get("t", 0.0)))
            if kind == "start":
                self.start = {k: rec.get(k) for k in ("mode", "robot", "course_path", "wall_time")}
            elif kind == "pose" and rec.get("valid") and rec.get("pose"):
                from tensegrity_base.view.record import endcaps_of

                self.pose = {"t": rec["t"], "pose": rec["pose"], "face": rec.get("face"), "truth": rec.get("truth"),
                             "confidence": rec.get("confidence"), "endcaps": endcaps_of(rec)}
                if rec.get("used"):
                    self.trail.append([round(v, 4) for v in rec["pose"][:2]])
            elif kind == "plan":
                self.plan = {"t": rec["t"], "success": rec.get("success"), "poses": rec.get("poses") or [],
                             "primitives": rec.get("primitives") or [], "time_s": rec.get("time_s")}
            elif kind == "telemetry":
                s = self.struts.setdefault(str(rec.get("strut")), {"strut": rec.get("strut")})
                s.update(t=rec["t"], state=rec.get("state"), motor_cmd=rec.get("motor_cmd"),
                         fault_flags=rec.get("fault_flags"), faults=flag_names(rec.get("fault_flags")),
                         length_dmm=rec.get("length_dmm"), pack_v=_voltage(rec))
            elif kind == "strut_fault":
                msg = rec.get("message") or {}
                f = {"t": rec["t"], "strut": rec.get("strut"), "cause": cause_name(msg.get("cause")),
                     "flags": flag_names(msg.get("fault_flags"))}
                self.faults.append(f)
                self.events.append(f"{rec['t']:7.2f}  fault: strut {f['strut']} {f['cause']}")
            elif kind == "primitive":
                self.primitives += 1
                done = "done" if rec.get("completed") else f"NOT completed ({rec.get('status')})"
                hit = ", COLLIDED" if rec.get("collided") else ""
                self.events.append(f"{rec['t']:7.2f}  primitive {self.primitives}: {rec.get('name')} {done}{hit}")
            elif kind in ("recovery", "strut_reboot", "estop", "fallback", "exception"):
                self.events.append(f"{rec['t']:7.2f}  {kind}")
            elif kind == "end":
                self.end = {k: rec.get(k) for k in ("success", "reason", "primitives", "collisions")}
                self.events.append(f"{rec['t']:7.2f}  end: {rec.get('reason')}")

    def frame(self, t: float, jpeg: bytes, meta: dict[str, Any]) -> None:
        with self._lock:
            self.frame_jpeg, self.frame_meta = jpeg, {"t": t, **meta}
            self.frame_n += 1
            self.version += 1

    def close(self) -> None:
        pass

    # ------------------------------------------------------------------ the server's side
    def latest_frame(self) -> tuple[int, bytes | None]:
        with self._lock:
            return self.frame_n, self.frame_jpeg

    def snapshot(self) -> dict[str, Any]:
        now = time.monotonic()
        with self._lock:
            struts = {k: dict(v) for k, v in self.struts.items()}
            for d in struts.values():
                d["age_s"] = round(self._last_t - d["t"], 3) if "t" in d else None
            link = self._link
            out = {"now_s": round(now - self._t0, 3), "version": self.version, "start": self.start,
                   "course": self.course, "pose": self.pose, "trail": list(self.trail), "plan": self.plan,
                   "faults": list(self.faults), "events": list(self.events), "primitives": self.primitives,
                   "end": self.end, "frame": {"n": self.frame_n, **(self.frame_meta or {})} if self.frame_n else None}
        if link is not None:
            for s, h in list(getattr(link, "health", {}).items()):
                d = struts.setdefault(str(s), {"strut": s})
                age = h.age_s(now)
                d.update(age_s=round(age, 3) if age != float("inf") else None, loss_rate=round(h.loss_rate, 4),
                         state=h.state or d.get("state"))
        out["struts"] = [struts[k] for k in sorted(struts)]
        return out
