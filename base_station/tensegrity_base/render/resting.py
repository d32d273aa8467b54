"""Plausible end-cap positions for a robot resting at an SE(2) pose on a given ground face.

Source of the shapes: the packaged `reference/open_source_platform_primitive_endcaps.json`, the authors'
simulated end caps before and after each primitive of the open-source build, in decimetres (checked:
rods are 2.95 dm centre to centre and resting caps sit at z = 0.175 dm, the sphere radius). The
end shapes of `ccw` (face 0,2,5), `roll_100_100` (face 1,2,5) and `cw` (face 0,3,4) are resting
shapes. The robot's three-fold symmetry (caps 0->2->4->0 and 1->3->5->1, which maps every tendon
onto a tendon) turns each into a resting shape on two more faces, so all six ground faces of
robot_3bar.json are covered. A shape is then turned and moved on the floor so that
`pose_from_endcaps` returns exactly the requested pose.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache

import numpy as np

from tensegrity_base.data_files import reference_file
from tensegrity_base.errors import InputError
from tensegrity_base.pose.se2 import ground_face, pose_from_endcaps

ENDCAPS_NAME = "open_source_platform_primitive_endcaps.json"
DM = 0.1  # metres per decimetre (the authors' simulator unit)
# Cap relabelling of the robot's three-fold symmetry: cap i of a shape becomes cap SYMMETRY[i].
SYMMETRY = (2, 3, 4, 5, 0, 1)
RESTING_TOLERANCE_M = 0.001


def relabel(endcaps_m: np.ndarray, times: int = 1) -> np.ndarray:
    """Apply the three-fold symmetry `times` times: returns Y with Y[SYMMETRY[i]] = X[i]."""
    caps = np.asarray(endcaps_m, dtype=float)
    for _ in range(times % 3):
        out = np.empty_like(caps)
        out[list(SYMMETRY)] = caps
        caps = out
    return caps


@lru_cache(maxsize=1)
def reference_shapes() -> dict[str, np.ndarray]:
    """Every shape of the reference file and its symmetric relabellings, in metres: name -> (6, 3).

    Names look like `ccw/end/r0` (r0, r1, r2 = symmetry applied 0, 1 or 2 times).
    """
    endcaps_file = reference_file(ENDCAPS_NAME)
    data = json.loads(endcaps_file.read_text())
    shapes: dict[str, np.ndarray] = {}
    for name in sorted(data):
        for when in ("start", "end"):
            caps = np.asarray(data[name][f"{when}_endcaps_dm"], dtype=float) * DM
            if caps.shape != (6, 3):
                raise InputError(f"{endcaps_file}: field {name}.{when}_endcaps_dm is not 6 x 3")
            for r in range(3):
                shapes[f"{name}/{when}/r{r}"] = relabel(caps, r)
    return shapes


def is_resting(endcaps_m: np.ndarray, radius_m: float = 0.0175) -> bool:
    """True when the three lowest caps all touch the floor (centre within 1 mm of the radius)."""
    z = np.sort(np.asarray(endcaps_m)[:, 2])
    return bool(np.all(np.abs(z[:3] - radius_m) < RESTING_TOLERANCE_M))


@lru_cache(maxsize=1)
def resting_shapes() -> dict[tuple[int, int, int], np.ndarray]:
    """One resting shape (6, 3) per ground face, the first by name among the reference shapes."""
    found: dict[tuple[int, int, int], np.ndarray] = {}
    for _name, caps in reference_shapes().items():
        if is_resting(caps):
            found.setdefault(ground_face(caps), caps)
    return found


def place(endcaps_m: np.ndarray, x: float, y: float, heading_rad: float) -> np.ndarray:
    """Turn about z and move a shape on the floor so that its pose is exactly (x, y, heading)."""
    caps = np.asarray(endcaps_m, dtype=float)
    x0, y0, h0 = pose_from_endcaps(caps)
    d = heading_rad - h0
    c, s = math.cos(d), math.sin(d)
    rot = np.array([[c, -s], [s, c]])
    out = caps.copy()
    out[:, :2] = (caps[:, :2] - [x0, y0]) @ rot.T + [x, y]
    return out


def endcaps_at_pose(x: float, y: float, heading_rad: float, face: tuple[int, int, int] = (0, 2, 5)) -> np.ndarray:
    """End caps (6, 3) in metres of the robot resting on `face` at pose (x m, y m, heading rad)."""
    key = tuple(sorted(int(c) for c in face))
    shapes = resting_shapes()
    if key not in shapes:
        known = ", ".join(",".join(map(str, f)) for f in sorted(shapes))
        raise InputError(f"ground face {key} is not a resting face of the robot (known: {known})")
    return place(shapes[key], x, y, heading_rad)
