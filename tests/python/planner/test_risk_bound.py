"""The contact-risk estimate follows sampled executions, the chance constraint keeps a plan's
estimated risk within its bound where a wider margin exists, imported tables carry Table II's
covariance, and the paper's end-points-only check is a labelled option that misses collisions."""
from __future__ import annotations

import math

import numpy as np
import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.planner import Planner, PlannerConfig
from tensegrity_base.planner.collision import EndpointOnlyChecker
from tensegrity_base.planner.library import TABLE_II_COV, TABLE_II_SIGMA_TH_RAD, TABLE_II_SIGMA_XY_M
from tensegrity_base.planner.motion import compose
from tensegrity_base.planner.risk import footprint_clearances, pose_contact_chance


def box(cx, cy, sx, sy):
    return {"type": "box", "center": [cx, cy], "size": [sx, sy], "yaw": 0.0}


def course(obstacles):
    return course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 1.6},
                             "obstacles": obstacles, "start": [0.4, 0.8, 0.0],
                             "goal": {"position": [2.6, 0.8], "tolerance": 0.1}}, "test")


def gap_course(gap):
    lo, hi = 0.8 - gap / 2, 0.8 + gap / 2
    return course([box(1.5, lo / 2, 0.1, lo), box(1.5, (1.6 + hi) / 2, 0.1, 1.6 - hi)])


@pytest.mark.parametrize("pose", [(1.5, 0.88, 0.5), (1.5, 0.90, 0.5), (1.5, 0.90, 0.0), (1.5, 0.88, 0.0)])
def test_the_estimate_follows_sampled_executions_and_leans_safe(library, pose):
    c = course([box(1.5, 1.2, 1.0, 0.2)])  # a wall above the robot
    planner = Planner(library, c)
    pose = np.array(pose)
    assert 0.0 < footprint_clearances(planner, pose[None])[0] < 0.06
    cov = np.asarray(TABLE_II_COV)
    p = pose_contact_chance(planner, pose, cov)
    errors = np.random.default_rng(1).multivariate_normal(np.zeros(3), cov, size=3000)
    counted = np.mean([c.contains_collision(pose + e, planner.footprint) for e in errors])
    assert counted > 0.0005
    # first order within a factor 1.3 below; an edge facing the wall counts both ends (up to 2.5x above)
    assert counted / 1.3 <= p <= 2.5 * counted + 0.002


def test_the_chance_constraint_widens_the_margin_where_there_is_room(library):
    c = gap_course(0.45)  # 6 cm a side for a robot 0.33 m across
    loose = Planner(library, c, PlannerConfig(risk_bound=0.0)).plan()
    bounded = Planner(library, c, PlannerConfig(risk_bound=0.01)).plan()
    assert loose.success and bounded.success
    assert loose.risk > 0.01 and loose.risk_bounded is None and loose.margin_m == 0.0
    assert bounded.risk <= 0.01 and bounded.risk_bounded and bounded.margin_m > 0
    assert bounded.min_clearance_m > loose.min_clearance_m
    assert "risk bound" in bounded.detail
    # where no margin fits, the plan stays, marked as over the bound (success does not depend on it)
    tight = Planner(library, gap_course(0.42), PlannerConfig(risk_bound=0.01)).plan()
    assert tight.success and tight.risk > 0.01 and tight.risk_bounded is False
    assert 0.0 <= tight.risk_first <= tight.risk


def test_imported_tables_carry_the_table_ii_covariance(library):
    # mean error 2 cm (2-D, Rayleigh) and 4.72 deg (half-normal) -> per-axis sigmas
    assert TABLE_II_SIGMA_XY_M == pytest.approx(0.020 / math.sqrt(math.pi / 2))
    assert TABLE_II_SIGMA_TH_RAD == pytest.approx(math.radians(4.72) / math.sqrt(2 / math.pi))
    for p in library.primitives:
        assert np.allclose(p.cov, TABLE_II_COV)
    assert "Table II" in library.source["params"]["covariance"]


def test_the_end_points_only_check_is_a_labelled_option_that_judges_end_poses_only(library):
    c = course([{"type": "circle", "center": [1.5, 0.8], "radius": 0.02}, box(0.8, 0.4, 0.2, 0.2)])
    planner = Planner(library, c)
    loose = Planner(library, c, PlannerConfig(endpoint_check_only=True))
    assert PlannerConfig().endpoint_check_only is False and not isinstance(planner.checker, EndpointOnlyChecker)
    assert isinstance(loose.checker, EndpointOnlyChecker)
    rng = np.random.default_rng(0)
    n = 3000
    x, y, th = rng.uniform(0.9, 2.1, n), rng.uniform(0.3, 1.3, n), rng.uniform(-math.pi, math.pi, n)
    start_free = planner.checker.poses_free(np.stack([x, y, th], axis=1))
    x, y, th = x[start_free], y[start_free], th[start_free]
    strict = planner.checker.motions_free(x, y, th, planner.swept)
    endpoints = loose.checker.motions_free(x, y, th, loose.swept)
    assert (endpoints != strict).any()  # a different test, not the same one renamed
    # what it calls free has a clear end pose by exact geometry, whatever the motion sweeps
    for b, k in np.argwhere(endpoints)[::50]:
        end = compose(np.array([x[b], y[b], th[b]]), library.primitives[k].mean)
        assert not c.contains_collision(end, planner.footprint)
    # and it is the end pose alone: a blocked end pose blocks the primitive however free its start
    for b, k in np.argwhere(~endpoints)[::50]:
        end = compose(np.array([x[b], y[b], th[b]]), library.primitives[k].mean)
        assert not loose.checker.pose_free(end)
