"""Comparison of simulated primitives with the authors' published library (primitive_tables.json).

Criteria (issue 5): every forward roll moves forward within 25 % of the published translation and
turns within 6 degrees of the published heading change; the two turns turn the published way.
Published values are rotated into the planner frame by the planner's own importer.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from tensegrity_base.errors import InputError
from tensegrity_base.planner.library import PrimitiveLibrary, import_published

REPO_ROOT = Path(__file__).resolve().parents[2]
REFERENCE_DIR = (REPO_ROOT / ".." / "shared" / "reference").resolve()
PUBLISHED_TABLES = REFERENCE_DIR / "primitive_tables.json"
FORWARD_TOLERANCE = 0.25
HEADING_TOLERANCE_DEG = 6.0


@dataclass(frozen=True)
class Comparison:
    name: str
    sim: tuple[float, float, float]
    published: tuple[float, float, float]
    forward_error: float        # (sim dx - pub dx) / pub dx
    heading_error_deg: float    # sim dtheta - pub dtheta, degrees
    passed: bool

    def row(self) -> str:
        s, p = self.sim, self.published
        return (f"{self.name:13s} {s[0]:+.3f} {s[1]:+.3f} {math.degrees(s[2]):+7.1f} | "
                f"{p[0]:+.3f} {p[1]:+.3f} {math.degrees(p[2]):+7.1f} | {100 * self.forward_error:+6.1f} % "
                f"{self.heading_error_deg:+7.1f} deg  {'ok' if self.passed else 'MISS'}")


HEADER = ("primitive      sim dx  dy    dth(deg) | pub dx  dy    dth(deg) | forward  heading")


def load_published(platform: str, path: Path = PUBLISHED_TABLES) -> PrimitiveLibrary:
    if not path.is_file():
        raise InputError(f"published tables {path} not found (expected shared/reference beside the repo)")
    return import_published(json.loads(path.read_text()), platform, str(path))


def compare(sim: PrimitiveLibrary, published: PrimitiveLibrary) -> list[Comparison]:
    out = []
    for p in sim.primitives:
        ref = published.by_name(p.name)
        fwd = (p.mean[0] - ref.mean[0]) / ref.mean[0] if ref.mean[0] else float("inf")
        dth = math.degrees(math.atan2(math.sin(p.mean[2] - ref.mean[2]), math.cos(p.mean[2] - ref.mean[2])))
        if p.gait == "roll":
            ok = abs(fwd) <= FORWARD_TOLERANCE and abs(dth) <= HEADING_TOLERANCE_DEG
        else:
            ok = math.copysign(1.0, p.mean[2]) == math.copysign(1.0, ref.mean[2]) and abs(p.mean[2]) > 0.02
        out.append(Comparison(p.name, p.mean, ref.mean, fwd, dth, ok))
    return out
