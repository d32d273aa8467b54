"""Robot geometry and tracker defaults, read from the packaged `reference/robot_3bar.json`.

Everything here is in SI units (metres). The file is found by `tensegrity_base.data_files`
(package data, or $TENSEGRITY_DATA_DIR's copy).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from tensegrity_base.data_files import robot_reference
from tensegrity_base.errors import InputError
from tensegrity_base.tendon_length import tendon_length


@dataclass(frozen=True)
class RobotGeometry:
    """Fixed geometry of the 3-bar robot.

    rod_of_cap: (6,) rod index of each end cap. tendon_pairs: (9, 2) cap indices of each tendon.
    sphere_radius_m: end-cap sphere radius. rod_length_m: centre-to-centre distance of a rod's caps.
    tendon_offset_m: a tendon's length = centre-to-centre distance of its caps minus this offset:
    the robot file's convention (tensegrity_base.tendon_length; 0 for the published builds, whose
    tendons are measured between the cap centres).
    """

    rod_of_cap: tuple[int, ...] = (0, 0, 1, 1, 2, 2)
    tendon_pairs: tuple[tuple[int, int], ...] = ()
    sphere_radius_m: float = 0.0175
    rod_length_m: float = 0.295
    tendon_offset_m: float = 0.0
    colour_of_rod: tuple[str, ...] = ("red", "green", "blue")
    ground_faces: tuple[tuple[int, int, int], ...] = field(default=())

    @property
    def rod_caps(self) -> list[tuple[int, int]]:
        """Cap indices of each rod: [(0, 1), (2, 3), (4, 5)]."""
        return [tuple(int(c) for c in np.flatnonzero(np.asarray(self.rod_of_cap) == r)) for r in range(3)]

    def tendon_lengths(self, endcaps_m: np.ndarray) -> np.ndarray:
        """Tendon lengths (9,) in metres implied by end-cap centres (6, 3) in metres."""
        caps = np.asarray(endcaps_m, dtype=float)
        pairs = np.asarray(self.tendon_pairs)
        return np.linalg.norm(caps[pairs[:, 0]] - caps[pairs[:, 1]], axis=1) - self.tendon_offset_m


def load_geometry(path: Path | None = None, robot_file: Path | None = None) -> RobotGeometry:
    """RobotGeometry from robot_3bar.json (`end_caps`, `tendons.pairs`, `ground_face_symmetry`), with
    the tendon-length convention of the robot file (`robot_file`, default the platform's)."""
    ref = robot_reference(path)
    convention = tendon_length(robot_file)
    if convention.attachment != "centre_line":
        raise InputError(f"{convention.source}: field 'tendons.attachment' is {convention.attachment!r}; the pose "
                         f"estimator's strain term needs 'centre_line' (body-fixed sites turn with the rods, "
                         f"which the cap centres do not show)")
    caps = ref["end_caps"]
    radius = float(caps["sphere_radius_m"])
    faces = tuple(tuple(int(c) for c in key.split(",")) for key in ref["ground_face_symmetry"]["mapping"])
    return RobotGeometry(
        rod_of_cap=tuple(int(r) for r in caps["rod_of_cap"]),
        tendon_pairs=tuple((int(a), int(b)) for a, b in ref["tendons"]["pairs"]),
        sphere_radius_m=radius,
        rod_length_m=float(caps["centre_to_centre_m"]),
        tendon_offset_m=convention.centre_offset_m,
        colour_of_rod=tuple(caps["colour_of_rod"]),
        ground_faces=faces,
    )


@lru_cache(maxsize=1)
def default_geometry() -> RobotGeometry:
    """The geometry of the reference robot (cached)."""
    return load_geometry()
