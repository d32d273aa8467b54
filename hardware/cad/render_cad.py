#!/usr/bin/env python3
"""Render every printed part of a strut to STL with OpenSCAD, parameterised from robot_3bar.json.

Steps: write params.scad from the robot file (make_params.py), copy the part sources next to it in
a build folder, run `openscad -o PART.stl PART.scad` for each part, and check each result: exit
status 0, no OpenSCAD WARNING (an undefined variable renders silently wrong), a non-empty STL
with facets. Prints one line per part with its facet count and bounding box in millimetres.

    python hardware/cad/render_cad.py                        # STLs into build/cad/ (not committed)
    python hardware/cad/render_cad.py --out /tmp/stl --fn 24  # coarser and faster
    python hardware/cad/render_cad.py --robot my_robot.json  # another robot's dimensions
    python hardware/cad/render_cad.py --preview parts.png    # and a picture of every part
"""
from __future__ import annotations

import argparse
import importlib.util
import re
import shutil
import struct
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

HERE = Path(__file__).resolve().parent
PARTS = ("end_cap", "winch", "motor_enclosure", "electronics_enclosure", "electronics_lid")
LIBRARIES = ("common.scad",)


@dataclass(frozen=True)
class StlInfo:
    """Facet count and axis-aligned bounding box (mm) of an STL file."""

    facets: int
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    closed: bool = False  # every edge shared by exactly two facets (a watertight, manifold mesh)

    @property
    def size(self) -> tuple[float, float, float]:
        return tuple(h - lo for lo, h in zip(self.lo, self.hi, strict=True))


def read_stl(path: Path) -> StlInfo:
    """Parse an ASCII or binary STL (OpenSCAD writes ASCII) into facet count and bounding box."""
    data = path.read_bytes()
    vertices: list[tuple[float, float, float]] = []
    if data[:5] == b"solid" and b"facet" in data[:1000]:
        for m in re.finditer(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data):
            vertices.append(tuple(float(v) for v in m.groups()))
        facets = len(vertices) // 3
    else:
        if len(data) < 84:
            return StlInfo(0, (0.0,) * 3, (0.0,) * 3)
        facets = struct.unpack_from("<I", data, 80)[0]
        for i in range(facets):
            rec = struct.unpack_from("<12f", data, 84 + 50 * i)
            vertices += [rec[3:6], rec[6:9], rec[9:12]]
    if not vertices:
        return StlInfo(0, (0.0,) * 3, (0.0,) * 3)
    lo = tuple(min(v[k] for v in vertices) for k in range(3))
    hi = tuple(max(v[k] for v in vertices) for k in range(3))
    return StlInfo(facets, lo, hi, _closed(vertices))


def _closed(vertices: list[tuple[float, float, float]]) -> bool:
    """True when each undirected edge of the triangle soup appears in exactly two triangles."""
    keyed = [tuple(round(c, 4) for c in v) for v in vertices]
    edges: Counter = Counter()
    for i in range(0, len(keyed) - 2, 3):
        a, b, c = keyed[i:i + 3]
        for e in ((a, b), (b, c), (c, a)):
            edges[frozenset(e)] += 1
    return bool(edges) and all(n == 2 for n in edges.values())


def _make_params_module():
    spec = importlib.util.spec_from_file_location("tg_make_params", HERE / "make_params.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class RenderError(RuntimeError):
    """OpenSCAD failed or produced an unusable STL; the message names the part."""


def render_all(out: Path, robot: Path | None = None, fn: int | None = None, openscad: str = "openscad",
               parts: tuple[str, ...] = PARTS, progress: bool = True) -> dict[str, StlInfo]:
    """Render `parts` into `out` (STLs) with sources in `out/src`; returns StlInfo per part."""
    mp = _make_params_module()
    src = out / "src"
    src.mkdir(parents=True, exist_ok=True)
    mp.write_params(src / "params.scad", robot or mp.DEFAULT_ROBOT)
    for name in LIBRARIES + tuple(f"{p}.scad" for p in PARTS):
        shutil.copyfile(HERE / name, src / name)
    results: dict[str, StlInfo] = {}
    for part in tqdm(parts, desc="openscad", unit="part", disable=not progress):
        stl = out / f"{part}.stl"
        cmd = [openscad, "-o", str(stl)]
        if fn is not None:
            cmd += ["-D", f"$fn={int(fn)}"]
        cmd.append(str(src / f"{part}.scad"))
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RenderError(f"{part}.scad: openscad exited {r.returncode}: {r.stderr.strip()[-800:]}")
        warnings = [ln for ln in r.stderr.splitlines() if "WARNING" in ln or "ERROR" in ln]
        if warnings:
            raise RenderError(f"{part}.scad: openscad warned: {'; '.join(warnings[:5])}")
        info = read_stl(stl)
        if info.facets == 0:
            raise RenderError(f"{part}.scad: {stl} has no facets")
        if not info.closed:
            raise RenderError(f"{part}.scad: {stl} is not a closed mesh (an edge is not shared by two facets)")
        results[part] = info
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=HERE.parents[1] / "build" / "cad",
                    help="output folder for the STLs (default: build/cad/ of the repository)")
    ap.add_argument("--robot", type=Path, default=None, help="robot file (default: the base station's packaged reference/robot_3bar.json)")
    ap.add_argument("--fn", type=int, default=None, help="override OpenSCAD's $fn (facets per circle) for every part")
    ap.add_argument("--part", action="append", choices=PARTS, help="render only this part (repeatable)")
    ap.add_argument("--openscad", default="openscad", help="OpenSCAD executable (default: openscad on PATH)")
    ap.add_argument("--preview", type=Path, default=None, help="also draw all rendered parts into this PNG")
    args = ap.parse_args(argv)
    if shutil.which(args.openscad) is None:
        print(f"render_cad.py: '{args.openscad}' not found; install openscad (scripts/setup.sh does)", file=sys.stderr)
        return 2
    try:
        results = render_all(args.out, args.robot, args.fn, args.openscad, tuple(args.part or PARTS))
    except (RenderError, OSError, ValueError) as exc:
        print(f"render_cad.py: {exc}", file=sys.stderr)
        return 1
    for part, info in results.items():
        size = " x ".join(f"{s:.1f}" for s in info.size)
        print(f"{part:<22} {info.facets:>6} facets  {size} mm  -> {args.out / (part + '.stl')}")
    if args.preview is not None:
        spec = importlib.util.spec_from_file_location("tg_cad_preview", HERE / "preview.py")
        assert spec and spec.loader
        preview = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(preview)
        print(f"wrote {preview.contact_sheet([args.out / f'{p}.stl' for p in results], args.preview)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
