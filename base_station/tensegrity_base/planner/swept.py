"""Swept-area covers: the floor a footprint sweeps during each primitive, covered by discs once.

For each primitive the footprint is placed at its start and at the K motion samples (start frame);
the convex hull of those polygons (a superset of their union, and equal to it for a straight motion,
since a convex shape swept along a segment stays convex) is covered like a single footprint (a
bounding disc, a coarse k-means cover, a tight cover of small discs; see footprint.disc_cover). Checking a whole motion then costs
one look-up per disc of the union instead of K times the footprint's discs, and overlapping
positions are not checked twice. The collision margin (look-up error + half the motion step) still
applies, because the union is of samples ``step`` apart, not of the continuous motion.

Disc sets are padded to one length per level (repeating a primitive's own first disc), so all
primitives are tested in one numpy call.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from tensegrity_base.planner.footprint import Footprint, coarse_cover, disc_cover
from tensegrity_base.planner.motion import MotionTable


def _pad(sets: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    n = max(len(r) for _, r in sets)
    cs = np.stack([np.concatenate([c, np.repeat(c[:1], n - len(c), axis=0)]) for c, _ in sets])
    rs = np.stack([np.concatenate([r, np.repeat(r[:1], n - len(r))]) for _, r in sets])
    return cs, rs


@dataclass(frozen=True)
class SweptCovers:
    """Per primitive (P of them), in the start frame (m): ``center`` (P, 2) and ``radius`` (P,) of a
    disc holding the whole swept area; ``coarse_c`` (P, C, 2), ``coarse_r`` (P, C); ``fine_c``
    (P, M, 2), ``fine_r`` (P, M)."""

    center: np.ndarray
    radius: np.ndarray
    coarse_c: np.ndarray
    coarse_r: np.ndarray
    fine_c: np.ndarray
    fine_r: np.ndarray

    @classmethod
    def build(cls, footprint: Footprint, motions: MotionTable, cell: float = 0.015, n_coarse: int = 8
              ) -> SweptCovers:
        centers, radii, coarse, fine = [], [], [], []
        for p in range(len(motions.names)):
            poses = np.concatenate([np.zeros((1, 3)), motions.samples[p]])
            polys = []
            for x, y, th in poses:
                c, s = np.cos(th), np.sin(th)
                polys.append(footprint.polygon @ np.array([[c, s], [-s, c]]) + np.array([x, y]))
            allv = np.concatenate(polys)
            hull = [allv[ConvexHull(allv).vertices]]
            mid = 0.5 * (allv.min(axis=0) + allv.max(axis=0))
            centers.append(mid)
            radii.append(float(np.max(np.hypot(*(allv - mid).T))))
            coarse.append(coarse_cover(hull, n_coarse, step=0.006))
            fine.append(disc_cover(hull, cell, 8))
        coarse_c, coarse_r = _pad(coarse)
        fine_c, fine_r = _pad(fine)
        return cls(np.array(centers), np.array(radii), coarse_c, coarse_r, fine_c, fine_r)
