"""A safety margin for planning: the course the planner sees has every obstacle grown and the
boundary shrunk by `margin_m` (like Nav2's inflation layer), while obstacle contact is still judged
on the real course. The primitives land with a spread (Table II: about 2 cm and 5 degrees per
primitive), so a plan that grazes an obstacle would touch it about half the time."""
from __future__ import annotations

from dataclasses import replace

from tensegrity_base.course import Boundary, Box, Circle, Course
from tensegrity_base.errors import InputError


def inflate(course: Course, margin_m: float) -> Course:
    """`course` with obstacles grown by `margin_m` on every side and the boundary shrunk by it."""
    if margin_m < 0:
        raise InputError(f"planning margin must be >= 0 m, got {margin_m}")
    if margin_m == 0:
        return course
    b = course.boundary
    if b.xmax - b.xmin <= 2 * margin_m or b.ymax - b.ymin <= 2 * margin_m:
        raise InputError(f"planning margin {margin_m} m leaves no room inside the course boundary")
    obstacles = []
    for o in course.obstacles:
        if isinstance(o, Box):
            obstacles.append(Box(o.center, (o.size[0] + 2 * margin_m, o.size[1] + 2 * margin_m), o.yaw))
        elif isinstance(o, Circle):
            obstacles.append(Circle(o.center, o.radius + margin_m))
        else:
            raise InputError(f"planning margin: obstacle type {type(o).__name__} is not supported")
    boundary = Boundary(b.xmin + margin_m, b.xmax - margin_m, b.ymin + margin_m, b.ymax - margin_m)
    return replace(course, boundary=boundary, obstacles=tuple(obstacles))
