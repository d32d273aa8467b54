"""What the synthetic camera sees besides the robot: obstacles, floor decals, colours.

Obstacles follow the course file of docs/file_formats.md (`box`: center, size, yaw; `circle`: center,
radius) plus a `height_m` (default 0.2 m). Colours are linear-ish RGB albedos in 0..255.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tensegrity_base.errors import InputError

# Albedos chosen so that the lit caps fall inside robot_3bar.json's HSV ranges; red sits just
# below hue 180 so noise spreads it across the hue wrap-around.
CAP_ALBEDO_RGB = {"red": (205, 22, 38), "green": (30, 165, 132), "blue": (16, 62, 104)}
FLOOR_RGB = (172, 166, 156)
ROD_RGB = (70, 70, 72)
MOTOR_RGB = (40, 40, 42)
HOUSING_RGB = (215, 215, 210)
TENDON_RGB = (235, 235, 228)
OBSTACLE_RGB = (182, 152, 112)


@dataclass(frozen=True)
class Obstacle:
    """A box (size = (length along yaw, width)) or a vertical circular post standing on the floor."""

    kind: str
    center: tuple[float, float]
    size: tuple[float, float] = (0.4, 0.27)
    radius: float = 0.15
    yaw: float = 0.0
    height_m: float = 0.2
    rgb: tuple[int, int, int] = OBSTACLE_RGB

    @classmethod
    def from_course(cls, item: dict, where: str = "obstacle") -> Obstacle:
        """From a course-file obstacle dict; raises InputError naming the bad field."""
        kind = item.get("type")
        if kind not in ("box", "circle"):
            raise InputError(f"{where}: field 'type' must be 'box' or 'circle', got {kind!r}")
        try:
            center = (float(item["center"][0]), float(item["center"][1]))
            height = float(item.get("height_m", 0.2))
            if kind == "box":
                size = (float(item["size"][0]), float(item["size"][1]))
                return cls("box", center, size=size, yaw=float(item.get("yaw", 0.0)), height_m=height)
            return cls("circle", center, radius=float(item["radius"]), height_m=height)
        except (KeyError, TypeError, IndexError, ValueError) as exc:
            raise InputError(f"{where}: malformed {kind} obstacle ({exc!r})") from exc


@dataclass(frozen=True)
class FloorDecal:
    """A square picture lying flat on the floor (e.g. a printed AprilTag).

    image: (N, N) or (N, N, 3) uint8, row 0 = the picture's top edge. center_xy (m), side_m: side
    length of the whole picture, yaw_rad: the picture's +column direction measured from world +x
    (its top edge then faces yaw + 90 degrees).
    """

    image: np.ndarray
    center_xy: tuple[float, float]
    side_m: float
    yaw_rad: float = 0.0

    def corners_world(self, fraction: float = 1.0) -> np.ndarray:
        """(4, 3) world corners of the central square of side fraction * side_m, in the order
        top-left, top-right, bottom-right, bottom-left of the picture."""
        h = 0.5 * self.side_m * fraction
        local = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        xy = local @ np.array([[c, -s], [s, c]]).T + np.asarray(self.center_xy)
        return np.hstack([xy, np.zeros((4, 1))])


@dataclass
class Scene:
    """Everything besides the robot."""

    obstacles: list[Obstacle] = field(default_factory=list)
    decals: list[FloorDecal] = field(default_factory=list)
    floor_rgb: tuple[int, int, int] = FLOOR_RGB
