"""Obstacle contact in the SIL plant, judged on the robot's actual floor outline.

The outline at a pose is the convex hull of the six end caps of the robot resting on its ground
face (render.resting.endcaps_at_pose, the authors' simulated shapes), each cap grown by its sphere
radius (robot_3bar.json end_caps.sphere_radius_m). The planner plans with a larger footprint (the
union over all primitives' start and end shapes, planner.footprint), which is its safety margin.
"""
from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull
from tensegrity_base.render.resting import endcaps_at_pose

CAP_RADIUS_M = 0.0175
_CIRCLE = np.array([[math.cos(a), math.sin(a)] for a in np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)])


@functools.lru_cache(maxsize=16)
def _outline_at_origin(face: str) -> np.ndarray:
    """Outline (N, 2) for pose (0, 0, 0) on `face`, counter-clockwise."""
    caps = endcaps_at_pose(0.0, 0.0, 0.0, tuple(int(c) for c in face.split(",")))
    pts = (caps[:, None, :2] + CAP_RADIUS_M * _CIRCLE[None, :, :]).reshape(-1, 2)
    hull = ConvexHull(pts)
    return pts[hull.vertices]


def outline(pose: tuple[float, float, float], face: str) -> np.ndarray:
    """World outline (N, 2) of the robot at `pose` (x m, y m, heading rad) on `face`."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return _outline_at_origin(face) @ np.array([[c, s], [-s, c]]) + np.array(pose[:2])


def contact(course: Any, pose: tuple[float, float, float], face: str) -> bool:
    """True when the robot at `pose` on `face` touches an obstacle or leaves the course boundary
    (contact_kind says which)."""
    return bool(course.polygon_collides(outline(pose, face)))


def contact_kind(course: Any, pose: tuple[float, float, float], face: str) -> str | None:
    """What the robot at `pose` on `face` touches: "boundary" (its outline leaves the course
    boundary), "obstacle", or None."""
    poly = outline(pose, face)
    b = course.boundary
    if (poly[:, 0].min() < b.xmin or poly[:, 0].max() > b.xmax
            or poly[:, 1].min() < b.ymin or poly[:, 1].max() > b.ymax):
        return "boundary"
    return "obstacle" if course.polygon_collides(poly) else None
