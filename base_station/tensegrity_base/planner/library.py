"""Motion-primitive libraries: our versioned JSON format, and the importer for the published tables.

Our format (contract shared with the simulator and the daemon)::

    {"version": 1, "kind": "tensegrity-primitive-library", "platform": "open_source_platform",
     "frame": "planner: x forward roll, y left, theta ccw (rad)",
     "source": {"kind": "imported" | "simulated", "from": ..., "generator": ..., "generated": ..., "params": {}},
     "primitives": [{"name": "roll_100_100", "gait": "roll", "ranges_mm": [100, 100],
                     "mean": [dx_m, dy_m, dtheta_rad], "cov": [[3x3]], "duration_s": 5.1,
                     "max_cap_height_m": 0.205, "samples": 1}, ...]}

``mean`` is the SE(2) change in the robot's frame at the start of the primitive (planner frame: x is
the forward-roll direction, y 90 degrees counter-clockwise from it, theta counter-clockwise).

``data/reference/primitive_tables.json`` uses another body frame (+x principal axis, +y rolling
direction), so the importer rotates by -90 degrees: ours (dx, dy) = (published t_y, -published t_x),
dtheta unchanged. The published tables carry no durations or spreads; the importer estimates the
duration from the number of target shapes of the gait (robot_3bar.json ``gaits_normalised``) at the
1.7 s per shape that a simulated roll takes (data/reference/README.md: 513 steps, 5.1 s for three
shapes), and derives the covariance from the paper's Table II flat-ground errors (see
``TABLE_II_COV``) with ``samples`` = 1. Both choices are recorded in ``source``. Every number read
must be finite: a NaN or inf is an InputError naming the platform, primitive and field.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from tensegrity_base.data_files import read_json
from tensegrity_base.errors import InputError

LIBRARY_VERSION = 1
LIBRARY_KIND = "tensegrity-primitive-library"
PLANNER_FRAME = "planner: x forward roll, y left, theta ccw (rad)"
GAITS = ("roll", "cw", "ccw")
DEFAULT_PLATFORM = "open_source_platform"
SECONDS_PER_TARGET_SHAPE = 5.1 / 3
# Number of target shapes per gait, robot_3bar.json gaits_normalised (roll 3, cw 4, ccw 4).
SHAPES_PER_GAIT = {"roll": 3, "cw": 4, "ccw": 4}
# Execution covariance for imported tables, from Table II (flat ground): mean position error 0.020 m,
# mean heading error 4.72 deg. For an isotropic 2-D Gaussian position error of per-axis sigma the mean
# error length is sigma * sqrt(pi / 2); for a zero-mean Gaussian heading error the mean |error| is
# sigma * sqrt(2 / pi). So sigma_xy = 0.020 / 1.2533 = 0.0160 m and sigma_theta = 4.72 deg / 0.7979 =
# 5.92 deg = 0.1033 rad, uncorrelated, the same for every primitive.
TABLE_II_SIGMA_XY_M = 0.020 / math.sqrt(math.pi / 2)
TABLE_II_SIGMA_TH_RAD = math.radians(4.72) / math.sqrt(2 / math.pi)
TABLE_II_COV = ((TABLE_II_SIGMA_XY_M ** 2, 0.0, 0.0), (0.0, TABLE_II_SIGMA_XY_M ** 2, 0.0),
                (0.0, 0.0, TABLE_II_SIGMA_TH_RAD ** 2))
TABLE_II_COV_RULE = ("not published: derived from Table II flat ground (mean position error 0.020 m, mean "
                     "heading error 4.72 deg) as an isotropic Gaussian: sigma_xy = 0.020 / sqrt(pi/2) = 0.0160 m, "
                     "sigma_theta = 4.72 deg / sqrt(2/pi) = 0.1033 rad, uncorrelated")
# The order the paper numbers the 11 primitives in (Table I): 0..8 the rolls, 9 cw, 10 ccw.
PUBLISHED_ORDER = ("roll_100_100", "roll_100_120", "roll_100_140", "roll_120_100", "roll_120_120",
                   "roll_120_140", "roll_140_100", "roll_140_120", "roll_140_140", "cw", "ccw")


@dataclass(frozen=True)
class Primitive:
    """One motion primitive: predicted SE(2) change (m, m, rad) in the robot frame at its start."""

    name: str
    gait: str
    ranges_mm: tuple[int, int]
    mean: tuple[float, float, float]
    cov: tuple[tuple[float, ...], ...]
    duration_s: float
    max_cap_height_m: float
    samples: int = 1

    @property
    def distance_m(self) -> float:
        """Length of the translation (m)."""
        return math.hypot(self.mean[0], self.mean[1])

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "gait": self.gait, "ranges_mm": list(self.ranges_mm),
                "mean": list(self.mean), "cov": [list(r) for r in self.cov], "duration_s": self.duration_s,
                "max_cap_height_m": self.max_cap_height_m, "samples": self.samples}


@dataclass(frozen=True)
class PrimitiveLibrary:
    """A platform's primitives plus a record of where they came from."""

    platform: str
    primitives: tuple[Primitive, ...]
    source: dict[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.primitives]

    def means(self) -> np.ndarray:
        """Mean SE(2) changes, shape (P, 3)."""
        return np.array([p.mean for p in self.primitives], dtype=float)

    def durations(self) -> np.ndarray:
        """Durations (s), shape (P,)."""
        return np.array([p.duration_s for p in self.primitives], dtype=float)

    def by_name(self, name: str) -> Primitive:
        for p in self.primitives:
            if p.name == name:
                return p
        raise InputError(f"primitive library ({self.platform}): no primitive named {name!r}; have {self.names}")

    def subset(self, selection: Sequence[int | str]) -> PrimitiveLibrary:
        """A library of the given primitives, by index (paper numbering when imported) or name."""
        chosen = [self.primitives[s] if isinstance(s, int) else self.by_name(s) for s in selection]
        return replace(self, primitives=tuple(chosen))


# --------------------------------------------------------------------- import of the published tables
def _ranges_from_name(name: str) -> tuple[int, int]:
    m = re.fullmatch(r"roll_(\d+)_(\d+)", name)
    return (int(m.group(1)), int(m.group(2))) if m else (100, 100)


def published_to_planner(t_m: Sequence[float], dtheta: float) -> tuple[float, float, float]:
    """Rotate a published body-frame change (t_x, t_y) into the planner frame: (t_y, -t_x, dtheta)."""
    return (float(t_m[1]), -float(t_m[0]), float(dtheta))


def import_published(data: dict[str, Any], platform: str = DEFAULT_PLATFORM, source: str = "primitive_tables.json"
                     ) -> PrimitiveLibrary:
    """Build a library from the parsed ``primitive_tables.json`` for one platform, in the paper's order."""
    if platform not in data:
        raise InputError(f"{source}: platform {platform!r} not found; have {sorted(data)}")
    table = data[platform]
    order = [n for n in PUBLISHED_ORDER if n in table] + sorted(n for n in table if n not in PUBLISHED_ORDER)
    prims = []
    for name in order:
        row = table[name]
        where = f"{source}: {platform}.{name}"
        try:
            R = np.asarray(row["R"], dtype=float)
            t_m = [float(v) for v in row["t_m"]]
            height = float(row["max_cap_height_m"])
            if len(t_m) < 2:
                raise ValueError(f"t_m has {len(t_m)} values")
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: missing or malformed field ({exc})") from exc
        gait = "roll" if name.startswith("roll") else name
        if gait not in GAITS:
            raise InputError(f"{where}: cannot tell the gait of primitive {name!r}")
        dtheta = math.atan2(R[1, 0], R[0, 0])
        mean = published_to_planner(t_m, dtheta)
        for label, v in (("R", R), ("t_m", np.asarray(t_m, dtype=float)), ("max_cap_height_m", height)):
            if not np.all(np.isfinite(v)):
                raise InputError(f"{where}.{label}: expected finite numbers, got {row[label]!r}")
        if R.shape != (3, 3) and R.shape != (2, 2):
            raise InputError(f"{where}.R: expected a 3x3 rotation matrix, got shape {R.shape}")
        prims.append(Primitive(name, gait, _ranges_from_name(name), mean, TABLE_II_COV,
                               SHAPES_PER_GAIT[gait] * SECONDS_PER_TARGET_SHAPE, height, 1))
    src = {"kind": "imported", "from": source, "generator": "tensegrity_base.planner.library.import_published",
           "generated": _dt.date.today().isoformat(),
           "params": {"frame_rotation": "ours (dx, dy) = (published t_y, -published t_x)",
                      "duration_rule": f"{SECONDS_PER_TARGET_SHAPE:.3f} s per gait target shape",
                      "covariance": TABLE_II_COV_RULE}}
    return PrimitiveLibrary(platform, tuple(prims), src)


# --------------------------------------------------------------------- our format
def _parse_primitive(d: Any, where: str) -> Primitive:
    if not isinstance(d, dict):
        raise InputError(f"{where}: expected a mapping, got {d!r}")
    for key in ("name", "gait", "mean", "duration_s"):
        if key not in d:
            raise InputError(f"{where}.{key}: missing field")
    if d["gait"] not in GAITS:
        raise InputError(f"{where}.gait: unknown gait {d['gait']!r} (known: {', '.join(GAITS)})")
    try:
        mean = tuple(float(v) for v in d["mean"])
        cov = np.asarray(d.get("cov", np.zeros((3, 3))), dtype=float)
        duration = float(d["duration_s"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: malformed number ({exc})") from exc
    if len(mean) != 3 or not all(math.isfinite(v) for v in mean):
        raise InputError(f"{where}.mean: expected [dx_m, dy_m, dtheta_rad], got {d['mean']!r}")
    if cov.shape != (3, 3) or not np.all(np.isfinite(cov)):
        raise InputError(f"{where}.cov: expected a 3x3 matrix, got {d.get('cov')!r}")
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"{where}.duration_s: must be a positive finite number, got {duration}")
    try:
        height = float(d.get("max_cap_height_m", 0.0))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}.max_cap_height_m: malformed number ({exc})") from exc
    if not math.isfinite(height):
        raise InputError(f"{where}.max_cap_height_m: expected a finite number, got {height}")
    ranges = d.get("ranges_mm", [100, 100])
    if (not isinstance(ranges, list | tuple) or len(ranges) != 2
            or not all(_whole_number(v) and v >= 0 for v in ranges)):
        raise InputError(f"{where}.ranges_mm: expected two whole non-negative numbers (mm), got {ranges!r}")
    samples = d.get("samples", 1)
    if not (_whole_number(samples) and samples >= 1):
        raise InputError(f"{where}.samples: expected a whole number of at least 1, got {samples!r}")
    return Primitive(str(d["name"]), d["gait"], (int(ranges[0]), int(ranges[1])), mean,  # type: ignore[arg-type]
                     tuple(tuple(float(v) for v in r) for r in cov), duration, height, int(samples))


def _whole_number(v: Any) -> bool:
    """An int, or a float with no fraction (JSON writers may write 100.0); NaN, inf and bools are not."""
    if isinstance(v, bool):
        return False
    return isinstance(v, int) or (isinstance(v, float) and math.isfinite(v) and v == int(v))


def library_from_dict(data: dict[str, Any], source: str = "<memory>") -> PrimitiveLibrary:
    """Validate and build a library from our parsed JSON format."""
    if data.get("version") != LIBRARY_VERSION:
        raise InputError(f"{source}: version: unknown library version {data.get('version')!r} "
                         f"(this reader knows {LIBRARY_VERSION})")
    if data.get("kind") != LIBRARY_KIND:
        raise InputError(f"{source}: kind: expected {LIBRARY_KIND!r}, got {data.get('kind')!r}")
    prims = data.get("primitives")
    if not isinstance(prims, list) or not prims:
        raise InputError(f"{source}: primitives: expected a non-empty list")
    parsed = tuple(_parse_primitive(p, f"{source}: primitives[{i}]") for i, p in enumerate(prims))
    names = [p.name for p in parsed]
    if len(set(names)) != len(names):
        raise InputError(f"{source}: primitives: duplicate names in {names}")
    return PrimitiveLibrary(str(data.get("platform", "")), parsed, dict(data.get("source", {})))


def library_to_dict(lib: PrimitiveLibrary) -> dict[str, Any]:
    return {"version": LIBRARY_VERSION, "kind": LIBRARY_KIND, "platform": lib.platform, "frame": PLANNER_FRAME,
            "source": lib.source, "primitives": [p.to_dict() for p in lib.primitives]}


def load_library(path: str | Path, platform: str | None = None) -> PrimitiveLibrary:
    """Read our library format, or ``data/reference/primitive_tables.json`` through the importer
    (``platform`` picks the build, default open_source_platform). For our format, a given
    ``platform`` must match the file's."""
    p = Path(path)
    data = read_json(p)
    if "version" not in data and "kind" not in data:
        return import_published(data, platform or DEFAULT_PLATFORM, str(p))
    lib = library_from_dict(data, str(p))
    if platform is not None and lib.platform != platform:
        raise InputError(f"{p}: platform: file holds {lib.platform!r}, asked for {platform!r}")
    return lib


def save_library(lib: PrimitiveLibrary, path: str | Path) -> None:
    """Write ``lib`` in our format."""
    Path(path).write_text(json.dumps(library_to_dict(lib), indent=1) + "\n")
