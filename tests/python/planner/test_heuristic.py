"""Obstacle heuristic (grid Dijkstra) and the primitive-aware free-space table."""
from __future__ import annotations

import math

import numpy as np
import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.planner.collision import ClearanceGrid
from tensegrity_base.planner.footprint import named_footprint
from tensegrity_base.planner.heuristic import ObstacleHeuristic
from tensegrity_base.planner.motion import MotionTable
from tensegrity_base.planner.primitive_heuristic import PrimitiveCostTable


def _course(obstacles):
    return course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 2},
                             "obstacles": obstacles, "start": [0.4, 1.0, 0.0],
                             "goal": {"position": [3.6, 1.0], "tolerance": 0.1}}, "h")


def _heuristic(course, inscribed=0.131):
    grid = ClearanceGrid.build(course, 0.01, 0.5)
    return ObstacleHeuristic(grid, course.boundary, course.goal, course.goal_tolerance, inscribed, 0.05)


def test_free_space_distance_is_close_to_euclidean_and_never_far_above():
    h = _heuristic(_course([]))
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0.3, 3.7, 300), rng.uniform(0.3, 1.7, 300)
    d = h.lookup(x, y)
    euclid = np.maximum(np.hypot(x - 3.6, y - 1.0) - 0.1, 0)
    assert np.all(d <= euclid * 1.09 + 0.05)  # 8-connected metric excess plus a cell
    assert np.all(d >= euclid - 0.1)


def test_wall_makes_the_way_longer_and_a_closed_wall_makes_it_infinite():
    wall_with_gap = [{"type": "box", "center": [2.0, 0.5], "size": [0.1, 1.0], "yaw": 0.0},
                     {"type": "box", "center": [2.0, 1.82], "size": [0.1, 0.36], "yaw": 0.0}]
    h = _heuristic(_course(wall_with_gap))  # gap from y = 1.0 to 1.64 (0.64 m)
    d0 = float(h.lookup(np.array([1.5]), np.array([0.4]))[0])
    assert d0 > math.hypot(3.6 - 1.5, 1.0 - 0.4) + 0.3
    closed = _heuristic(_course([{"type": "box", "center": [2.0, 1.0], "size": [0.1, 2.0], "yaw": 0.0}]))
    assert np.isinf(closed.lookup(np.array([1.0]), np.array([1.0]))[0])


def test_a_gap_just_wider_than_the_inscribed_diameter_stays_open():
    # gap of 0.27 m, robot inscribed radius 0.131 m: must not be closed by the inflation
    gap = [{"type": "box", "center": [2.0, 0.4325], "size": [0.1, 0.865], "yaw": 0.0},
           {"type": "box", "center": [2.0, 1.5675], "size": [0.1, 0.865], "yaw": 0.0}]
    h = _heuristic(_course(gap))
    assert np.isfinite(h.lookup(np.array([1.0]), np.array([1.0]))[0])


def test_primitive_table_charges_for_turning(library):
    fp = named_footprint("reference")
    motions = MotionTable.build(library, fp.circumscribed_radius, 0.03)
    table = PrimitiveCostTable(motions.means, motions.costs, 0.1)
    ahead = float(table.lookup(np.array([1.5]), np.array([0.0]))[0])
    behind = float(table.lookup(np.array([1.5]), np.array([math.pi]))[0])
    left = float(table.lookup(np.array([1.5]), np.array([math.pi / 2]))[0])
    assert 0 < ahead < left < behind + 1e-9
    # never faster than the fastest primitive
    assert ahead >= (1.5 - 0.1) / motions.speed - 1e-6
    assert table.lookup(np.array([0.05]), np.array([2.0]))[0] == pytest.approx(0.0)
    far = float(table.lookup(np.array([6.0]), np.array([0.0]))[0])
    assert far > ahead
