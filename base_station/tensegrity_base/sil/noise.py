"""Per-primitive execution noise of the primitive-level SIL plant (the paper's Table II rows).

Table II gives the mean positional and angular error of executed primitives against the library.
The paper prints the positional column in "m", but the authors' simulator works in decimetres, so
0.20 is read as 0.020 m (data/reference/README.md). We draw, per executed primitive, an
isotropic 2-D Gaussian position error and a Gaussian heading error whose *mean magnitudes* equal
the table's means: for a 2-D isotropic Gaussian E|e| = sigma * sqrt(pi / 2) (Rayleigh), for a
1-D Gaussian E|e| = sigma * sqrt(2 / pi).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tensegrity_base.errors import InputError


@dataclass(frozen=True)
class NoiseModel:
    """Mean error magnitudes per primitive: `pos_m` (metres) and `ang_rad` (radians)."""

    name: str
    pos_m: float
    ang_rad: float

    @property
    def pos_sigma_m(self) -> float:
        return self.pos_m / math.sqrt(math.pi / 2.0)

    @property
    def ang_sigma_rad(self) -> float:
        return self.ang_rad / math.sqrt(2.0 / math.pi)

    def draw(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """One error (ex_m, ey_m, etheta_rad) in the world frame."""
        ex, ey = rng.normal(0.0, self.pos_sigma_m, size=2)
        return float(ex), float(ey), float(rng.normal(0.0, self.ang_sigma_rad))


# Table II rows (positional error read in decimetres -> metres; angular error in degrees).
PRESETS: dict[str, NoiseModel] = {
    "flat": NoiseModel("flat", 0.020, math.radians(4.72)),
    "drop": NoiseModel("drop", 0.026, math.radians(14.11)),
    "incline": NoiseModel("incline", 0.019, math.radians(19.37)),
    "granular": NoiseModel("granular", 0.023, math.radians(5.41)),
    "none": NoiseModel("none", 0.0, 0.0),
}


def noise_model(preset: str = "flat", pos_m: float | None = None, ang_deg: float | None = None) -> NoiseModel:
    """A preset, optionally with its position (m) or angle (deg) mean error overridden."""
    if preset not in PRESETS:
        raise InputError(f"noise preset {preset!r} is unknown; choose one of {', '.join(PRESETS)}")
    base = PRESETS[preset]
    if pos_m is not None and pos_m < 0 or ang_deg is not None and ang_deg < 0:
        raise InputError("noise: --noise-pos-m and --noise-ang-deg must be >= 0")
    return NoiseModel(
        base.name if pos_m is None and ang_deg is None else f"{base.name}+custom",
        base.pos_m if pos_m is None else float(pos_m),
        base.ang_rad if ang_deg is None else math.radians(ang_deg),
    )
