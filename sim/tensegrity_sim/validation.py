"""Comparison of simulated primitives with the authors' published library (primitive_tables.json).

Strict criteria (issue 17), on the full SE(2) change in the planner frame:

- a roll meets its published one when the 2-D translation error |(dx, dy) - (dx_pub, dy_pub)| is at
  most 25 % of the published translation |(dx_pub, dy_pub)| and its heading change is within 6 deg;
- a turn (cw, ccw) when its heading change is within 30 % of the published angle (so has its sign).

Until issue 17 rolls were judged on dx alone and turns on the sign of dtheta alone; `forward_error`
(the dx-only figure) is still reported, for comparison with the older notes.
Published values are rotated into the planner frame by the planner's own importer.

Each simulated mean comes with its standard error (from cov / samples): rollouts are chaotic, so a
primitive's samples scatter by several centimetres and 10-20 degrees, and a mean of 24-48 of them is
uncertain by a few percent and a few degrees. `within_noise` says whether the criterion band is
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
TRANSLATION_TOLERANCE = 0.25   # of the published 2-D translation (rolls)
HEADING_TOLERANCE_DEG = 6.0    # rolls
TURN_TOLERANCE = 0.30          # of the published heading change (turns)
CRITERIA = ("rolls: |t_sim - t_pub| <= 25 % of |t_pub| (t = dx, dy) and heading within 6 deg; "
            "turns: heading within 30 % of the published turn")


@dataclass(frozen=True)
class Comparison:
    name: str
    sim: tuple[float, float, float]
    published: tuple[float, float, float]
    translation_error: float    # |t_sim - t_pub| / |t_pub|, t = (dx, dy)
    heading_error_deg: float    # sim dtheta - pub dtheta, degrees (wrapped to +-180)
    passed: bool
    translation_se: float = 0.0     # standard error of translation_error
    heading_se_deg: float = 0.0     # standard error of heading_error_deg
    is_roll: bool = True
    forward_error: float = 0.0      # (sim dx - pub dx) / pub dx: the old, dx-only criterion

    @property
    def turn_error(self) -> float:
        """Heading error as a fraction of the published heading change (the turns' criterion)."""
        pub = math.degrees(abs(self.published[2]))
        return abs(self.heading_error_deg) / pub if pub else math.inf

    @property
    def within_noise(self) -> bool:
        """Whether the criterion band lies within 2 standard errors of the mean."""
        if not self.is_roll:
            pub = math.degrees(abs(self.published[2]))
            return abs(self.heading_error_deg) - 2 * self.heading_se_deg <= TURN_TOLERANCE * pub
        near = self.translation_error - 2 * self.translation_se <= TRANSLATION_TOLERANCE
        return near and abs(self.heading_error_deg) - 2 * self.heading_se_deg <= HEADING_TOLERANCE_DEG

    def row(self) -> str:
        s, p = self.sim, self.published
        verdict = "ok" if self.passed else ("miss, within 2 SE" if self.within_noise else "MISS")
        trans = f"{100 * self.translation_error:5.1f} +-{100 * self.translation_se:4.1f} %"
        head = f"{self.heading_error_deg:+6.1f} +-{self.heading_se_deg:4.1f} deg"
        if not self.is_roll:
            head += f" ({100 * self.turn_error:.0f} % of the turn)"
        return (f"{self.name:13s} {s[0]:+.3f} {s[1]:+.3f} {math.degrees(s[2]):+7.1f} | "
                f"{p[0]:+.3f} {p[1]:+.3f} {math.degrees(p[2]):+7.1f} | {trans}  {head}  {verdict}")

    def as_dict(self) -> dict:
        return {"name": self.name, "sim": list(self.sim), "published": list(self.published),
                "is_roll": self.is_roll, "translation_error": self.translation_error,
                "translation_se": self.translation_se, "heading_error_deg": self.heading_error_deg,
                "heading_se_deg": self.heading_se_deg, "turn_error": None if self.is_roll else self.turn_error,
                "forward_error": self.forward_error, "passed": self.passed, "within_noise": self.within_noise}


HEADER = ("primitive      sim dx  dy    dth(deg) | pub dx  dy    dth(deg) | "
          "translation err (+-SE)  heading err (+-SE)")


def summary(rows: list[Comparison]) -> str:
    """The count line under a comparison table."""
    n_ok, n_noise = sum(r.passed for r in rows), sum(r.within_noise and not r.passed for r in rows)
    return f"{n_ok} of {len(rows)} within the strict criteria; {n_noise} more within 2 standard errors of them"


def load_published(platform: str, path: Path = PUBLISHED_TABLES) -> PrimitiveLibrary:
    if not path.is_file():
        raise InputError(f"published tables {path} not found")
    return import_published(json.loads(path.read_text()), platform, str(path))


def compare_one(name: str, sim_mean, cov, samples: int, ref_mean, is_roll: bool) -> Comparison:
    """One primitive against its published mean (both planner frame); cov: the sim's 3 x 3 SE(2) covariance
    over `samples` runs."""
    n = max(1, int(samples or 1))
    ex, ey = sim_mean[0] - ref_mean[0], sim_mean[1] - ref_mean[1]
    pub_t, err = math.hypot(ref_mean[0], ref_mean[1]), math.hypot(ex, ey)
    # standard error of |e| along e (first order), as a fraction of the published translation
    ux, uy = (ex / err, ey / err) if err > 0 else (1.0, 0.0)
    var_e = ux * ux * cov[0][0] + 2 * ux * uy * cov[0][1] + uy * uy * cov[1][1]
    t_se = math.sqrt(max(var_e, 0.0) / n) / pub_t if pub_t else 0.0
    t_err = err / pub_t if pub_t else math.inf
    d = sim_mean[2] - ref_mean[2]
    dth = math.degrees(math.atan2(math.sin(d), math.cos(d)))
    dth_se = math.degrees(math.sqrt(max(cov[2][2], 0.0) / n))
    if is_roll:
        ok = t_err <= TRANSLATION_TOLERANCE and abs(dth) <= HEADING_TOLERANCE_DEG
    else:
        ok = abs(dth) <= TURN_TOLERANCE * math.degrees(abs(ref_mean[2]))
    fwd = (sim_mean[0] - ref_mean[0]) / ref_mean[0] if ref_mean[0] else math.inf
    return Comparison(name, tuple(sim_mean), tuple(ref_mean), t_err, dth, ok, t_se, dth_se, is_roll, fwd)


def compare(sim: PrimitiveLibrary, published: PrimitiveLibrary) -> list[Comparison]:
    return [compare_one(p.name, p.mean, p.cov, p.samples, published.by_name(p.name).mean, p.gait == "roll")
            for p in sim.primitives]
