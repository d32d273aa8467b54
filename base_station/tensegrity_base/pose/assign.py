"""Automatic labelling: which blob is which cap of its rod, geometry first, with no clicks.

The colour says the rod (and `choose_pair` keeps only a pair of blobs at the rod length). Which end
is which is decided by the tendons. Every labelling (two ends per rod, so at most 8) is checked
against the geometry first:

- with strain lengths, each seen tendon's length must match its sensor within `strain_gate_sigma`
  standard deviations (sensor calibration residual and cap-fit noise together), and the labelling's
  chi-square is its score;
- without, every seen tendon must lie inside the physical tendon range, and the score is the total
  tendon length: in a tensioned tensegrity the nine tendons are the short links and the three
  remaining cap pairs (0-5, 1-2, 3-4) are longer (true on every reference shape, by at least
  4.5 cm in total; a swapped rod puts a "tendon" at 24 cm or more on all of them).

Labellings that fit and score within a tie margin of the best are ties. Only among ties may the
motion prior (the last valid estimate) choose; with no prior, ties make the labelling ambiguous and
the frame invalid rather than a coin toss. The motion prior can never pick a labelling that does
not fit the rods and tendons.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from tensegrity_base.pose.geometry import RobotGeometry
from tensegrity_base.pose.register import CapFit

#: chi-square margin (strain) and total-length margin (no strain, metres) within which two
#: labellings are a tie that only the motion prior may break
STRAIN_TIE_CHI2 = 9.0
TOPOLOGY_TIE_M = 0.02


@dataclass(frozen=True)
class Labelling:
    """fits[i] is the fit of cap i, or None where cap i was not seen; cost is the geometric score;
    ambiguous says why no labelling could be chosen ("" when one was)."""

    fits: tuple[CapFit | None, ...]
    cost: float
    ambiguous: str = ""


def choose_pair(fits: list[CapFit], rod_length_m: float, tolerance_m: float = 0.03) -> list[CapFit]:
    """At most two fits of one colour: the pair whose distance best matches the rod length, or the
    single most confident fit when no pair does."""
    if len(fits) <= 1:
        return list(fits)
    best, best_err = None, tolerance_m
    for a, b in itertools.combinations(fits[:5], 2):
        err = abs(float(np.linalg.norm(a.centre - b.centre)) - rod_length_m)
        if err < best_err:
            best, best_err = [a, b], err
    return best if best is not None else [max(fits, key=lambda f: f.confidence)]


def _options(rod_fits: list[CapFit]) -> list[tuple[CapFit | None, CapFit | None]]:
    if len(rod_fits) == 2:
        a, b = rod_fits
        return [(a, b), (b, a)]
    if len(rod_fits) == 1:
        return [(rod_fits[0], None), (None, rod_fits[0])]
    return [(None, None)]


def _geometric_cost(fits: tuple, geometry: RobotGeometry, strain_m: np.ndarray | None, sigma_m: float,
                    gate_sigma: float, tendon_range_m: tuple[float, float]) -> float | None:
    """The labelling's score, or None when some seen tendon does not fit."""
    cost = 0.0
    for t, (i, j) in enumerate(geometry.tendon_pairs):
        fi, fj = fits[i], fits[j]
        if fi is None or fj is None:
            continue
        d = float(np.linalg.norm(fi.centre - fj.centre)) - geometry.tendon_offset_m
        if strain_m is not None:
            if not np.isfinite(strain_m[t]):
                continue
            z = (d - strain_m[t]) / sigma_m
            if abs(z) > gate_sigma:
                return None
            cost += z * z
        else:
            if not tendon_range_m[0] <= d <= tendon_range_m[1]:
                return None
            cost += d
    return cost


def label_caps(per_rod: list[list[CapFit]], geometry: RobotGeometry, strain_m: np.ndarray | None = None,
               strain_sigma_m: float = 0.006, previous: np.ndarray | None = None,
               motion_sigma_m: float = 0.05, strain_gate_sigma: float = 4.0,
               tendon_range_m: tuple[float, float] = (0.115, 0.270)) -> Labelling | None:
    """Best labelling of per-rod fits (each list at most two long) as caps 0..5, or None when no
    labelling fits the rods and tendons. A returned labelling with `ambiguous` set tied with
    another and there was no motion prior to choose."""
    scored: list[tuple[float, tuple]] = []
    for combo in itertools.product(*(_options(f) for f in per_rod)):
        fits = tuple(f for pair in combo for f in pair)
        cost = _geometric_cost(fits, geometry, strain_m, strain_sigma_m, strain_gate_sigma, tendon_range_m)
        if cost is not None:
            scored.append((cost, fits))
    if not scored:
        return None
    scored.sort(key=lambda s: s[0])
    best_cost = scored[0][0]
    margin = STRAIN_TIE_CHI2 if strain_m is not None else TOPOLOGY_TIE_M
    ties = [s for s in scored if s[0] <= best_cost + margin and _differs(s[1], scored[0][1])] + [scored[0]]
    if len(ties) == 1:
        return Labelling(scored[0][1], best_cost)
    if previous is None:
        what = "the strain lengths" if strain_m is not None else "the tendon lengths"
        return Labelling(scored[0][1], best_cost, f"{len(ties)} labellings of the caps fit the rods and {what} "
                                                  "equally well (robot seen from an unhelpful angle, or a cap hidden)")

    def motion(fits: tuple) -> float:
        return sum(float(np.sum((f.centre - previous[i]) ** 2)) for i, f in enumerate(fits) if f is not None)

    cost, fits = min(ties, key=lambda s: motion(s[1]))
    return Labelling(fits, cost)


def _differs(a: tuple, b: tuple) -> bool:
    """True when two labellings put a different fit on some cap (the same labelling is no tie)."""
    return any(x is not y for x, y in zip(a, b, strict=True))
