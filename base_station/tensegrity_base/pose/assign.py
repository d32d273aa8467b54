"""Automatic initialisation: which blob is which cap of its rod, with no clicks.

The colour says the rod; the end is decided by the tendon topology. Every labelling (two ends per
rod, so at most 8) is scored: with strain lengths, by how well the caps' distances match the
measured tendon lengths; without, by the total tendon length, because in a tensioned tensegrity
the nine tendons are the short links and the three remaining cap pairs (0-5, 1-2, 3-4) are longer
(true on every reference shape, by at least 5 cm in total). A recent valid estimate adds a motion
term so that a tracked robot keeps its labels.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from tensegrity_base.pose.geometry import RobotGeometry
from tensegrity_base.pose.register import CapFit

NOMINAL_TENDON_M = 0.2  # stands in for the length of an unseen tendon when comparing labellings


@dataclass(frozen=True)
class Labelling:
    """fits[i] is the fit of cap i, or None where cap i was not seen; cost is the score used."""

    fits: tuple[CapFit | None, ...]
    cost: float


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


def label_caps(per_rod: list[list[CapFit]], geometry: RobotGeometry, strain_m: np.ndarray | None = None,
               strain_sigma_m: float = 0.006, previous: np.ndarray | None = None,
               motion_sigma_m: float = 0.05) -> Labelling:
    """Best labelling of per-rod fits (each list at most two long) as caps 0..5."""
    pairs = np.asarray(geometry.tendon_pairs)
    best: Labelling | None = None
    for combo in itertools.product(*(_options(f) for f in per_rod)):
        fits = tuple(f for pair in combo for f in pair)
        cost = 0.0
        for t, (i, j) in enumerate(pairs):
            fi, fj = fits[i], fits[j]
            if fi is None or fj is None:
                if strain_m is None:
                    cost += NOMINAL_TENDON_M / 0.02
                continue
            d = float(np.linalg.norm(fi.centre - fj.centre)) - geometry.tendon_offset_m
            if strain_m is not None and np.isfinite(strain_m[t]):
                cost += ((d - strain_m[t]) / strain_sigma_m) ** 2
            elif strain_m is None:
                cost += d / 0.02
        if previous is not None:
            for i, f in enumerate(fits):
                if f is not None:
                    cost += float(np.sum((f.centre - previous[i]) ** 2)) / motion_sigma_m ** 2
        if best is None or cost < best.cost:
            best = Labelling(fits, cost)
    assert best is not None
    return best
