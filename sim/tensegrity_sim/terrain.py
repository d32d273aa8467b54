"""Ground models: flat, inclined, stepped (a drop) and friction patches (a granular-media proxy).

Each terrain answers `query(points)` for sphere centres (..., 3) with the signed distance from the
point to the ground solid (m, positive above), the outward unit normal there (..., 3), and a
friction multiplier (...). `planar` terrains are single planes, on which the rod-body contact
spheres (smaller than the caps) can never touch first, so the simulator skips them.
Spec strings for the command line: `flat`, `incline:DEG[:AZIMUTH_DEG]`, `step:EDGE_X_M:DROP_M`,
`patches:MU_SCALE:XMIN:XMAX:YMIN:YMAX[,...]` (patches on flat ground).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensegrity_base.errors import InputError


class Terrain:
    planar: bool = True

    def query(self, p: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError


@dataclass(frozen=True)
class Flat(Terrain):
    """The floor z = height."""

    height: float = 0.0
    planar = True

    def query(self, p):
        n = torch.zeros_like(p)
        n[..., 2] = 1.0
        return p[..., 2] - self.height, n, torch.ones_like(p[..., 2])

    def describe(self) -> str:
        return "flat" if self.height == 0 else f"flat at z = {self.height} m"


@dataclass(frozen=True)
class Incline(Terrain):
    """A plane through the origin rising at `angle_deg` towards azimuth `azimuth_deg` (from +x, ccw)."""

    angle_deg: float
    azimuth_deg: float = 0.0
    planar = True

    def normal(self, like: torch.Tensor) -> torch.Tensor:
        a, z = math.radians(self.angle_deg), math.radians(self.azimuth_deg)
        return like.new_tensor([-math.sin(a) * math.cos(z), -math.sin(a) * math.sin(z), math.cos(a)])

    def query(self, p):
        n = self.normal(p).expand_as(p)
        return (p * n).sum(-1), n, torch.ones_like(p[..., 2])

    def describe(self) -> str:
        return f"incline {self.angle_deg} deg rising towards azimuth {self.azimuth_deg} deg"


@dataclass(frozen=True)
class Step(Terrain):
    """Floor z = 0 for x < edge_x and z = -drop beyond it: a drop with a sharp edge along y."""

    edge_x: float
    drop: float
    planar = False

    def query(self, p):
        qx = p[..., 0] - self.edge_x
        qz = p[..., 2]
        # Signed distance to the upper block {x < edge, z < 0} (a 2-D corner in x-z).
        ox, oz = qx.clamp(min=0), qz.clamp(min=0)
        outside = torch.sqrt(ox * ox + oz * oz + 1e-18)
        corner = (qx > 0) & (qz > 0)
        d_up = torch.where(corner, outside, torch.maximum(qx, qz))
        n_up = torch.stack((
            torch.where(corner, ox / outside, (qx >= qz).to(p.dtype)),
            torch.zeros_like(qx),
            torch.where(corner, oz / outside, (qx < qz).to(p.dtype)),
        ), dim=-1)
        d_low = p[..., 2] + self.drop
        n_low = torch.zeros_like(p)
        n_low[..., 2] = 1.0
        use_up = d_up < d_low
        d = torch.where(use_up, d_up, d_low)
        n = torch.where(use_up.unsqueeze(-1), n_up, n_low)
        return d, n, torch.ones_like(d)

    def describe(self) -> str:
        return f"step: drop of {self.drop} m beyond x = {self.edge_x} m"


@dataclass(frozen=True)
class FrictionPatches(Terrain):
    """Another terrain with rectangles (xmin, xmax, ymin, ymax) whose friction is scaled."""

    base: Terrain
    patches: tuple[tuple[float, float, float, float, float], ...]  # (mu_scale, xmin, xmax, ymin, ymax)

    @property
    def planar(self) -> bool:  # type: ignore[override]
        return self.base.planar

    def query(self, p):
        d, n, mu = self.base.query(p)
        for scale, x0, x1, y0, y1 in self.patches:
            inside = (p[..., 0] >= x0) & (p[..., 0] <= x1) & (p[..., 1] >= y0) & (p[..., 1] <= y1)
            mu = torch.where(inside, mu * scale, mu)
        return d, n, mu

    def describe(self) -> str:
        return f"{self.base.describe()} with {len(self.patches)} friction patch(es)"


def parse_terrain(spec: str) -> Terrain:
    """Terrain from a spec string (see the module docstring); InputError names the bad part."""
    spec = spec.strip()
    kind, _, rest = spec.partition(":")
    try:
        if kind == "flat":
            return Flat(float(rest) if rest else 0.0)
        if kind == "incline":
            vals = [float(v) for v in rest.split(":")]
            return Incline(vals[0], vals[1] if len(vals) > 1 else 0.0)
        if kind == "step":
            edge, drop = (float(v) for v in rest.split(":"))
            if not 0 < drop <= 1.0:
                raise InputError(f"terrain {spec!r}: drop must be in (0, 1] m, got {drop}")
            return Step(edge, drop)
        if kind == "patches":
            patches = []
            for item in rest.split(","):
                s, x0, x1, y0, y1 = (float(v) for v in item.split(":"))
                patches.append((s, x0, x1, y0, y1))
            return FrictionPatches(Flat(), tuple(patches))
    except (ValueError, IndexError):
        raise InputError(f"terrain {spec!r}: could not read the numbers after {kind!r}") from None
    raise InputError(f"terrain {spec!r}: kind must be flat, incline, step or patches")
