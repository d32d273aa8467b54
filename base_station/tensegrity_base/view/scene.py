"""Run-log records as Foxglove's well-known message types (foxglove-sdk's `foxglove.messages`).

World frame "world" is the course frame (x, y on the floor, z up, metres); the robot's frame
"robot" sits at the measured pose (x, y, heading); "robot_truth" at the SIL plant's true pose.
"""
from __future__ import annotations

import math
from typing import Any

from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    PoseInFrame,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)

WORLD = "world"
# End-cap colours of the robot (caps 0..5 in pairs per rod), as the renderer paints them.
CAP_RGB = [(0.85, 0.15, 0.15), (0.85, 0.15, 0.15), (0.15, 0.6, 0.2), (0.15, 0.6, 0.2),
           (0.15, 0.3, 0.85), (0.15, 0.3, 0.85)]
CAP_RADIUS_M = 0.0175
OBSTACLE_HEIGHT_M = 0.3


def stamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def yaw_quat(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _color(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=r, g=g, b=b, a=a)


def pose_transform(ns: int, pose: list[float], child: str = "robot") -> FrameTransform:
    x, y, h = pose
    return FrameTransform(timestamp=stamp(ns), parent_frame_id=WORLD, child_frame_id=child,
                          translation=Vector3(x=float(x), y=float(y), z=0.0), rotation=yaw_quat(float(h)))


def pose_in_frame(ns: int, pose: list[float]) -> PoseInFrame:
    x, y, h = pose
    return PoseInFrame(timestamp=stamp(ns), frame_id=WORLD,
                       pose=Pose(position=Vector3(x=float(x), y=float(y), z=0.0), orientation=yaw_quat(float(h))))


def course_scene(ns: int, course: dict[str, Any]) -> SceneUpdate:
    """Boundary (line loop), obstacles (boxes, cylinders), start and goal circle of a course.json."""
    entities = []
    b = course.get("boundary") or {}
    if b:
        pts = [Point3(x=float(x), y=float(y), z=0.0) for x, y in
               ((b["xmin"], b["ymin"]), (b["xmax"], b["ymin"]), (b["xmax"], b["ymax"]), (b["xmin"], b["ymax"]))]
        entities.append(SceneEntity(timestamp=stamp(ns), frame_id=WORLD, id="boundary", lines=[LinePrimitive(
            type=LinePrimitiveLineType.LineLoop, thickness=0.02, points=pts, color=_color(0.1, 0.1, 0.1))]))
    cubes, cylinders = [], []
    grey = _color(0.55, 0.55, 0.55)
    for ob in course.get("obstacles", []):
        cx, cy = (float(v) for v in ob["center"])
        centre = Vector3(x=cx, y=cy, z=OBSTACLE_HEIGHT_M / 2)
        if ob.get("type") == "circle":
            d = 2 * float(ob["radius"])
            cylinders.append(CylinderPrimitive(pose=Pose(position=centre, orientation=yaw_quat(0.0)),
                                               size=Vector3(x=d, y=d, z=OBSTACLE_HEIGHT_M), bottom_scale=1.0,
                                               top_scale=1.0, color=grey))
        else:
            w, h = (float(v) for v in ob["size"])
            cubes.append(CubePrimitive(pose=Pose(position=centre, orientation=yaw_quat(float(ob.get("yaw", 0.0)))),
                                       size=Vector3(x=w, y=h, z=OBSTACLE_HEIGHT_M), color=grey))
    entities.append(SceneEntity(timestamp=stamp(ns), frame_id=WORLD, id="obstacles", cubes=cubes,
                                cylinders=cylinders))
    goal = course.get("goal") or {}
    if goal:
        gx, gy = (float(v) for v in goal["position"])
        d = 2 * float(goal.get("tolerance", 0.33))
        entities.append(SceneEntity(timestamp=stamp(ns), frame_id=WORLD, id="goal", cylinders=[CylinderPrimitive(
            pose=Pose(position=Vector3(x=gx, y=gy, z=0.005), orientation=yaw_quat(0.0)),
            size=Vector3(x=d, y=d, z=0.01), bottom_scale=1.0, top_scale=1.0, color=_color(0.1, 0.7, 0.2, 0.35))]))
    return SceneUpdate(entities=entities)


def plan_scene(ns: int, poses: list[list[float]], success: bool) -> SceneUpdate:
    """The plan's poses as one line strip (entity "plan", replaced by each new plan)."""
    pts = [Point3(x=float(p[0]), y=float(p[1]), z=0.01) for p in poses]
    color = _color(0.12, 0.47, 0.71) if success else _color(0.8, 0.4, 0.0)
    return SceneUpdate(entities=[SceneEntity(timestamp=stamp(ns), frame_id=WORLD, id="plan", lines=[LinePrimitive(
        type=LinePrimitiveLineType.LineStrip, thickness=0.015, points=pts, color=color)])])


def endcaps_scene(ns: int, caps: list[list[float]]) -> SceneUpdate:
    """Six end caps (spheres) and the three rods (cap 2k to cap 2k+1) in the world frame."""
    spheres = [SpherePrimitive(pose=Pose(position=Vector3(x=float(c[0]), y=float(c[1]), z=float(c[2])),
                                         orientation=yaw_quat(0.0)),
                               size=Vector3(x=2 * CAP_RADIUS_M, y=2 * CAP_RADIUS_M, z=2 * CAP_RADIUS_M),
                               color=_color(*CAP_RGB[i])) for i, c in enumerate(caps)]
    rods = LinePrimitive(type=LinePrimitiveLineType.LineList, thickness=0.01,
                         points=[Point3(x=float(c[0]), y=float(c[1]), z=float(c[2])) for c in caps],
                         color=_color(0.3, 0.3, 0.3))
    return SceneUpdate(entities=[SceneEntity(timestamp=stamp(ns), frame_id=WORLD, id="endcaps", spheres=spheres,
                                             lines=[rods])])
