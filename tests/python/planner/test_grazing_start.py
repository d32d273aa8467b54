"""A measured start whose planning footprint pokes a few mm over the boundary (the robot itself
touches nothing) still gets a plan from the loop's last resort, by a first motion whose way is clear
for the robot's cap hull and whose end is clear for the planning footprint."""
from __future__ import annotations

from tensegrity_base.course import course_from_dict
from tensegrity_base.planner import FailureReason, Planner
from tensegrity_base.planner.footprint import named_footprint


def test_a_start_two_mm_over_the_boundary_for_the_planning_footprint_can_still_move(library, plan_is_valid):
    course = course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 1.6},
                               "obstacles": [{"type": "box", "center": [2.0, 0.4], "size": [0.4, 0.27], "yaw": 0.0}],
                               "start": [0.3, 0.8, 0.0], "goal": {"position": [3.7, 0.8], "tolerance": 0.33}}, "edge")
    planner = Planner(library, course)
    top = float(planner.footprint.polygon[:, 1].max())
    start = (1.23, 1.6 - top + 0.002, 0.0)  # as measured in a SIL run (course003, seed 1)
    assert course.contains_collision(start, planner.footprint)
    assert not course.contains_collision(start, named_footprint("caps"))
    assert planner.plan(start).reason is FailureReason.START_IN_COLLISION  # the ordinary search refuses it
    r = planner.plan(start, exact_start=True)  # the loop's last resort
    assert r.success and r.primitives
    assert not course.contains_collision(r.poses[1], planner.footprint)
    # from the end of that first motion on, the plan is valid for the planning footprint
    rest = type(r)(True, r.reason, r.primitives[1:], r.poses[1:])
    plan_is_valid(course, library, rest, planner.footprint, 0.33)


def test_a_start_where_the_cap_hull_itself_touches_stays_refused(library):
    course = course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 1.6},
                               "obstacles": [], "start": [0.3, 0.8, 0.0],
                               "goal": {"position": [3.7, 0.8], "tolerance": 0.33}}, "edge")
    planner = Planner(library, course)
    top = float(named_footprint("caps").polygon[:, 1].max())
    r = planner.plan((1.23, 1.6 - top + 0.002, 0.0), exact_start=True)
    assert not r.success and r.reason is FailureReason.START_IN_COLLISION
