"""Gait targets per primitive and ground face, and the face reached after a primitive.

Units: tendon lengths in millimetres (the `_mm` suffix), as the firmware's LOAD_PRIMITIVE
records carry them (the daemon multiplies by 10 for 0.1 mm). Shapes: a gait is a list of steps,
each step a list of 6 targets for actuated tendons 0..5.
"""
from __future__ import annotations

from dataclasses import dataclass

from tensegrity_base.errors import InputError
from tensegrity_base.gaits import tables


class GaitError(InputError):
    """Unknown primitive or ground face (the message names which)."""


@dataclass(frozen=True)
class PrimitiveInfo:
    """One Table I primitive: its gait and RANGE_mm A (tendons 0, 2, 4) and B (tendons 1, 3, 5)."""

    name: str
    gait: str
    ranges_mm: tuple[int, int]

    def range_of_tendon_mm(self, tendon: int) -> float:
        """RANGE (mm) that scales tendon `tendon` (0..5): A for 0, 2, 4, B for 1, 3, 5 (tables.RANGE_A_TENDONS)."""
        return float(self.ranges_mm[0] if tendon in tables.RANGE_A_TENDONS else self.ranges_mm[1])


PRIMITIVE_NAMES: tuple[str, ...] = tuple(tables.PRIMITIVES)


def primitive_info(name: str) -> PrimitiveInfo:
    """Gait and ranges of primitive `name`; raises GaitError naming the unknown primitive."""
    if name not in tables.PRIMITIVES:
        raise GaitError(f"unknown primitive {name!r}; known: {', '.join(PRIMITIVE_NAMES)}")
    gait, ranges = tables.PRIMITIVES[name]
    return PrimitiveInfo(name=name, gait=gait, ranges_mm=ranges)


def known_faces() -> list[str]:
    """Every ground face the symmetry table knows, as 'a,b,c' strings of cap indices."""
    return list(tables.FACE_MAPPING)


def canonical_face(face: str) -> str:
    """Normalise a face given as 'a,b,c' in any order (spaces allowed); raises GaitError if unknown."""
    try:
        caps = sorted(int(c) for c in str(face).replace(" ", "").split(","))
    except ValueError:
        raise GaitError(f"ground face {face!r} is not three comma-separated cap indices") from None
    key = ",".join(str(c) for c in caps)
    if key not in tables.FACE_MAPPING:
        raise GaitError(f"unknown ground face {face!r}; known faces: {'; '.join(known_faces())}")
    return key


def face_from_cap_heights(heights_m: list[float]) -> str:
    """Ground face named by the three lowest of six end-cap heights (m, any floor offset)."""
    if len(heights_m) != 6:
        raise GaitError(f"need 6 end-cap heights, got {len(heights_m)}")
    lowest = sorted(range(6), key=lambda i: heights_m[i])[:3]
    return ",".join(str(c) for c in sorted(lowest))


def _remap(row: list[float], face: str) -> list[float]:
    mapping = tables.FACE_MAPPING[face]
    return [float(row[mapping[j]]) for j in range(6)]


def gait_targets_mm(primitive_name: str, ground_face: str = tables.CANONICAL_FACE) -> list[list[float]]:
    """Target tendon lengths (mm), steps x 6, for `primitive_name` started on `ground_face`.

    On the canonical face L_mm = 100 + pos * RANGE_mm with RANGE A on tendons 0, 2, 4 and B on 1, 3, 5
    (tables.RANGE_A_TENDONS). For another face the canonical lengths are re-mapped (new column j =
    canonical column mapping[j]), so each RANGE travels with its gait column and every face runs the
    same physical motion (the 3-fold symmetry does not keep tendons 0, 2, 4 together).
    """
    info = primitive_info(primitive_name)
    face = canonical_face(ground_face)
    rows = tables.GAITS_NORMALISED[info.gait]
    return [_remap([tables.ZERO_LENGTH_MM + p * info.range_of_tendon_mm(j) for j, p in enumerate(row)], face)
            for row in rows]


def rest_shape_mm() -> list[float]:
    """The rest shape (mm, 6 actuated tendons): the published `rest` gait at RANGE 100, 200 mm each,
    the shape every primitive of a library starts from (the authors' simulated primitives all start
    from one rest state: data/reference/open_source_platform_primitive_endcaps.json)."""
    return [tables.ZERO_LENGTH_MM + p * 100.0 for p in tables.GAITS_NORMALISED["rest"][0]]


def execution_targets_mm(primitive_name: str, ground_face: str = tables.CANONICAL_FACE) -> list[list[float]]:
    """The target shapes (mm, steps x 6) the robot runs for `primitive_name` from `ground_face`: the
    gait's (`gait_targets_mm`), then the rest shape (`rest_shape_mm`) when the gait's last shape is
    not it.

    Why the extra step: every gait ends on all-ones, 100 + RANGE per tendon, so a RANGE-120/140 roll
    leaves the robot at 220-240 mm, while the library predicts each primitive from the 200 mm rest
    shape. Without it, the next primitive started 4-8 cm and up to 14 deg away from its prediction
    (sim/bench/chained_primitives.py; sim/tensegrity_sim/twin/README.md "Chained primitives").
    Returning to rest at the end of the primitive, while the robot still stands on the face it
    landed on, gives the next primitive the start the library was made from. roll_100_100, cw and
    ccw already end at rest and are unchanged. The library generator (tensegrity-sim primitives)
    runs these same steps, so its prediction includes the return.
    """
    rows = gait_targets_mm(primitive_name, ground_face)
    rest = rest_shape_mm()
    if any(abs(a - b) > 1e-9 for a, b in zip(rows[-1], rest, strict=True)):
        rows.append(rest)
    return rows


def step_tolerances_mm(primitive_name: str, ground_face: str = tables.CANONICAL_FACE) -> list[float]:
    """Done tolerance (mm) per actuated tendon 0..5: 0.15 RANGE, or 0.35 RANGE when RANGE >= 130 mm.

    A target shape counts as reached when every tendon is within its tolerance. The tolerance
    depends on the RANGE of the tendon's gait column, so it is the same for every step and is
    re-mapped for `ground_face` like the targets (`gait_targets_mm`).
    """
    info = primitive_info(primitive_name)
    face = canonical_face(ground_face)
    tol = []
    for j in range(6):
        r = info.range_of_tendon_mm(j)
        frac = tables.DONE_TOLERANCE_NORMALISED_LONG if r >= tables.LONG_RANGE_MM else tables.DONE_TOLERANCE_NORMALISED
        tol.append(frac * r)
    return _remap(tol, face)


def _previous_face(face: str) -> str:
    """Face from which one forward roll lands on `face`'s symmetry class."""
    mapping = tables.FACE_MAPPING[face]
    for cand, nxt in tables.NEXT_FACE_AFTER_FORWARD_ROLL.items():
        if tables.FACE_MAPPING[nxt] == mapping and cand in tables.NEXT_FACE_AFTER_FORWARD_ROLL.values():
            return cand
    raise GaitError(f"no face rolls forward onto {face!r}")  # unreachable with the shipped tables


def next_face_after(primitive_name: str, face: str) -> str:
    """Ground face after running `primitive_name` from `face`.

    Forward rolls follow `next_face_after_forward_roll`. Turns: `ccw` ends on its start face and
    `cw` ends one face back in the roll cycle; both facts are read off the authors' simulated end
    caps (data/reference/open_source_platform_primitive_endcaps.json), which tests check.
    """
    info = primitive_info(primitive_name)
    f = canonical_face(face)
    if info.gait == "roll":
        return tables.NEXT_FACE_AFTER_FORWARD_ROLL[f]
    if info.gait == "ccw":
        return f
    return _previous_face(f)
