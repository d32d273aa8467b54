"""LOAD_PRIMITIVE messages: each strut gets its two driven tendons' targets for every step of a
primitive, re-mapped for the ground face the robot rests on.

Which strut drives which actuated tendon comes from the packaged `reference/robot_3bar.json`
(motors.strut_of_motor: strut 0 drives tendons 2 and 4, strut 1 drives 1 and 3, strut 2 drives 0
and 5); the record's two targets are in that order. Lengths on the wire are 0.1 mm (`_dmm`).
"""
from __future__ import annotations

from typing import Any

from tensegrity_base.data_files import robot_reference
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import execution_targets_mm, step_tolerances_mm
from tensegrity_base.gaits.tables import CANONICAL_FACE

MAX_STEPS = 16
STRUTS = (0, 1, 2)


def driven_tendons(robot: dict[str, Any] | None = None) -> dict[int, tuple[int, int]]:
    """strut id -> its two driven actuated tendons (order of the LOAD_PRIMITIVE record)."""
    robot = robot or robot_reference()
    table = robot["motors"]["strut_of_motor"]
    out = {}
    for s in STRUTS:
        pair = table.get(str(s))
        if not isinstance(pair, list) or len(pair) != 2:
            raise InputError(f"robot file: motors.strut_of_motor.{s} must list two tendons, got {pair!r}")
        out[s] = (int(pair[0]), int(pair[1]))
    return out


def _dmm(mm: float, where: str) -> int:
    v = int(round(mm * 10.0))
    if not 0 <= v <= 0xFFFE:
        raise InputError(f"{where}: {mm} mm does not fit in a u16 of 0.1 mm")
    return v


def strut_tolerances_mm(name: str, face: str = CANONICAL_FACE, robot: dict[str, Any] | None = None) -> list[float]:
    """Done tolerance (mm) per actuated tendon 0..5 as the struts apply it.

    LOAD_PRIMITIVE carries one tolerance per step for a strut's two tendons (protocol/SPEC.md,
    `steps[].tolerance_dmm`), so a strut whose tendons have different RANGEs (strut 2 drives
    tendons 0 and 5: RANGE A and B of roll_A_B) holds both to the smaller of their tolerances
    (`gaits.step_tolerances_mm`). The simulator's firmware mirror uses this, so the library predicts
    what the struts do.
    """
    per_tendon = step_tolerances_mm(name, face)
    out = list(per_tendon)
    for ta, tb in driven_tendons(robot).values():
        out[ta] = out[tb] = min(per_tendon[ta], per_tendon[tb])
    return out


def load_messages(primitive_id: int, name: str, face: str, step_timeout_s: float = 8.0,
                  robot: dict[str, Any] | None = None) -> dict[int, dict[str, Any]]:
    """LOAD_PRIMITIVE message per strut for primitive `name` (id `primitive_id`) from `face`.

    step_timeout_s: how long a strut may take to reach one target shape before it reports the
    step as timed out. Returns {strut: message dict}.
    """
    targets = execution_targets_mm(name, face)  # the gait, then back to the rest shape (gaits.api)
    tolerances = strut_tolerances_mm(name, face, robot)
    if len(targets) > MAX_STEPS:
        raise InputError(f"primitive {name}: {len(targets)} steps, LOAD_PRIMITIVE carries at most {MAX_STEPS}")
    timeout_ms = max(1, min(0xFFFF, int(round(step_timeout_s * 1000.0))))
    out = {}
    for s, (ta, tb) in driven_tendons(robot).items():
        steps = []
        for k, row in enumerate(targets):
            tol = tolerances[ta]
            steps.append({"target_dmm": [_dmm(row[ta], f"{name} step {k} tendon {ta}"),
                                         _dmm(row[tb], f"{name} step {k} tendon {tb}")],
                          "tolerance_dmm": _dmm(tol, f"{name} tolerance"), "timeout_ms": timeout_ms})
        out[s] = {"primitive_id": int(primitive_id), "flags": 0, "steps": steps}
    return out


def n_steps(name: str) -> int:
    """Number of target shapes (steps) the robot runs for primitive `name` (gaits.execution_targets_mm)."""
    return len(execution_targets_mm(name))
