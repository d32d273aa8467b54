"""Re-planning from a measured pose reuses the grids and heuristic and returns valid paths."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from tensegrity_base.course import load_course
from tensegrity_base.planner import Planner, PlannerConfig
from tensegrity_base.planner.motion import compose

DEFAULT = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "default_course.yaml"


def _after_first_primitive(library, result, dxy=(0.015, -0.012), dth=0.082):
    # one primitive's noise (paper Table II, flat ground: about 2 cm and 4.7 degrees = 0.082 rad)
    pose = compose(np.asarray(result.poses[0]), np.asarray(library.by_name(result.primitives[0]).mean))
    return pose + np.array([dxy[0], dxy[1], dth])


def test_replan_from_a_noisy_pose_is_valid_and_reuses_the_setup(plan_is_valid, library):
    c = load_course(DEFAULT)
    for repair in (True, False):
        planner = Planner(library, c, PlannerConfig(replan_repair=repair))
        first = planner.plan()
        assert first.success and first.setup_time_s > 0
        heuristic, grid = planner.heuristic, planner.checker.grid
        measured = _after_first_primitive(library, first)
        again = planner.replan(measured)
        assert planner.heuristic is heuristic and planner.checker.grid is grid
        assert again.setup_time_s == 0.0
        np.testing.assert_allclose(again.poses[0], measured)
        plan_is_valid(c, library, again, planner.footprint, c.goal_tolerance)


def test_repeated_replans_walk_the_robot_to_the_goal(plan_is_valid, library):
    # closed loop on predictions with zero-mean execution noise (1 cm, 2 degrees per primitive,
    # seeded): after every primitive the planner re-plans from the noisy pose and reaches the goal
    c = load_course(DEFAULT)
    planner = Planner(library, c)
    result = planner.plan()
    rng = np.random.default_rng(3)
    for _ in range(80):
        if len(result.primitives) == 0:
            break
        pose = _after_first_primitive(library, result, rng.normal(0.0, 0.01, 2), rng.normal(0.0, math.radians(2.0)))
        assert not planner.course.contains_collision(pose, planner.footprint)
        result = planner.replan(pose)
        assert result.success
        plan_is_valid(c, library, result, planner.footprint, c.goal_tolerance)
    assert len(result.primitives) == 0
    assert math.hypot(result.poses[-1][0] - c.goal[0], result.poses[-1][1] - c.goal[1]) <= c.goal_tolerance
