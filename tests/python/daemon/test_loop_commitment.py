"""The navigation loop's fallback is collision-checked from the measured pose; boundary exits are
named as such; a failed first plan is retried and ends the run only when the goal is proven unreachable."""
from __future__ import annotations

import math
from types import SimpleNamespace

from tensegrity_base.course import course_from_dict
from tensegrity_base.daemon.loop import LoopConfig, Navigator, proven_unreachable
from tensegrity_base.daemon.pose_source import PoseReading
from tensegrity_base.data_files import reference_file
from tensegrity_base.planner import FailureReason, Planner, PlanResult
from tensegrity_base.planner.library import load_library
from tensegrity_base.sil.contact import contact_kind


def _course(obstacles=()):
    return course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 1.6},
                             "obstacles": list(obstacles), "start": [0.3, 0.8, 0.0],
                             "goal": {"position": [3.7, 0.8], "tolerance": 0.33}}, "test")


class _Log:
    def __init__(self):
        self.records = []

    def write(self, kind, **fields):
        self.records.append({"kind": kind, **fields})


def _navigator(course, planner):
    lib = planner.library
    nav = Navigator(course, lib, planner, SimpleNamespace(reboots={}), None, _Log(), LoopConfig())
    return nav


def _reading(pose):
    return PoseReading(t=0.0, valid=True, pose=pose)


def test_fallback_runs_the_next_primitive_only_when_it_is_free_from_the_measured_pose():
    lib = load_library(reference_file("primitive_tables.json"))
    wall = {"type": "box", "center": [1.0, 0.8], "size": [0.1, 1.6], "yaw": 0.0}
    course = _course([wall])
    planner = Planner(lib, course)
    nav = _navigator(course, planner)
    # facing the wall 0.3 m away: a roll would hit it, so the stale plan's roll is refused
    assert nav._fallback(_reading((0.62, 0.8, 0.0)), ["roll_140_120", "roll_140_120"], 1) is None
    assert nav.log.records[-1]["why"] == "blocked from the measured pose"
    # in the open the same primitive is taken
    assert nav._fallback(_reading((0.3, 0.8, 0.0)), ["roll_140_120", "roll_140_120"], 1) == "roll_140_120"
    # nothing left of the plan: no fallback
    assert nav._fallback(_reading((0.3, 0.8, math.pi)), ["roll_140_120"], 1) is None


def test_first_plan_is_retried_with_a_growing_budget_until_proven():
    calls = []

    class Flaky:
        config = SimpleNamespace(max_expansions=100)

        def plan(self, pose, budget_s, max_expansions=None):
            calls.append(max_expansions)
            if len(calls) < 3:
                return PlanResult(False, FailureReason.BUDGET_EXCEEDED)
            return PlanResult(True, FailureReason.NONE, primitives=["cw"], poses=[pose, pose])

    lib = load_library(reference_file("primitive_tables.json"))
    nav = Navigator(_course(), lib, Flaky(), SimpleNamespace(reboots={}), None, _Log(), LoopConfig())
    result = nav.plan((0.3, 0.8, 0.0), first=True)
    assert result.success and calls == [100, 800, 6400]
    calls.clear()

    class Proven(Flaky):
        def plan(self, pose, budget_s, max_expansions=None):
            calls.append(max_expansions)
            return PlanResult(False, FailureReason.GOAL_UNREACHABLE, detail="no path: all 10 lattice cells")

    nav = Navigator(_course(), lib, Proven(), SimpleNamespace(reboots={}), None, _Log(), LoopConfig())
    result = nav.plan((0.3, 0.8, 0.0), first=True)
    assert not result.success and proven_unreachable(result) and calls == [100]


def test_contact_kind_tells_the_boundary_from_an_obstacle():
    course = _course([{"type": "box", "center": [2.0, 0.8], "size": [0.4, 0.27], "yaw": 0.0}])
    assert contact_kind(course, (0.05, 0.8, 0.0), "0,2,5") == "boundary"
    assert contact_kind(course, (2.0, 0.8, 0.0), "0,2,5") == "obstacle"
    assert contact_kind(course, (1.0, 0.8, 0.0), "0,2,5") is None


def test_a_fine_margin_plan_is_followed_without_running_the_large_searches_again():
    # a gap 4 cm wider than the robot: only the fine margins pass it (tests/python/planner/test_fine_margins.py)
    lib = load_library(reference_file("primitive_tables.json"))
    lo, hi = 0.8 - 0.185, 0.8 + 0.185
    course = course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 1.6},
                               "obstacles": [{"type": "box", "center": [1.5, lo / 2], "size": [0.1, lo], "yaw": 0.0},
                                             {"type": "box", "center": [1.5, (1.6 + hi) / 2], "size": [0.1, 1.6 - hi],
                                              "yaw": 0.0}],
                               "start": [0.4, 0.8, 0.0], "goal": {"position": [2.6, 0.8], "tolerance": 0.1}}, "gap")
    planner = Planner(lib, course)
    nav = _navigator(course, planner)
    first = nav._last_resort(course.start)
    assert first.success
    stages = [r.get("stage") for r in nav.log.records if r["kind"] == "plan"]
    assert stages == ["last resort", "last resort, fine margins"]
    assert any(r["kind"] == "safe_stop" for r in nav.log.records)
    assert nav._owner is planner.fine_planner()
    # after the first primitive (as predicted), the loop tracks the fine plan: no flood, no last resort
    nav.log.records.clear()
    nxt = nav.plan(tuple(first.poses[1]), first=False)
    assert nxt.success and nxt.primitives
    stages = [r.get("stage") for r in nav.log.records if r["kind"] == "plan"]
    assert stages == ["fresh, default margins beside a fine plan", "tracked, fine margins"]
    assert nav._fine_left == nav.cfg.fine_hold - 1
    # the stale-plan fallback is judged with the margins of the planner that made the plan
    k = nxt.primitives[0]
    assert nav._fallback(_reading(tuple(first.poses[1])), [first.primitives[0], k], 1) == k
