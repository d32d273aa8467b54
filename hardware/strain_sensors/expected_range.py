#!/usr/bin/env python3
"""Expected capacitance and MPR121 counts of each strain sensor over its working lengths.

From the reference calibration (C[pF] = m * L[mm] + b per tendon,
the base station's packaged data/reference/strain_calibration_open_source_platform.json) and the robot file's calibration
lengths (strain_sensors.calibration_points_mm: actuated 100-220 mm, passive 250-330 mm) it prints,
per tendon, C at both ends of its range and the MPR121 counts there (counts = 13033 / C at 42 uA,
1 us, 3.3 V: strain_sensors.capacitance_from_mpr121), plus the band every sensor must fall in.
A sensor tested before fitting (README.md here) should read inside that band at the same
lengths. Exit 2 (message naming the file) when an input is missing or malformed.

    python hardware/strain_sensors/expected_range.py
    python hardware/strain_sensors/expected_range.py --json
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "base_station" / "tensegrity_base" / "data" / "reference"  # packaged copies of the published facts
K_COUNTS_PF = 42.0 * 1.0 * 1024.0 / 3.3  # MPR121 at 42 uA, 1 us, 3.3 V: counts = K / C


def expected(robot: dict, cal: dict) -> dict:
    pts = robot["strain_sensors"]["calibration_points_mm"]
    actuated = set(robot["tendons"]["actuated"])
    rows = []
    for t, (m, b) in enumerate(zip(cal["m"], cal["b"], strict=True)):
        kind = "actuated" if t in actuated else "passive"
        lo, hi = min(pts[kind]), max(pts[kind])
        c_lo, c_hi = m * lo + b, m * hi + b
        rows.append({"tendon": t, "kind": kind, "len_mm": [lo, hi], "pf": [round(c_lo, 1), round(c_hi, 1)],
                     "pf_per_mm": round(m, 4), "counts": [round(K_COUNTS_PF / c_hi), round(K_COUNTS_PF / c_lo)]})
    band = [min(r["pf"][0] for r in rows), max(r["pf"][1] for r in rows)]
    slope = [min(r["pf_per_mm"] for r in rows), max(r["pf_per_mm"] for r in rows)]
    return {"tendons": rows, "band_pf": band, "pf_per_mm": slope}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", type=Path, default=REFERENCE, help="folder with robot_3bar.json and the calibration")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args(argv)
    paths = {"robot": args.reference / "robot_3bar.json",
             "cal": args.reference / "strain_calibration_open_source_platform.json"}
    try:
        robot, cal = (json.loads(paths[k].read_text()) for k in ("robot", "cal"))
        out = expected(robot, cal)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"expected_range.py: cannot read {paths['robot']} / {paths['cal']}: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{'tendon':>6} {'kind':<9} {'length mm':>11} {'C pF':>12} {'pF/mm':>7} {'counts':>10}")
    for r in out["tendons"]:
        print(f"{r['tendon']:>6} {r['kind']:<9} {r['len_mm'][0]:>5}-{r['len_mm'][1]:<5} "
              f"{r['pf'][0]:>5.1f}-{r['pf'][1]:<6.1f} {r['pf_per_mm']:>7.4f} {r['counts'][0]:>4}-{r['counts'][1]:<5}")
    print(f"every sensor: {out['band_pf'][0]:.1f}-{out['band_pf'][1]:.1f} pF at the MPR121 (lead included), "
          f"{out['pf_per_mm'][0]:.3f}-{out['pf_per_mm'][1]:.3f} pF per mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
