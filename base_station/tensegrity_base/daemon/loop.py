"""The navigation loop: estimate the pose, plan to the goal, execute a primitive, repeat.

Closed loop (default, the paper's method): take a fresh pose after every primitive and re-plan from
it (the planner keeps its obstacle heuristic between re-plans), then execute the plan's first
primitive. It commits: the re-plan tracks the current plan from the measured pose (Planner.replan),
and a fresh search replaces it only when cheaper by `commit_margin` (15 %) or when tracking failed.
The first plan gets `first_plan_tries` tries, each with `first_plan_growth` times the expansions of
the last; a failed first plan ends the run only when the planner proved the goal unreachable (or
after the last try). When a later re-plan fails, the next primitive of the last plan is executed
only if its motion is collision-free from the measured pose (the planner's check); otherwise the
robot stays stopped (a `safe_stop` record says why) while one search with 16 times the budget runs,
then (if that found no path and no proof for any motion) the same search with a third of the
collision slack (Planner.fine_planner, CPU cap `fine_budget_s`), and the run ends if that fails too.
A fine-margin plan is then kept for up to `fine_hold` primitives: each re-plan tracks it with the
fine planner (cheap, no flood) and tries a short default-margin search beside it, which takes over as
soon as it finds a path; so the expensive searches run once, not after every primitive of a narrow
stretch (they made the p95 of end -> EXECUTE 5.6 s). Progress watch: when the best distance to the goal over the last `progress_window` primitives
is not `progress_min_m` better than before, the next searches get 4 times (up to 64 times) the
budget and the lattice flood. Open loop (the paper's baseline): plan once and execute every
primitive without feedback.

The loop ends with a reason: goal reached (within the course's tolerance), obstacle contact or
leaving the course boundary (the SIL plant reports contact; sil.contact tells which), planning
failed with no fallback left, no valid pose for too long, a strut
fault or a lost strut, the primitive limit. It never uses a pose captured before the primitive
ended or older than `max_pose_age_s`. It does not stop motors itself: the caller wraps it in
`daemon.session`, which sends ESTOP on every way out.

A strut that reboots mid-run (a new boot id), or goes silent and comes back, does not end the run
(protocol SPEC section 9): the primitive in flight is aborted (DISARM to all), the strut's CONFIG is
pushed again, all three are re-armed (link.recovery), and the loop re-plans from a fresh pose; the
next primitive is loaded as always. A strut that is not back within `reboot_wait_s`, or reboots
more than `max_reboots` times in a run, ends it with that reason.

Cameras: every pose source's `read(not_before)` gives the first reading of a frame captured at or
after that moment (the SIL render stream and the real cameras' threaded source wait for one; the
SIL truth camera reads now), and the loop asks for one captured after the robot came to rest. Each `execute` record splits its `latency_s` (previous primitive's end to this
EXECUTE) into `latency_parts`: settle (the SIL plant moving), pose (waiting for a frame captured
after rest + estimating it; of that, frame_wait, estimate and sim, the simulator's drawing), plan,
load (LOAD_PRIMITIVE round trip) and other (logging).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from tensegrity_base.clock import clock_of
from tensegrity_base.daemon.pose_source import PoseReading, PoseSource
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.dispatch.execute import drain_events, execute
from tensegrity_base.dispatch.load import load_messages, n_steps
from tensegrity_base.gaits import canonical_face, next_face_after
from tensegrity_base.link.link import CommandRejected, LinkError, StrutLink
from tensegrity_base.link.recovery import recover_struts
from tensegrity_base.sil.plant import compose, relative, wrap_angle


def proven_unreachable(result: Any) -> bool:
    """The planner proved there is no path (not merely ran out of budget), or the start is in collision."""
    return reason_text(result) in ("goal_unreachable", "start_in_collision")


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
    reboot_wait_s: float = 5.0  # a rebooted or silent strut must be back within this
    max_reboots: int = 3  # per strut and run; one more ends the run
    max_recoveries: int = 8  # per run, whatever the cause
    first_plan_tries: int = 3  # first plan: expansions x first_plan_growth per try; ends the run only if proven
    first_plan_growth: int = 8
    commit_margin: float = 0.15  # a fresh plan replaces the tracked one only if this much cheaper (fraction)
    progress_window: int = 6  # primitives without progress towards the goal before the search widens
    progress_min_m: float = 0.05
    fine_budget_s: float = 4.0  # CPU cap of the fine-margin last-resort search
    fine_hold: int = 8  # primitives a fine-margin plan is tracked before the default margins are asked again


@dataclass
class RobotHooks:
    """What happens around each primitive besides the struts (all optional; the SIL robot fills
    the first three, the session the last).

    on_start(name): the struts accepted EXECUTE. on_done(name) -> dict of facts to log: they
    completed it. on_aborted(name): it did not finish. reconfigure(struts): push CONFIG again to
    struts that rebooted.
    """

    on_start: Callable[[str], None] | None = None
    on_done: Callable[[str], dict[str, Any]] | None = None
    on_aborted: Callable[[str], None] | None = None
    reconfigure: Callable[[list[int]], None] | None = None


@dataclass
class Outcome:
    """How a run ended."""

    success: bool
    reason: str
    primitives: int
    collisions: int
    distance_to_goal_m: float | None
    ended_by: str  # "goal", "collision", "boundary", "planning", "pose", "strut", "limit", "open-loop-done"


class Navigator:
    """One run of the loop on `link` (struts) with `camera`, writing to `log`.

    `hooks` (RobotHooks) says what happens around each primitive: its on_done(name), called after
    the struts completed primitive `name`, returns a dict of extra facts to log (the SIL plant
    moves the robot there and reports collisions).
    """

    def __init__(self, course: Any, library: Any, planner: Any, link: StrutLink, camera: PoseSource, log: RunLog,
                 config: LoopConfig, hooks: RobotHooks | None = None):
        self.course, self.library, self.planner = course, library, planner
        self.link, self.camera, self.log, self.cfg = link, camera, log, config
        self.hooks = hooks or RobotHooks()
        self.on_done = self.hooks.on_done or (lambda name: {})
        self.ids = {name: i for i, name in enumerate(library.names)}
        self.executed = 0
        self.collisions = 0
        self.recoveries = 0
        self.face = canonical_face(config.start_face)
        self._exec_id = 0
        self._last_end: float | None = None
        self._rest_t: float | None = None  # when the robot was known at rest after the last primitive
        self._sim_s = 0.0  # SIL frame-drawing time since the last primitive ended (not a real cost)
        self._parts: dict[str, float] = {}  # pieces of the time from the last primitive's end
        self._reboots_handled = dict(link.reboots)
        #: the robot's time (the link's clock: real, or the twin's stepped one); planning is timed on the wall
        self.clock = clock_of(link)
        self.last_pose: PoseReading | None = None  # the last pose the loop used (for an interrupted run's record)
        self._unrecorded = False  # a completed primitive whose record waits for the pose after it
        self._fine: Any = None  # the fine-margin planner while its plan is being followed
        self._fine_left = 0  # primitives the fine-margin plan is still followed for
        self._next_risk: float | None = None  # the planner's chance of contact for the primitive about to run

    @property
    def _owner(self) -> Any:
        """The planner whose plan the loop follows (its checker, with its margins, judges the fallback):
        the fine-margin planner while its plan is followed, else the loop's planner."""
        return self._fine if self._fine is not None else self.planner

    @property
    def exec_id(self) -> int:
        """exec_id of the primitive loaded last (1, 2, ...; 0 before the first)."""
        return self._exec_id

    # ------------------------------------------------------------------ pieces
    def distance_to_goal(self, pose: tuple[float, float, float]) -> float:
        return math.hypot(pose[0] - self.course.goal[0], pose[1] - self.course.goal[1])

    def fresh_pose(self, not_before: float) -> PoseReading | None:
        """A valid reading captured after `not_before` and not older than max_pose_age_s, or None
        after invalid_pose_limit_s without one."""
        t0 = self.clock.now()
        give_up = t0 + self.cfg.invalid_pose_limit_s
        since = not_before
        while True:
            r = self.camera.read(not_before=since)
            now = self.clock.now()
            fresh = r.t >= not_before and now - r.t <= self.cfg.max_pose_age_s
            used = bool(r.valid and r.pose is not None and fresh)
            self._sim_s += r.sim_s
            self.log.write("pose", valid=r.valid, used=used, pose=r.pose, face=r.face, confidence=r.confidence,
                           age_s=now - r.t, compute_s=r.compute_s, sim_s=r.sim_s, truth=r.truth, reason=r.reason)
            if used:
                self.last_pose = r
                self._parts.update(pose_s=now - t0, frame_wait_s=r.t - not_before, estimate_s=r.compute_s,
                                   sim_s=self._sim_s)
                return r
            if now >= give_up:
                return None
            since = max(since, r.t + 1e-6)  # the next frame, not this one again

    def _log_plan(self, result: Any, pose: tuple[float, float, float], wall: float, stage: str) -> None:
        self.log.write("plan", success=bool(result.success), reason=reason_text(result),
                       primitives=list(result.primitives), poses=[list(p) for p in result.poses],
                       states_expanded=getattr(result, "states_expanded", None),
                       time_s=getattr(result, "time_s", wall), wall_s=wall, start=list(pose), stage=stage,
                       detail=getattr(result, "detail", ""), risk=getattr(result, "risk", None),
                       risk_first=getattr(result, "risk_first", None), margin_m=getattr(result, "margin_m", None),
                       min_clearance_m=getattr(result, "min_clearance_m", None),
                       cost_s=getattr(result, "cost_s", None))

    def plan(self, pose: tuple[float, float, float], first: bool, widen: int = 1) -> Any:
        """First plan: tries with a growing expansion budget until one succeeds or the goal is proven
        unreachable. Later: re-plan (tracking the current plan), and a fresh search that replaces it
        only when cheaper by `commit_margin`; `widen` > 1 multiplies the fresh search's budget."""
        t0 = time.monotonic()
        self._parts["plan_s"] = 0.0
        if first or not hasattr(self.planner, "replan"):
            base = getattr(getattr(self.planner, "config", None), "max_expansions", None)
            result = None
            for attempt in range(max(1, self.cfg.first_plan_tries)):
                kwargs = {}
                if base is not None:
                    kwargs["max_expansions"] = int(base * widen * self.cfg.first_plan_growth ** attempt)
                # the first plan may take longer: the robot has not moved yet
                result = self.planner.plan(pose, 5 * self.cfg.plan_budget_s * (attempt + 1), **kwargs)
                wall = time.monotonic() - t0
                self._log_plan(result, pose, wall, f"first try {attempt + 1}" if first else "full")
                if result.success or proven_unreachable(result):
                    break
            self._parts["plan_s"] = time.monotonic() - t0
            return result
        base = getattr(self.planner.config, "max_expansions", 2000)
        if self._fine is not None and self._fine_left > 0:
            followed = self._follow_fine(pose, t0, base)
            if followed is not None:
                return followed
        # tracking and a short search only: when it fails, the fresh search below runs the lattice flood (once)
        tracked = self.planner.replan(pose, self.cfg.plan_budget_s, flood=False)
        self._log_plan(tracked, pose, time.monotonic() - t0, "tracked")
        widened = widen > 1 or not tracked.success
        # a fresh search every step (cheap); the lattice flood only when tracking failed or progress stalled
        fresh = self.planner.plan(pose, self.cfg.plan_budget_s * (2 if widened else 1),
                                  max_expansions=int(base * (max(widen, 4) if widened else 1)), flood=widened)
        self._log_plan(fresh, pose, time.monotonic() - t0, "fresh")
        better = fresh.success and (not tracked.success
                                    or fresh.cost_s < (1 - self.cfg.commit_margin) * tracked.cost_s)
        if better:
            result = fresh
        else:
            self.planner.last_result = tracked  # commit: keep tracking the current plan
            result = tracked
        self.log.write("commit", kept=not better, tracked_cost_s=getattr(tracked, "cost_s", None) if tracked.success
                       else None, fresh_cost_s=fresh.cost_s if fresh.success else None)
        self._fine = None  # the default-margin planner made this plan
        self._parts["plan_s"] = time.monotonic() - t0
        return result

    def _follow_fine(self, pose: tuple[float, float, float], t0: float, base: int) -> Any:
        """While a fine-margin plan is followed: a short default-margin search (no flood) takes over when
        it finds a path; else the fine plan, tracked from `pose` by the fine planner. None when neither
        did (the fine mode ends, the usual re-plan follows)."""
        fresh = self.planner.plan(pose, self.cfg.plan_budget_s, max_expansions=base, flood=False)
        self._log_plan(fresh, pose, time.monotonic() - t0, "fresh, default margins beside a fine plan")
        if fresh.success and fresh.primitives:
            self._fine, self._fine_left = None, 0
            self.log.write("fine_margins", step="end", why="the default margins found a path again")
            self._parts["plan_s"] = time.monotonic() - t0
            return fresh
        tracked = self._fine.replan(pose, self.cfg.plan_budget_s, flood=False)
        self._log_plan(tracked, pose, time.monotonic() - t0, "tracked, fine margins")
        self._parts["plan_s"] = time.monotonic() - t0
        if tracked.success and tracked.primitives:
            self._fine_left -= 1
            return tracked
        self._fine, self._fine_left = None, 0
        self.log.write("fine_margins", step="end", why="the fine plan no longer tracks from the measured pose")
        return None

    def run_primitive(self, name: str, before: PoseReading | None) -> tuple[bool, str, str]:
        """Load and execute `name`; log it. Returns (ok, reason if not ok, status: "done", "load",
        "rejected" or the dispatch status)."""
        face = self.face
        pid = self.ids[name]
        self._exec_id = (self._exec_id + 1) & 0xFFFF
        msgs = load_messages(pid, name, face, self.cfg.step_timeout_s)
        t_load = self.clock.now()
        try:
            self.link.command_when_free(None, "LOAD_PRIMITIVE", messages=msgs)
        except CommandRejected as exc:
            return False, f"LOAD_PRIMITIVE failed: {exc}", "rejected"
        except LinkError as exc:
            return False, f"LOAD_PRIMITIVE failed: {exc}", "link"
        drain_events(self.link)
        t_before_exec = self.clock.now()
        tol = {s: [st["tolerance_dmm"] for st in m["steps"]] for s, m in msgs.items()}
        on_start = self.hooks.on_start
        try:
            res = execute(self.link, pid, n_steps(name), self._exec_id, self.cfg.step_timeout_s, tol,
                          on_started=(lambda: on_start(name)) if on_start is not None else None)
        except BaseException as exc:  # Ctrl-C / SIGTERM mid-primitive: it still gets its record
            if self.hooks.on_aborted is not None:
                self.hooks.on_aborted(name)
            self.log.write("primitive", name=name, exec_id=self._exec_id, completed=False, status="aborted",
                           detail=f"interrupted ({type(exc).__name__})", exec_s=self.clock.now() - t_before_exec)
            raise
        latency = res.t_execute - self._last_end if self._last_end is not None else None
        parts = None
        if latency is not None:
            self._parts["load_s"] = t_before_exec - t_load
            self._parts["other_s"] = latency - sum(self._parts.get(k, 0.0) for k in
                                                   ("settle_s", "pose_s", "plan_s", "load_s"))
            parts = {k: round(v, 6) for k, v in self._parts.items()}
        self.log.write("execute", name=name, primitive_id=pid, exec_id=self._exec_id, face=face,
                       latency_s=latency, sim_s=self._sim_s if latency is not None else None, risk=self._next_risk,
                       load_s=res.t_execute - t_before_exec, latency_parts=parts)
        if not res.ok:
            if self.hooks.on_aborted is not None:
                self.hooks.on_aborted(name)
            self.log.write("primitive", name=name, completed=False, status=res.status, detail=res.detail,
                           exec_s=res.t_end - res.t_execute)
            self._last_end = None  # no latency across a failed primitive
            return False, f"{res.status}: {res.detail}", res.status
        self._last_end = res.t_end
        self._sim_s = 0.0
        self.executed += 1
        extra = self.on_done(name) or {}
        self._rest_t = self.clock.now()
        self._parts = {"settle_s": self._rest_t - res.t_end}
        self.face = next_face_after(name, face)
        self._pending = (name, before, res, extra)
        self._unrecorded = True
        return True, "", "done"

    # ------------------------------------------------------------------ recovery
    def _recoverable(self, status: str) -> bool:
        """A strut rebooted since the last recovery, or went silent / stopped answering."""
        return self.link.reboots != self._reboots_handled or status in ("reboot", "lost", "link")

    def recover(self, why: str) -> tuple[PoseReading | None, str | None]:
        """Bring the struts back after `why` and take a fresh pose: (pose, None), or (None, the
        reason the run ends)."""
        self.recoveries += 1
        if self.recoveries > self.cfg.max_recoveries:
            return None, f"{why}; {self.cfg.max_recoveries} recoveries already in this run"
        self.log.write("recovery", step="start", why=why, count=self.recoveries,
                       reboots={str(s): n for s, n in sorted(self.link.reboots.items())})
        rec = recover_struts(self.link, self._reboots_handled, why, self.log.write, self.hooks.reconfigure,
                             wait_s=self.cfg.reboot_wait_s, max_reboots=self.cfg.max_reboots)
        self._reboots_handled = dict(self.link.reboots)
        if not rec.ok:
            return None, rec.reason
        t_back = self.clock.now()
        pose = self.fresh_pose(t_back)
        if pose is None:
            return None, f"no valid pose for {self.cfg.invalid_pose_limit_s:.1f} s after recovering the struts"
        if pose.face:
            self.face = canonical_face(pose.face)
        self.log.write("recovery", step="done", rebooted=rec.rebooted,
                       took_s=round(rec.took_s + self.clock.now() - t_back, 3), pose=pose.pose, face=self.face)
        return pose, None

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
        self._unrecorded = False

    def finish_records(self) -> None:
        """After an interrupt: the record of a completed primitive still waiting for its pose."""
        if self._unrecorded:
            self.record_primitive(None)

    def summary(self) -> dict[str, Any]:
        """Primitives done, collisions and distance to the goal so far (an interrupted run's end)."""
        pose = self.last_pose
        d = self.distance_to_goal(pose.pose) if pose is not None and pose.pose else None
        return {"primitives": self.executed, "collisions": self.collisions, "distance_to_goal_m": d}

    def _end(self, success: bool, reason: str, ended_by: str, pose: PoseReading | None) -> Outcome:
        d = self.distance_to_goal(pose.pose) if pose is not None and pose.pose else None
        return Outcome(success, reason, self.executed, self.collisions, d, ended_by)

    def _after_primitive(self, before: PoseReading | None) -> tuple[PoseReading | None, Outcome | None]:
        """Fresh pose after a primitive; an Outcome if the run must end now."""
        assert self._rest_t is not None
        after = self.fresh_pose(self._rest_t)
        self.record_primitive(after)
        extra = self._pending[3]
        if extra.get("collided"):
            self.collisions += 1
            kind = None
            if extra.get("truth_after") and extra.get("face_after"):
                from tensegrity_base.sil.contact import contact_kind

                kind = contact_kind(self.course, tuple(extra["truth_after"]), str(extra["face_after"]))
            if kind == "boundary":
                return after, self._end(False, "left the course boundary during " + self._pending[0], "boundary",
                                        after)
            return after, self._end(False, "obstacle contact during " + self._pending[0], "collision", after)
        return after, None

    def _last_resort(self, pose: tuple[float, float, float]) -> Any:
        t0 = time.monotonic()
        base = getattr(getattr(self.planner, "config", None), "max_expansions", None)
        if base is None:
            return self.planner.plan(pose, self.cfg.plan_budget_s)
        self.log.write("safe_stop", pose=list(pose), why="no plan from the measured pose and no collision-free "
                       "primitive of the last plan: the robot stays stopped while a larger search runs")
        result = self.planner.plan(pose, 5 * self.cfg.plan_budget_s, max_expansions=16 * base, exact_start=True)
        self._log_plan(result, pose, time.monotonic() - t0, "last resort")
        self._fine = None
        fine = getattr(self.planner, "fine_planner", None)
        if not result.success and fine is not None and "for any motion" not in getattr(result, "detail", ""):
            # the same search with a third of the collision slack: a drift off a marginal passage can
            # leave the robot where the default margins close every way on (a proof for any motion
            # closes it for this one too, so that is not tried)
            t1 = time.monotonic()
            planner = fine()
            result = planner.plan(pose, self.cfg.fine_budget_s, max_expansions=16 * base, exact_start=True)
            self._log_plan(result, pose, time.monotonic() - t1, "last resort, fine margins")
            if result.success and result.primitives:
                self._fine, self._fine_left = planner, self.cfg.fine_hold
                self.log.write("fine_margins", step="start", hold=self.cfg.fine_hold)
        self._parts["plan_s"] = self._parts.get("plan_s", 0.0) + time.monotonic() - t0
        return result

    def _fallback(self, pose: PoseReading, last_plan: list[str], next_index: int) -> str | None:
        """The next primitive of the last plan, only when its motion from the measured pose is
        collision-free (the planner's own conservative check)."""
        owner = self._owner  # the planner that made the plan, with its own margins
        if next_index >= len(last_plan) or not hasattr(owner, "checker"):
            return None
        name = last_plan[next_index]
        x, y, th = pose.pose
        try:
            k = owner.motions.names.index(name)
            free = bool(owner.checker.motions_free(np.array([x]), np.array([y]), np.array([th]), owner.swept)[0, k])
        except (ValueError, IndexError):
            return None
        if not free:
            self.log.write("fallback", name=name, index=next_index, used=False,
                           why="blocked from the measured pose")
            return None
        return name

    # ------------------------------------------------------------------ loops
    def run(self) -> Outcome:
        t_start = self.clock.now()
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
        history: list[float] = []  # distance to the goal after each primitive (progress watch)
        widen = 1
        while True:
            if self._at_goal(pose):
                return self._end(self.collisions == 0, "goal reached", "goal", pose)
            if self.executed >= self.cfg.max_primitives:
                return self._end(False, f"primitive limit ({self.cfg.max_primitives}) reached", "limit", pose)
            history.append(self.distance_to_goal(pose.pose))
            w = self.cfg.progress_window
            if len(history) > w and min(history[-w:]) > min(history[:-w]) - self.cfg.progress_min_m:
                widen = min(widen * 4, 64)
                self.log.write("progress", window=w, best_m=min(history), recent_best_m=min(history[-w:]), widen=widen)
                history = history[-1:]
            result = self.plan(pose.pose, first, widen)
            if first and not result.success:
                why = reason_text(result)
                what = "the goal is proven unreachable" if proven_unreachable(result) else "no plan"
                return self._end(False, f"planning failed ({why}): {what}; {getattr(result, 'detail', '')}".rstrip("; "),
                                 "planning", pose)
            first = False
            widen = 1 if widen == 1 else max(1, widen // 2)
            self._next_risk = None  # a fallback step has no estimate of its own
            if result.success and result.primitives:
                last_plan, next_index = list(result.primitives), 1
                name = last_plan[0]
                self._next_risk = getattr(result, "risk_first", None)
            else:
                name = self._fallback(pose, last_plan, next_index)
                if name is None:
                    # safe stop (nothing moves while planning) and one more search with a larger budget,
                    # first motions judged by exact geometry
                    result = self._last_resort(pose.pose)
                    if not (result.success and result.primitives):
                        why = reason_text(result)
                        return self._end(False, f"planning failed ({why}) and no collision-free primitive of an earlier "
                                         "plan is left", "planning", pose)
                    last_plan, next_index = list(result.primitives), 1
                    name = last_plan[0]
                    self._next_risk = getattr(result, "risk_first", None)
                else:
                    next_index += 1
                    self.log.write("fallback", name=name, index=next_index - 1, used=True,
                                   plan_reason=reason_text(result))
            ok, why, status = self.run_primitive(name, pose)
            if not ok:
                if not self._recoverable(status):
                    return self._end(False, why, "strut", pose)
                back, end_reason = self.recover(why)
                if back is None:
                    return self._end(False, end_reason or why, "strut", pose)
                pose = back  # re-plan from where the robot is now
                last_plan, next_index = [], 0
                continue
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
        todo = list(result.primitives)
        while todo:
            name = todo[0]
            if self.executed >= self.cfg.max_primitives:
                return self._end(False, f"primitive limit ({self.cfg.max_primitives}) reached", "limit", last)
            ok, why, status = self.run_primitive(name, last)
            if not ok:
                if not self._recoverable(status):
                    return self._end(False, why, "strut", last)
                back, end_reason = self.recover(why)  # no re-plan in open loop: the same primitive again
                if back is None:
                    return self._end(False, end_reason or why, "strut", last)
                last = back
                continue
            todo.pop(0)
            after, end = self._after_primitive(last)
            if end is not None:
                return end
            last = after or last
        final = self.fresh_pose(self._rest_t or self.clock.now())
        if final is None:
            return self._end(False, "no valid pose at the end of the open-loop plan", "pose", last)
        ok = self._at_goal(final) and self.collisions == 0
        return self._end(ok, "goal reached" if ok else "plan executed; ended short of the goal", "open-loop-done",
                         final)
