"""Comparison of simulated primitives with the authors' published library (primitive_tables.json).

Criteria (issue 5): every forward roll moves forward within 25 % of the published translation and
turns within 6 degrees of the published heading change; the two turns turn the published way.
Published values are rotated into the planner frame by the planner's own importer.

Each simulated mean comes with its standard error (sqrt(cov_ii / samples)): rollouts are chaotic, so
a primitive's samples scatter by several centimetres and 10-20 degrees, and a mean of 24-48 of them
is uncertain by a few percent and a few degrees. `within_noise` says whether the criterion band is
within two standard errors of the mean, i.e. whether a miss could be sampling noise alone.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from tensegrity_base.data_files import PACKAGE_DATA
from tensegrity_base.errors import InputError
from tensegrity_base.planner.library import PrimitiveLibrary, import_published

PUBLISHED_TABLES = PACKAGE_DATA / "reference" / "primitive_tables.json"  # the base station's copy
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
    forward_se: float = 0.0         # standard error of forward_error (fraction of the published dx)
    heading_se_deg: float = 0.0     # standard error of heading_error_deg
    is_roll: bool = True

    @property
    def within_noise(self) -> bool:
        """A roll whose criterion band lies within 2 standard errors of its mean (turns: as passed)."""
        if not self.is_roll:
            return self.passed
        fwd = abs(self.forward_error) - 2 * self.forward_se <= FORWARD_TOLERANCE
        return fwd and abs(self.heading_error_deg) - 2 * self.heading_se_deg <= HEADING_TOLERANCE_DEG

    def row(self) -> str:
        s, p = self.sim, self.published
        verdict = "ok" if self.passed else ("miss, within 2 SE" if self.within_noise else "MISS")
        return (f"{self.name:13s} {s[0]:+.3f} {s[1]:+.3f} {math.degrees(s[2]):+7.1f} | "
                f"{p[0]:+.3f} {p[1]:+.3f} {math.degrees(p[2]):+7.1f} | "
                f"{100 * self.forward_error:+6.1f} +-{100 * self.forward_se:4.1f} % "
                f"{self.heading_error_deg:+6.1f} +-{self.heading_se_deg:4.1f} deg  {verdict}")


HEADER = ("primitive      sim dx  dy    dth(deg) | pub dx  dy    dth(deg) | forward (+- 1 SE)  heading (+- 1 SE)")


def summary(rows: list[Comparison]) -> str:
    """The count line under a comparison table."""
    n_ok, n_noise = sum(r.passed for r in rows), sum(r.within_noise and not r.passed for r in rows)
    return (f"{n_ok} of {len(rows)} within the issue's criteria; {n_noise} more within 2 standard errors "
            "of them")


def load_published(platform: str, path: Path = PUBLISHED_TABLES) -> PrimitiveLibrary:
    if not path.is_file():
        raise InputError(f"published tables {path} not found")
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
        n = max(1, int(p.samples or 1))
        fwd_se = math.sqrt(max(p.cov[0][0], 0.0) / n) / abs(ref.mean[0]) if ref.mean[0] else 0.0
        dth_se = math.degrees(math.sqrt(max(p.cov[2][2], 0.0) / n))
        out.append(Comparison(p.name, p.mean, ref.mean, fwd, dth, ok, fwd_se, dth_se, p.gait == "roll"))
    return out
