"""Gait tables shared by the base station (LOAD_PRIMITIVE) and the simulator: one copy.

    >>> from tensegrity_base.gaits import gait_targets_mm, next_face_after
    >>> gait_targets_mm("roll_100_100", "0,2,5")[0]
    [200.0, 200.0, 110.0, 200.0, 200.0, 110.0]
    >>> next_face_after("roll_100_100", "0,2,5")
    '1,2,4'
"""
from tensegrity_base.gaits.api import (
    PRIMITIVE_NAMES,
    GaitError,
    canonical_face,
    execution_targets_mm,
    face_from_cap_heights,
    gait_targets_mm,
    known_faces,
    next_face_after,
    primitive_info,
    rest_shape_mm,
    step_tolerances_mm,
)

__all__ = [
    "PRIMITIVE_NAMES",
    "GaitError",
    "canonical_face",
    "execution_targets_mm",
    "face_from_cap_heights",
    "gait_targets_mm",
    "known_faces",
    "next_face_after",
    "primitive_info",
    "rest_shape_mm",
    "step_tolerances_mm",
]
