"""Course files: boundary, box and circle obstacles, start pose and goal (format in docs/file_formats.md).

A course is one JSON or YAML file::

    version: 1
    boundary: {xmin: 0.0, xmax: 4.0, ymin: 0.0, ymax: 1.6}
    obstacles:
      - {type: box, center: [1.2, 0.8], size: [0.4, 0.27], yaw: 0.0}
      - {type: circle, center: [2.5, 0.4], radius: 0.15}
    start: [0.3, 0.8, 0.0]                     # x, y, heading (m, m, rad)
    goal: {position: [3.7, 0.8], tolerance: 0.33}

A course set (benchmarks) is a JSON object ``{"set name": [course, ...], ...}``.

Everything is in the world frame (metres, radians). Readers raise
:class:`tensegrity_base.errors.InputError` naming the file and field for anything malformed. The exact
geometry here (distances, polygon against box/circle) is the ground truth the grid-based collision
checker of the planner is tested against, and what a plant uses to detect obstacle contact.
"""
from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tensegrity_base.errors import InputError

COURSE_VERSION = 1


@dataclass(frozen=True)
class Boundary:
    """Axis-aligned rectangle the robot must stay inside (metres)."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    @property
    def size(self) -> tuple[float, float]:
        return (self.xmax - self.xmin, self.ymax - self.ymin)

    def contains(self, x: float, y: float) -> bool:
        return self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax


@dataclass(frozen=True)
class Box:
    """Rectangle of full side lengths ``size`` (m) centred at ``center`` (m), rotated by ``yaw`` (rad)."""

    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        """The four corners in the world, shape (4, 2), counter-clockwise."""
        hx, hy = self.size[0] / 2, self.size[1] / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Euclidean distance (m) from each point (N, 2) to the box; 0 inside. Shape (N,)."""
        d = np.asarray(points, dtype=float) - np.asarray(self.center)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        lx = np.abs(d[..., 0] * c + d[..., 1] * s) - self.size[0] / 2
        ly = np.abs(-d[..., 0] * s + d[..., 1] * c) - self.size[1] / 2
        return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "box", "center": list(self.center), "size": list(self.size), "yaw": self.yaw}


@dataclass(frozen=True)
class Circle:
    """Disc of ``radius`` (m) centred at ``center`` (m)."""

    center: tuple[float, float]
    radius: float

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Euclidean distance (m) from each point (N, 2) to the disc; 0 inside. Shape (N,)."""
        d = np.asarray(points, dtype=float) - np.asarray(self.center)
        return np.maximum(np.hypot(d[..., 0], d[..., 1]) - self.radius, 0.0)

    def to_dict(self) -> dict[str, Any]:
        return {"type": "circle", "center": list(self.center), "radius": self.radius}


Obstacle = Box | Circle


@dataclass(frozen=True)
class Course:
    """One course: boundary, obstacles, start pose (x, y, heading) and goal position with tolerance."""

    boundary: Boundary
    obstacles: tuple[Obstacle, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float
    name: str = ""
    source: str = field(default="<memory>", compare=False)

    # ----------------------------------------------------------------- exact geometry
    def obstacle_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (..., 2) to the nearest obstacle or to the outside of the
        boundary (0 inside an obstacle or outside the boundary). Shape (...,)."""
        p = np.asarray(points, dtype=float)
        b = self.boundary
        d = np.minimum.reduce([p[..., 0] - b.xmin, b.xmax - p[..., 0], p[..., 1] - b.ymin, b.ymax - p[..., 1]])
        d = np.maximum(d, 0.0)
        for obstacle in self.obstacles:
            d = np.minimum(d, obstacle.distance(p))
        return d

    def contains_point(self, x: float, y: float) -> bool:
        """True when (x, y) is inside an obstacle or outside the boundary."""
        return bool(self.obstacle_distance(np.array([x, y])) <= 0.0)

    def polygon_collides(self, polygon: np.ndarray) -> bool:
        """True when the convex polygon (N, 2 world vertices) touches an obstacle or leaves the boundary."""
        poly = np.asarray(polygon, dtype=float)
        b = self.boundary
        if (poly[:, 0].min() < b.xmin or poly[:, 0].max() > b.xmax
                or poly[:, 1].min() < b.ymin or poly[:, 1].max() > b.ymax):
            return True
        for obstacle in self.obstacles:
            if isinstance(obstacle, Box):
                if convex_polygons_overlap(poly, obstacle.corners()):
                    return True
            elif point_polygon_distance(np.asarray(obstacle.center), poly) <= obstacle.radius:
                return True
        return False

    def contains_collision(self, pose: Sequence[float], footprint: Any = None) -> bool:
        """True when the robot's footprint at ``pose`` = (x, y, heading) touches an obstacle or the
        boundary, by exact geometry (no grid). ``footprint`` is a
        :class:`tensegrity_base.planner.footprint.Footprint` (default: the planner's default)."""
        if footprint is None:
            from tensegrity_base.planner.footprint import default_footprint  # lazy: planner imports us

            footprint = default_footprint()
        return self.polygon_collides(footprint.world_polygon(pose))

    # ----------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        b = self.boundary
        out: dict[str, Any] = {
            "version": COURSE_VERSION,
            "boundary": {"xmin": b.xmin, "xmax": b.xmax, "ymin": b.ymin, "ymax": b.ymax},
            "obstacles": [o.to_dict() for o in self.obstacles],
            "start": list(self.start),
            "goal": {"position": list(self.goal), "tolerance": self.goal_tolerance},
        }
        if self.name:
            out["name"] = self.name
        return out


# --------------------------------------------------------------------- exact 2-D helpers
def convex_polygons_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test for two convex polygons (vertices in order, shapes (N, 2), (M, 2)).
    Touching counts as overlap."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        pa, pb = a @ normals.T, b @ normals.T
        if np.any((pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))):
            return False
    return True


def point_polygon_distance(point: np.ndarray, poly: np.ndarray) -> float:
    """Distance (m) from a point (2,) to a convex polygon (N, 2, counter-clockwise); 0 inside."""
    a = poly
    e = np.roll(poly, -1, axis=0) - a
    cross = e[:, 0] * (point[1] - a[:, 1]) - e[:, 1] * (point[0] - a[:, 0])
    if np.all(cross >= 0) or np.all(cross <= 0):
        return 0.0
    t = np.clip(np.einsum("ij,ij->i", point - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    closest = a + t[:, None] * e
    return float(np.min(np.hypot(*(closest - point).T)))


# --------------------------------------------------------------------- reading
def _fail(where: str, msg: str) -> InputError:
    return InputError(f"{where}: {msg}")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(where, f"expected a finite number, got {value!r}")
    return float(value)


def _vector(value: Any, n: int, where: str) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != n:
        raise _fail(where, f"expected a list of {n} numbers, got {value!r}")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def _field(where: str, key: str) -> str:
    """``where`` + ``key`` as a field path: "file: goal", "file: goal.position" (no stray dot)."""
    if not where:
        return key
    return f"{where}{key}" if where.endswith(": ") else f"{where}.{key}"


def _require(d: dict[str, Any], key: str, where: str) -> Any:
    if not isinstance(d, dict):
        raise _fail(where, f"expected a mapping, got {d!r}")
    if key not in d:
        raise _fail(_field(where, key), "missing field")
    return d[key]


def course_from_dict(data: Any, source: str = "<memory>") -> Course:
    """Build and validate a :class:`Course` from a parsed file. ``source`` names the file (and
    position in a set) in every error message."""
    if not isinstance(data, dict):
        raise _fail(source, f"a course must be a mapping, got {type(data).__name__}")
    version = _require(data, "version", f"{source}: ")
    if version != COURSE_VERSION:
        raise _fail(f"{source}: version", f"unknown course version {version!r} (this reader knows {COURSE_VERSION})")
    bd = _require(data, "boundary", f"{source}: ")
    bounds = [_number(_require(bd, k, f"{source}: boundary"), f"{source}: boundary.{k}")
              for k in ("xmin", "xmax", "ymin", "ymax")]
    boundary = Boundary(*bounds)
    if boundary.xmax <= boundary.xmin or boundary.ymax <= boundary.ymin:
        raise _fail(f"{source}: boundary", f"empty boundary {bounds} (need xmin < xmax and ymin < ymax)")

    raw_obstacles = data.get("obstacles", []) or []
    if not isinstance(raw_obstacles, list):
        raise _fail(f"{source}: obstacles", f"expected a list, got {raw_obstacles!r}")
    obstacles: list[Obstacle] = []
    for i, o in enumerate(raw_obstacles):
        where = f"{source}: obstacles[{i}]"
        kind = _require(o, "type", where)
        center = _vector(_require(o, "center", where), 2, f"{where}.center")
        if kind == "box":
            size = _vector(_require(o, "size", where), 2, f"{where}.size")
            if min(size) <= 0:
                raise _fail(f"{where}.size", f"sizes must be positive, got {list(size)}")
            yaw = _number(o.get("yaw", 0.0), f"{where}.yaw")
            obstacles.append(Box((center[0], center[1]), (size[0], size[1]), yaw))
        elif kind == "circle":
            radius = _number(_require(o, "radius", where), f"{where}.radius")
            if radius <= 0:
                raise _fail(f"{where}.radius", f"radius must be positive, got {radius}")
            obstacles.append(Circle((center[0], center[1]), radius))
        else:
            raise _fail(f"{where}.type", f"unknown obstacle type {kind!r} (known: box, circle)")

    start = _vector(_require(data, "start", f"{source}: "), 3, f"{source}: start")
    goal_d = _require(data, "goal", f"{source}: ")
    goal = _vector(_require(goal_d, "position", f"{source}: goal"), 2, f"{source}: goal.position")
    tolerance = _number(_require(goal_d, "tolerance", f"{source}: goal"), f"{source}: goal.tolerance")
    if tolerance <= 0:
        raise _fail(f"{source}: goal.tolerance", f"tolerance must be positive, got {tolerance}")
    name = data.get("name", "")
    course = Course(boundary, tuple(obstacles), (start[0], start[1], start[2]), (goal[0], goal[1]),
                    tolerance, str(name), source)
    for label, (x, y) in (("start", start[:2]), ("goal.position", goal)):
        if not boundary.contains(x, y):
            raise _fail(f"{source}: {label}", f"({x}, {y}) is outside the boundary {bounds}")
        for i, o in enumerate(obstacles):
            if float(o.distance(np.array([x, y]))) <= 0.0:
                raise _fail(f"{source}: {label}", f"({x}, {y}) is inside obstacles[{i}]")
    return course


def _read_mapping(path: Path) -> Any:
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    try:
        if path.suffix.lower() == ".json":
            return json.loads(text)
        return yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"{path}: not valid {'JSON' if path.suffix.lower() == '.json' else 'YAML'}: {exc}") from exc


def load_course(path: str | Path) -> Course:
    """Read one course file (JSON or YAML)."""
    p = Path(path)
    return course_from_dict(_read_mapping(p), str(p))


def load_course_set(path: str | Path) -> dict[str, list[Course]]:
    """Read a course set ``{"set name": [course, ...]}``. A single course file is accepted too and
    becomes a set named after the file."""
    p = Path(path)
    data = _read_mapping(p)
    if isinstance(data, dict) and "version" in data and "boundary" in data:
        return {p.stem: [course_from_dict(data, str(p))]}
    if not isinstance(data, dict) or not data:
        raise InputError(f"{p}: a course set must be a non-empty mapping of set name to a list of courses")
    sets: dict[str, list[Course]] = {}
    for set_name, courses in data.items():
        if not isinstance(courses, list):
            raise InputError(f"{p}: set {set_name!r}: expected a list of courses, got {type(courses).__name__}")
        sets[set_name] = [course_from_dict(c, f"{p} [{set_name}][{i}]") for i, c in enumerate(courses)]
    return sets


def save_course(course: Course, path: str | Path) -> None:
    """Write a course as JSON or YAML (chosen by the file suffix)."""
    p = Path(path)
    data = course.to_dict()
    if p.suffix.lower() == ".json":
        p.write_text(json.dumps(data, indent=1) + "\n")
    else:
        p.write_text(yaml.safe_dump(data, sort_keys=False))
