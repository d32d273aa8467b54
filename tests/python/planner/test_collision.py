"""Footprints and the grid collision checker against exact geometry."""
from __future__ import annotations

import json

import numpy as np
import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.planner.collision import CollisionChecker
from tensegrity_base.planner.footprint import _edge_distance, named_footprint

COURSE = course_from_dict({
    "version": 1, "boundary": {"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 2},
    "obstacles": [{"type": "box", "center": [1.0, 1.0], "size": [0.4, 0.27], "yaw": 0.6},
                  {"type": "box", "center": [2.0, 0.5], "size": [0.4, 0.27], "yaw": 0.0},
                  {"type": "circle", "center": [2.1, 1.5], "radius": 0.05}],
    "start": [0.3, 0.3, 0.0], "goal": {"position": [2.7, 1.7], "tolerance": 0.1}}, "test")


@pytest.mark.parametrize("name", ["reference", "rectangle"])
def test_footprint_covers_the_published_rectangle_and_its_discs_cover_the_polygon(reference_dir, name):
    robot = json.loads((reference_dir / "robot_3bar.json").read_text())
    length, width = robot["published_planner_defaults"]["robot_footprint_rectangle_m"]  # 0.33 x 0.15
    fp = named_footprint(name)
    # 0.33 m along the principal axis = the planner's y; 0.15 m along the rolling direction x
    corners = np.array([[width / 2, length / 2], [-width / 2, length / 2], [-width / 2, -length / 2],
                        [width / 2, -length / 2]])
    assert np.all(_edge_distance(corners, fp.polygon) >= -1e-9)
    pts = np.random.default_rng(1).uniform(-0.25, 0.25, (20000, 2))
    inside = pts[_edge_distance(pts, fp.polygon) >= 0]
    d = np.hypot(inside[:, None, 0] - fp.disc_centers[None, :, 0], inside[:, None, 1] - fp.disc_centers[None, :, 1])
    assert np.all(np.any(d <= fp.disc_radii[None, :], axis=1))
    d = np.hypot(inside[:, None, 0] - fp.coarse_centers[None, :, 0], inside[:, None, 1] - fp.coarse_centers[None, :, 1])
    assert np.all(np.any(d <= fp.coarse_radii[None, :], axis=1))
    assert 0 < fp.inscribed_radius < fp.circumscribed_radius


def test_reference_footprint_is_the_end_cap_hull():
    # end caps span about 0.30 m along the rolling direction (wider than the paper's 0.15 m)
    fp = named_footprint("reference")
    extent = fp.polygon.max(axis=0) - fp.polygon.min(axis=0)
    assert 0.26 < extent[0] < 0.34 and extent[1] == pytest.approx(0.33, abs=0.01)


@pytest.mark.parametrize("name", ["reference", "rectangle"])
def test_checker_is_conservative_and_not_wildly_so(name):
    fp = named_footprint(name)
    checker = CollisionChecker(COURSE, fp, 0.01, 0.03)
    rng = np.random.default_rng(5)
    poses = np.column_stack([rng.uniform(0, 3, 4000), rng.uniform(0, 2, 4000), rng.uniform(-np.pi, np.pi, 4000)])
    free = checker.poses_free(poses)
    exact = np.array([COURSE.contains_collision(p, fp) for p in poses])
    assert not np.any(free & exact), "a pose reported free collides by exact geometry"
    # poses whose footprint clears everything by more than the documented margins are reported free
    clearance = np.array([COURSE.obstacle_distance(fp.world_polygon(p)).min() for p in poses])
    roomy = np.array([
        not COURSE.contains_collision(p, fp) and _min_clearance(COURSE, fp, p) > 0.06 for p in poses])
    assert roomy.sum() > 500
    assert np.all(free[roomy])
    assert clearance.shape == (4000,)


def _min_clearance(course, fp, pose):
    # clearance of the footprint polygon: distance of its vertices and edge samples to obstacles
    poly = fp.world_polygon(pose)
    t = np.linspace(0, 1, 12, endpoint=False)
    edges = (poly[:, None, :] + t[None, :, None] * (np.roll(poly, -1, axis=0) - poly)[:, None, :]).reshape(-1, 2)
    d = course.obstacle_distance(edges).min()
    for o in course.obstacles:  # an obstacle inside the polygon has no distance to its edges
        if hasattr(o, "radius") and _edge_distance(np.asarray([o.center]), poly)[0] > 0:
            return 0.0
    return float(d)


def test_small_circle_inside_the_footprint_is_found():
    fp = named_footprint("reference")
    checker = CollisionChecker(COURSE, fp, 0.01, 0.03)
    assert not checker.pose_free((2.1, 1.5, 0.3))  # 5 cm circle right under the robot's centre
    assert not checker.pose_free((2.1 + 0.1, 1.5, 0.0))  # under one side
    assert checker.pose_free((0.5, 1.6, 0.0))
    assert not checker.pose_free((0.1, 1.0, 0.0))  # through the wall
    assert not checker.poses_free(np.array([[-5.0, 1.0, 0.0]]))[0]  # far outside the grid
