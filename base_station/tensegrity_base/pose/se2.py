"""Pure SE(2) helpers shared by the pose estimator, the daemon and the SIL plant.

Convention (docs/file_formats.md): world z up, floor at z = 0. The robot's (x, y) is the centroid of
its six end caps projected to the floor; its heading is the direction of a forward roll: the
principal axis (centroid of caps 1, 3, 5 -> centroid of caps 0, 2, 4) projected to the floor and
turned +90 degrees (counter-clockwise seen from above).
"""
from __future__ import annotations

import math

import numpy as np

EVEN_CAPS = (0, 2, 4)
ODD_CAPS = (1, 3, 5)


def wrap_angle(angle_rad: float) -> float:
    """Angle wrapped into [-pi, pi)."""
    return (float(angle_rad) + math.pi) % (2.0 * math.pi) - math.pi


def _caps(endcaps_m: np.ndarray) -> np.ndarray:
    caps = np.asarray(endcaps_m, dtype=float)
    if caps.shape != (6, 3):
        raise ValueError(f"end caps must have shape (6, 3), got {caps.shape}")
    if not np.all(np.isfinite(caps)):
        raise ValueError("end caps contain NaN or infinite values")
    return caps


def principal_axis_angle(endcaps_m: np.ndarray) -> float:
    """Floor angle (rad) of the principal axis, caps 1,3,5 centroid -> caps 0,2,4 centroid."""
    caps = _caps(endcaps_m)
    axis = caps[list(EVEN_CAPS), :2].mean(axis=0) - caps[list(ODD_CAPS), :2].mean(axis=0)
    return math.atan2(axis[1], axis[0])


def pose_from_endcaps(endcaps_m: np.ndarray) -> tuple[float, float, float]:
    """SE(2) pose (x m, y m, heading rad in [-pi, pi)) of end caps (6, 3) in world metres."""
    caps = _caps(endcaps_m)
    x, y = caps[:, :2].mean(axis=0)
    return float(x), float(y), wrap_angle(principal_axis_angle(caps) + math.pi / 2.0)


def ground_face(endcaps_m: np.ndarray) -> tuple[int, int, int]:
    """The three lowest end caps (smallest z), as a sorted tuple such as (0, 2, 5)."""
    caps = _caps(endcaps_m)
    lowest = np.argsort(caps[:, 2], kind="stable")[:3]
    return tuple(sorted(int(i) for i in lowest))  # type: ignore[return-value]


def face_key(face: tuple[int, int, int]) -> str:
    """The robot_3bar.json key of a ground face: (0, 2, 5) -> "0,2,5"."""
    return ",".join(str(int(c)) for c in sorted(face))


def se2_matrix(x: float, y: float, heading_rad: float) -> np.ndarray:
    """3x3 homogeneous matrix of a planar pose."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def heading_error(a_rad: float, b_rad: float) -> float:
    """Absolute angular difference (rad) in [0, pi]."""
    return abs(wrap_angle(a_rad - b_rad))
