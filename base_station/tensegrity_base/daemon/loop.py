"""The navigation loop: estimate the pose, plan to the goal, execute a primitive, repeat.

Closed loop (default, the paper's method): take a fresh pose after every primitive, re-plan from it
(the planner keeps its obstacle heuristic between re-plans), execute the plan's first primitive;
when planning fails, execute the next primitive of the last valid plan. Open loop (the paper's
baseline): plan once and execute every primitive without feedback.

The loop ends with a reason: goal reached (within the course's tolerance), obstacle contact (the
SIL plant reports it), planning failed with no fallback left, no valid pose for too long, a strut
fault or a lost strut, the primitive limit. It never uses a pose captured before the primitive
ended or older than `max_pose_age_s`. It does not stop motors itself: the caller wraps it in
`daemon.session`, which sends ESTOP on every way out.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from tensegrity_base.daemon.pose_source import PoseReading, PoseSource
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.dispatch.execute import drain_events, execute
from tensegrity_base.dispatch.load import load_messages, n_steps
from tensegrity_base.gaits import canonical_face, next_face_after
from tensegrity_base.link.link import LinkError, StrutLink
from tensegrity_base.sil.plant import compose, relative, wrap_angle


def reason_text(result: Any) -> str:
    """A plan's failure reason as plain text ("none" on success)."""
    r = getattr(result, "reason", "")
    return str(getattr(r, "value", r))


@dataclass
class LoopConfig:
    """Tunables of the loop (seconds, metres)."""

    mode: str = "closed"
    max_pose_age_s: float = 0.5
    invalid_pose_limit_s: float = 3.0
    plan_budget_s: float = 2.0
    max_primitives: int = 80
    step_timeout_s: float = 8.0
    start_face: str = "0,2,5"


@dataclass
class Outcome:
    """How a run ended."""

    success: bool
    reason: str
    primitives: int
    collisions: int
    distance_to_goal_m: float | None
    ended_by: str  # "goal", "collision", "planning", "pose", "strut", "limit", "open-loop-done"


class Navigator:
    """One run of the loop on `link` (struts) with `camera`, writing to `log`.

    on_primitive_done(name) is called after the struts completed primitive `name` and returns a
    dict of extra facts to log (the SIL plant moves the robot there and reports collisions).
    """

    def __init__(self, course: Any, library: Any, planner: Any, link: StrutLink, camera: PoseSource, log: RunLog,
                 config: LoopConfig, on_primitive_done: Callable[[str], dict[str, Any]] | None = None):
        self.course, self.library, self.planner = course, library, planner
        self.link, self.camera, self.log, self.cfg = link, camera, log, config
        self.on_done = on_primitive_done or (lambda name: {})
        self.ids = {name: i for i, name in enumerate(library.names)}
        self.executed = 0
        self.collisions = 0
        self.face = canonical_face(config.start_face)
        self._exec_id = 0
        self._last_end: float | None = None
        self._sim_s = 0.0  # SIL frame-drawing time since the last primitive ended (not a real cost)

    # ------------------------------------------------------------------ pieces
    def distance_to_goal(self, pose: tuple[float, float, float]) -> float:
        return math.hypot(pose[0] - self.course.goal[0], pose[1] - self.course.goal[1])

    def fresh_pose(self, not_before: float) -> PoseReading | None:
        """A valid reading captured after `not_before` and not older than max_pose_age_s, or None
        after invalid_pose_limit_s without one."""
        give_up = time.monotonic() + self.cfg.invalid_pose_limit_s
        while True:
            r = self.camera.read()
            now = time.monotonic()
            fresh = r.t >= not_before and now - r.t <= self.cfg.max_pose_age_s
            used = bool(r.valid and r.pose is not None and fresh)
            self._sim_s += r.sim_s
            self.log.write("pose", valid=r.valid, used=used, pose=r.pose, face=r.face, confidence=r.confidence,
                           age_s=now - r.t, compute_s=r.compute_s, sim_s=r.sim_s, truth=r.truth, reason=r.reason)
            if used:
                return r
            if now >= give_up:
                return None
            time.sleep(0.01)

    def plan(self, pose: tuple[float, float, float], first: bool) -> Any:
        t0 = time.monotonic()
        if first or not hasattr(self.planner, "replan"):
            result = self.planner.plan(pose, self.cfg.plan_budget_s)
        else:
            result = self.planner.replan(pose)
        wall = time.monotonic() - t0
        self.log.write("plan", success=bool(result.success), reason=reason_text(result),
                       primitives=list(result.primitives), poses=[list(p) for p in result.poses],
                       states_expanded=getattr(result, "states_expanded", None),
                       time_s=getattr(result, "time_s", wall), wall_s=wall, start=list(pose))
        return result

    def run_primitive(self, name: str, before: PoseReading | None) -> tuple[bool, str]:
        """Load and execute `name`; log it. Returns (ok, reason if not ok)."""
        face = self.face
        pid = self.ids[name]
        self._exec_id = (self._exec_id + 1) & 0xFFFF
        msgs = load_messages(pid, name, face, self.cfg.step_timeout_s)
        try:
            self.link.command_when_free(None, "LOAD_PRIMITIVE", messages=msgs)
        except LinkError as exc:
            return False, f"LOAD_PRIMITIVE failed: {exc}"
        drain_events(self.link)
        t_before_exec = time.monotonic()
        tol = {s: [st["tolerance_dmm"] for st in m["steps"]] for s, m in msgs.items()}
        res = execute(self.link, pid, n_steps(name), self._exec_id, self.cfg.step_timeout_s, tol)
        latency = res.t_execute - self._last_end if self._last_end is not None else None
        self.log.write("execute", name=name, primitive_id=pid, exec_id=self._exec_id, face=face,
                       latency_s=latency, sim_s=self._sim_s if latency is not None else None,
                       load_s=res.t_execute - t_before_exec)
        if not res.ok:
            self.log.write("primitive", name=name, completed=False, status=res.status, detail=res.detail,
                           exec_s=res.t_end - res.t_execute)
            return False, f"{res.status}: {res.detail}"
        self._last_end = res.t_end
        self._sim_s = 0.0
        self.executed += 1
        extra = self.on_done(name) or {}
        self.face = next_face_after(name, face)
        self._pending = (name, before, res, extra)
        return True, ""

    def record_primitive(self, after: PoseReading | None) -> None:
        """Log the primitive just executed with its prediction error (measured after vs library)."""
        name, before, res, extra = self._pending
        mean = self.library.by_name(name).mean
        rec: dict[str, Any] = {"name": name, "completed": True, "exec_s": res.t_end - res.t_execute,
                               "steps_timed_out": res.steps_timed_out,
                               "reached_by_telemetry": res.reached_by_telemetry, "warnings": res.warnings, "face_before": extra.get("face_before"),
                               "collided": bool(extra.get("collided", False))}
        if before is not None and after is not None and before.pose and after.pose:
            pred = compose(before.pose, mean)
            rec.update(pose_before=before.pose, pose_after=after.pose, predicted=pred,
                       change=relative(before.pose, after.pose),
                       error=[after.pose[0] - pred[0], after.pose[1] - pred[1], wrap_angle(after.pose[2] - pred[2])])
        if extra.get("truth_before") and extra.get("truth_after"):
            tb, ta = extra["truth_before"], extra["truth_after"]
            tp = compose(tb, mean)
            rec.update(truth_before=tb, truth_after=ta,
                       truth_error=[ta[0] - tp[0], ta[1] - tp[1], wrap_angle(ta[2] - tp[2])])
        self.log.write("primitive", **rec)

    def _end(self, success: bool, reason: str, ended_by: str, pose: PoseReading | None) -> Outcome:
        d = self.distance_to_goal(pose.pose) if pose is not None and pose.pose else None
        return Outcome(success, reason, self.executed, self.collisions, d, ended_by)

    def _after_primitive(self, before: PoseReading | None) -> tuple[PoseReading | None, Outcome | None]:
        """Fresh pose after a primitive; an Outcome if the run must end now."""
        assert self._last_end is not None
        after = self.fresh_pose(self._last_end)
        self.record_primitive(after)
        if self._pending[3].get("collided"):
            self.collisions += 1
            return after, self._end(False, "obstacle contact during " + self._pending[0], "collision", after)
        return after, None

    # ------------------------------------------------------------------ loops
    def run(self) -> Outcome:
        t_start = time.monotonic()
        pose = self.fresh_pose(t_start - self.cfg.max_pose_age_s)
        if pose is None:
            return self._end(False, f"no valid pose within {self.cfg.invalid_pose_limit_s:.1f} s at the start", "pose",
                             None)
        if pose.face:
            self.face = canonical_face(pose.face)
        return self._closed(pose) if self.cfg.mode == "closed" else self._open(pose)

    def _at_goal(self, pose: PoseReading) -> bool:
        return self.distance_to_goal(pose.pose) <= self.course.goal_tolerance

    def _closed(self, pose: PoseReading) -> Outcome:
        last_plan: list[str] = []
        next_index = 0
        first = True
        while True:
            if self._at_goal(pose):
                return self._end(self.collisions == 0, "goal reached", "goal", pose)
            if self.executed >= self.cfg.max_primitives:
                return self._end(False, f"primitive limit ({self.cfg.max_primitives}) reached", "limit", pose)
            result = self.plan(pose.pose, first)
            first = False
            if result.success and result.primitives:
                last_plan, next_index = list(result.primitives), 1
                name = last_plan[0]
            elif next_index < len(last_plan):
                name = last_plan[next_index]
                next_index += 1
                self.log.write("fallback", name=name, index=next_index - 1, plan_reason=reason_text(result))
            else:
                why = reason_text(result)
                return self._end(False, f"planning failed ({why}) and no primitive of an earlier plan is left",
                                 "planning", pose)
            ok, why = self.run_primitive(name, pose)
            if not ok:
                return self._end(False, why, "strut", pose)
            after, end = self._after_primitive(pose)
            if end is not None:
                return end
            if after is None:
                return self._end(False, f"no valid pose for {self.cfg.invalid_pose_limit_s:.1f} s", "pose", pose)
            pose = after
            if pose.face:
                self.face = canonical_face(pose.face)

    def _open(self, pose: PoseReading) -> Outcome:
        result = self.plan(pose.pose, True)
        if not result.success:
            return self._end(False, f"planning failed ({reason_text(result)})", "planning", pose)
        last = pose
        for name in result.primitives:
            if self.executed >= self.cfg.max_primitives:
                return self._end(False, f"primitive limit ({self.cfg.max_primitives}) reached", "limit", last)
            ok, why = self.run_primitive(name, last)
            if not ok:
                return self._end(False, why, "strut", last)
            after, end = self._after_primitive(last)
            if end is not None:
                return end
            last = after or last
        final = self.fresh_pose(self._last_end or time.monotonic())
        if final is None:
            return self._end(False, "no valid pose at the end of the open-loop plan", "pose", last)
        ok = self._at_goal(final) and self.collisions == 0
        return self._end(ok, "goal reached" if ok else "plan executed; ended short of the goal", "open-loop-done",
                         final)
