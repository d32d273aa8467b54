"""Known-answer plans on hand-made courses, failure reasons, and dense re-checks of returned paths."""
from __future__ import annotations

import math

import numpy as np
import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.planner import FailureReason, Planner, PlannerConfig
from tensegrity_base.planner.random_courses import rect_set


def course(boundary, obstacles, start, goal, tol=0.1):
    return course_from_dict({"version": 1, "boundary": dict(zip(("xmin", "xmax", "ymin", "ymax"), boundary, strict=True)),
                             "obstacles": obstacles, "start": list(start),
                             "goal": {"position": list(goal), "tolerance": tol}}, "hand-made")


def box(cx, cy, sx, sy, yaw=0.0):
    return {"type": "box", "center": [cx, cy], "size": [sx, sy], "yaw": yaw}


def test_straight_corridor_goes_straight(plan_is_valid, library):
    c = course((0, 4, 0, 0.6), [], (0.4, 0.3, 0.0), (3.6, 0.3), tol=0.15)
    planner = Planner(library, c)
    result = planner.plan()
    plan_is_valid(c, library, result, planner.footprint, 0.15)
    rolls = [p for p in result.primitives if p.startswith("roll")]
    assert len(rolls) >= 0.8 * len(result.primitives)
    assert len(result.primitives) <= 3.05 / 0.16 + 4
    xs = [p[0] for p in result.poses]
    assert all(b > a - 0.05 for a, b in zip(xs, xs[1:], strict=False))


def test_wall_with_one_gap_goes_through_the_gap(plan_is_valid, library):
    c = course((0, 4, 0, 2), [box(2.0, 0.6, 0.1, 1.2), box(2.0, 1.9, 0.1, 0.2)], (0.5, 0.5, 0.0), (3.5, 0.5))
    planner = Planner(library, c)
    result = planner.plan()
    plan_is_valid(c, library, result, planner.footprint, 0.1)
    poses = np.array(result.poses)
    i = int(np.argmax(poses[:, 0] > 2.0))  # first pose beyond the wall
    assert 1.2 < 0.5 * (poses[i - 1, 1] + poses[i, 1]) < 1.8


def test_dead_end_needs_a_turn_around(plan_is_valid, library):
    pocket = [box(2.25, 1.4, 1.5, 0.1), box(2.25, 0.6, 1.5, 0.1), box(3.05, 1.0, 0.1, 0.9)]
    c = course((0, 4, 0, 2), pocket, (2.6, 1.0, 0.0), (0.5, 1.0))
    planner = Planner(library, c)
    result = planner.plan()
    plan_is_valid(c, library, result, planner.footprint, 0.1)
    turns = [p for p in result.primitives if p in ("cw", "ccw")]
    assert len(turns) >= 4  # facing the closed end: about pi to turn before rolling out
    poses = np.array(result.poses)
    assert poses[:, 0].max() < 3.0


def test_unreachable_goals_are_reported(plan_is_valid, library):
    closed = course((0, 4, 0, 2), [box(2.0, 1.0, 0.1, 2.0)], (0.5, 1.0, 0.0), (3.5, 1.0))
    result = Planner(library, closed).plan()
    assert not result.success and result.reason is FailureReason.GOAL_UNREACHABLE
    assert result.states_expanded == 0  # proven by the heuristic grid, no search needed
    # a gap narrower than the robot: the search exhausts the small free space
    narrow = course((0, 2, 0, 1), [box(1.0, 0.25, 0.1, 0.5), box(1.0, 0.9, 0.1, 0.2)], (0.4, 0.5, 0.0), (1.6, 0.5))
    result = Planner(library, narrow, PlannerConfig(budget_s=30.0)).plan()
    assert result.reason is FailureReason.GOAL_UNREACHABLE and result.states_expanded > 0


def test_start_in_collision_and_budget_exceeded(plan_is_valid, library):
    c = course((0, 4, 0, 1.6), [], (0.1, 0.8, 0.0), (3.7, 0.8))
    assert Planner(library, c).plan().reason is FailureReason.START_IN_COLLISION
    c = course((0, 4, 0, 1.6), [], (0.3, 0.8, math.pi), (3.7, 0.8))
    result = Planner(library, c).plan(budget_s=0.0)
    assert result.reason is FailureReason.BUDGET_EXCEEDED and not result.primitives


def test_failure_reasons_round_trip():
    for reason in FailureReason:
        assert FailureReason.parse(reason.value) is reason
    with pytest.raises(ValueError, match="known"):
        FailureReason.parse("lost")


@pytest.mark.parametrize("pruning", ["bins", "radius"])
def test_returned_paths_never_collide_when_densely_rechecked(plan_is_valid, library, pruning):
    courses, _ = rect_set(6, 4, seed=99)
    for c in courses:
        planner = Planner(library, c, PlannerConfig(pruning=pruning))
        result = planner.plan()
        if result.success:
            plan_is_valid(c, library, result, planner.footprint, c.goal_tolerance)


def test_rectangle_footprint_plans_are_valid_for_the_rectangle(plan_is_valid, library):
    courses, _ = rect_set(4, 2, seed=7)
    for c in courses:
        planner = Planner(library, c, PlannerConfig(footprint="rectangle"))
        result = planner.plan()
        assert result.success
        plan_is_valid(c, library, result, planner.footprint, c.goal_tolerance)
