"""The planning margin grows obstacles and shrinks the boundary; contact stays judged on the course."""
import math

import pytest
from tensegrity_base.course import course_from_dict
from tensegrity_base.daemon.margin import inflate
from tensegrity_base.errors import InputError

COURSE = course_from_dict({"version": 1, "boundary": {"xmin": 0, "xmax": 2, "ymin": 0, "ymax": 1},
                           "obstacles": [{"type": "box", "center": [1, 0.5], "size": [0.4, 0.2], "yaw": 0.3},
                                         {"type": "circle", "center": [1.6, 0.3], "radius": 0.1}],
                           "start": [0.3, 0.5, 0], "goal": {"position": [1.8, 0.8], "tolerance": 0.2}})


def test_margin_grows_every_obstacle_and_keeps_start_and_goal():
    grown = inflate(COURSE, 0.05)
    assert grown.obstacles[0].size == pytest.approx((0.5, 0.3)) and grown.obstacles[0].yaw == 0.3
    assert grown.obstacles[1].radius == pytest.approx(0.15)
    assert grown.boundary.xmin == pytest.approx(0.05) and grown.boundary.ymax == pytest.approx(0.95)
    assert grown.start == COURSE.start and grown.goal == COURSE.goal
    # a point 3 cm outside the box's long side is free on the course but blocked for the planner
    p = [[1.0 - 0.13 * math.sin(0.3), 0.5 + 0.13 * math.cos(0.3)]]
    assert COURSE.obstacle_distance(p)[0] == pytest.approx(0.03)
    assert grown.obstacle_distance(p)[0] == 0.0
    assert inflate(COURSE, 0.0) is COURSE


def test_a_margin_that_leaves_no_room_is_refused():
    with pytest.raises(InputError, match="no room"):
        inflate(COURSE, 0.6)
    with pytest.raises(InputError, match=">= 0"):
        inflate(COURSE, -0.1)
