"""The published gait tables and ground-face symmetry, as data (no numpy, no torch).

Copied from `data/reference/robot_3bar.json` (`gaits_normalised`, `ground_face_symmetry`,
`tendon_controller_as_published`); tests/python/gaits checks every value against that file, so
this copy cannot drift from the reference. Targets are normalised: L_mm = 100 + pos * RANGE_mm.

L is a tendon length in the robot file's one convention (tensegrity_base.tendon_length): the
distance between the tendon's attachment points, which the published builds put at the cap
centres. So roll_100_100's last shape asks 200 mm between cap centres (a 165 mm gap between the
cap surfaces), as the authors' simulated end states show (179-201 mm centre to centre after it).
"""
from __future__ import annotations

VERSION = 1

#: Length (mm) of an actuated tendon at normalised position 0.
ZERO_LENGTH_MM = 100.0

#: Rows are target shapes for actuated tendons 0..5 on the canonical ground face (0, 2, 5).
GAITS_NORMALISED: dict[str, list[list[float]]] = {
    "rest": [[1, 1, 1, 1, 1, 1]],
    "roll": [[1, 1, 0.1, 1, 1, 0.1], [0, 1, 1, 0, 1, 0.1], [1, 1, 1, 1, 1, 1]],
    "cw": [[0, 0, 0, 1, 0, 1], [0, 0, 0, 0, 0, 0.7], [0, 0, 0.7, 0, 1, 1], [1, 1, 1, 1, 1, 1]],
    "ccw": [[1, 1, 1, 0, 1, 1], [1, 0, 1, 0, 1, 1], [0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1]],
}

#: Canonical ground face: its three lowest end caps.
CANONICAL_FACE = "0,2,5"

#: For a face, new column j of a gait row is canonical column FACE_MAPPING[face][j].
FACE_MAPPING: dict[str, list[int]] = {
    "0,2,5": [0, 1, 2, 3, 4, 5],
    "0,3,5": [0, 1, 2, 3, 4, 5],
    "1,2,4": [1, 2, 0, 4, 5, 3],
    "1,2,5": [1, 2, 0, 4, 5, 3],
    "0,3,4": [2, 0, 1, 5, 3, 4],
    "1,3,4": [2, 0, 1, 5, 3, 4],
}

#: Face the robot lands on after one forward roll.
NEXT_FACE_AFTER_FORWARD_ROLL: dict[str, str] = {
    "0,2,5": "1,2,4",
    "0,3,5": "1,2,4",
    "1,2,4": "0,3,4",
    "1,2,5": "0,3,4",
    "0,3,4": "0,2,5",
    "1,3,4": "0,2,5",
}

#: Done tolerance as a fraction of RANGE: default, and when RANGE >= 130 mm.
DONE_TOLERANCE_NORMALISED = 0.15
DONE_TOLERANCE_NORMALISED_LONG = 0.35
LONG_RANGE_MM = 130.0

#: Actuated tendons whose RANGE is A in roll_A_B; the other three (1, 3, 5) take B. This is how the
#: authors' simulator, which made the published library, assigns them (run_primitive in
#: experiments/simulation_runner.py of github.com/nchen9191/tensegrity_diff_physics_public gives
#: even tendons left_range and odd ones right_range), and their simulated end caps agree: every roll
#: ends with tendons within 2 mm of 100 + RANGE under this reading, but up to 39 mm over it when A is
#: on tendons 0-2 (robot_3bar.json `primitive_ranges`, which follows their hardware script).
#: tests/python/gaits checks both facts against the packaged data/reference.
RANGE_A_TENDONS: tuple[int, ...] = (0, 2, 4)

#: The 11 primitives of the paper's Table I: name -> (gait, (RANGE A, RANGE B)); see RANGE_A_TENDONS.
PRIMITIVES: dict[str, tuple[str, tuple[int, int]]] = {
    **{f"roll_{a}_{b}": ("roll", (a, b)) for a in (100, 120, 140) for b in (100, 120, 140)},
    "cw": ("cw", (100, 100)),
    "ccw": ("ccw", (100, 100)),
}
