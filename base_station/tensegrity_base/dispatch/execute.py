"""Run one loaded primitive on the three struts: EXECUTE with a synchronised start, then step
synchronisation (each strut reports STEP_REACHED; when all three reached step k the base sends
STEP_ADVANCE k+1 to all struts; STEP_ADVANCE with the step count ends the primitive).

The run ends early, with the reason, when a strut reports a FAULT, shows a fault or ESTOP state in
its telemetry, goes silent for longer than `lost_after_s`, or the whole primitive overruns its
timeout. The caller decides what to do then (the daemon sends ESTOP).
"""
from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from tensegrity_base.link.link import LinkError, StrutLink

STRUTS = (0, 1, 2)
FAULT_STATES = {"FAULT", "ESTOP"}


@dataclass
class ExecResult:
    """Outcome of one primitive: status "done", "fault", "lost", "timeout" or "link"."""

    status: str
    detail: str = ""
    exec_id: int = 0
    t_execute: float = 0.0
    t_end: float = 0.0
    steps_timed_out: list[tuple[int, int]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "done"


def _fault_names(link: StrutLink, flags: int) -> str:
    names = [f.name for f in link.table.FaultBit if f.value & flags]
    return "|".join(names) if names else f"0x{flags:04x}"


def drain_events(link: StrutLink) -> None:
    """Forget strut commands left over from earlier primitives."""
    while True:
        try:
            link.events.get_nowait()
        except queue.Empty:
            return


def execute(link: StrutLink, primitive_id: int, steps: int, exec_id: int, timeout_s: float,
            start_lead_s: float = 0.04, lost_after_s: float = 0.75, struts: tuple[int, ...] = STRUTS,
            on_step: Callable[[int], Any] | None = None) -> ExecResult:
    """Start primitive `primitive_id` (already loaded, `steps` target shapes) and see it through."""
    start_ms = (link.base_time_ms() + int(start_lead_s * 1000.0)) & 0xFFFFFFFF
    t_execute = time.monotonic()
    try:
        link.command(struts, "EXECUTE", {"primitive_id": primitive_id, "exec_id": exec_id, "start_time_ms": start_ms})
    except LinkError as exc:
        return ExecResult("link", str(exc), exec_id, t_execute, time.monotonic())
    reached: dict[int, set[int]] = {k: set() for k in range(steps)}
    timed_out: list[tuple[int, int]] = []
    step = 0
    deadline = t_execute + timeout_s
    while True:
        now = time.monotonic()
        for s in struts:
            h = link.health.get(s)
            if h is None or h.age_s(now) > lost_after_s:
                return ExecResult("lost", f"strut {s} silent for more than {lost_after_s:.2f} s", exec_id,
                                  t_execute, now, timed_out)
            if h.state in FAULT_STATES:
                return ExecResult("fault", f"strut {s} in state {h.state} (faults {_fault_names(link, h.fault_flags)})",
                                  exec_id, t_execute, now, timed_out)
        if now > deadline:
            waiting = sorted(set(struts) - reached[step])
            return ExecResult("timeout", f"primitive did not finish within {timeout_s:.1f} s (step {step}, "
                                         f"waiting for strut {', '.join(map(str, waiting))})", exec_id, t_execute,
                              now, timed_out)
        try:
            s, frame = link.events.get(timeout=0.01)
        except queue.Empty:
            continue
        m = frame.message
        if frame.header.type == "FAULT":
            return ExecResult("fault", f"strut {s} reported FAULT {_fault_names(link, m['fault_flags'])} "
                                       f"(tendon {m['tendon']}, value {m['value']})", exec_id, t_execute,
                              time.monotonic(), timed_out)
        if frame.header.type != "STEP_REACHED" or m["exec_id"] != exec_id or m["primitive_id"] != primitive_id:
            continue
        k = m["step"]
        if 0 <= k < steps:
            reached[k].add(s)
            if m["status"] != 0:
                timed_out.append((s, k))
        while step < steps and set(struts) <= reached[step]:
            step += 1
            try:
                link.command(struts, "STEP_ADVANCE", {"exec_id": exec_id, "primitive_id": primitive_id, "step": step})
            except LinkError as exc:
                return ExecResult("link", str(exc), exec_id, t_execute, time.monotonic(), timed_out)
            if on_step is not None:
                on_step(step)
        if step >= steps:
            return ExecResult("done", "", exec_id, t_execute, time.monotonic(), timed_out)
