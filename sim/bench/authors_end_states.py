"""What the authors' own simulated end caps say about the published library's conventions.

For each primitive of base_station/tensegrity_base/data/reference/open_source_platform_primitive_endcaps.json (the authors'
simulated start and end caps, decimetres) this prints

* the SE(2) change our `states.se2_pose` / `se2_delta` read off those caps, beside the published
  table entry rotated into the planner frame (they agree: frames and signs are not the cause of the
  validation misses), and the start and end ground faces;
* for the rolls, each actuated tendon's end length minus its largest possible length (100 + RANGE
  mm) under two readings of roll_A_B: "documented" (A on tendons 0-2, B on 3-5, robot_3bar.json
  `primitive_ranges`) and "alternating" (A on 0, 2, 4 and B on 1, 3, 5). A tendon cannot end much
  longer than its unwound rest length at 1e5 N/m, so a large positive excess rules a reading out.

    .venv/bin/python sim/bench/authors_end_states.py
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import torch
from tensegrity_base.gaits import face_from_cap_heights, primitive_info
from tensegrity_base.planner.library import import_published
from tensegrity_sim.states import se2_delta, se2_pose

REF = Path(__file__).resolve().parents[2] / "base_station" / "tensegrity_base" / "data" / "reference"
READINGS = {"documented": (0, 0, 0, 1, 1, 1), "alternating": (0, 1, 0, 1, 0, 1)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default=str(REF), help="folder with the reference JSON files")
    args = ap.parse_args()
    ref = Path(args.reference)
    caps_by_name = json.loads((ref / "open_source_platform_primitive_endcaps.json").read_text())
    robot = json.loads((ref / "robot_3bar.json").read_text())
    pairs = robot["tendons"]["pairs"]
    published = import_published(json.loads((ref / "primitive_tables.json").read_text()),
                                 "open_source_platform", str(ref))
    print("primitive     from authors' caps (dx dy dth)  | published (planner frame) | faces")
    worst = dict.fromkeys(READINGS, 0.0)
    rows = []
    for name, rec in caps_by_name.items():
        start = torch.tensor(rec["start_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10
        end = torch.tensor(rec["end_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10
        d = se2_delta(se2_pose(start), se2_pose(end))[0].tolist()
        p = published.by_name(name).mean
        faces = (face_from_cap_heights(start[0, :, 2].tolist()), face_from_cap_heights(end[0, :, 2].tolist()))
        print(f"{name:13s} {d[0]:+.3f} {d[1]:+.3f} {math.degrees(d[2]):+6.1f}            | "
              f"{p[0]:+.3f} {p[1]:+.3f} {math.degrees(p[2]):+6.1f}     | {faces[0]} -> {faces[1]}")
        info = primitive_info(name)
        if info.gait != "roll":
            continue
        c = end[0].numpy() * 1000.0
        lengths = np.array([np.linalg.norm(c[a] - c[b]) for a, b in pairs[:6]])
        out = [name]
        for reading, group in READINGS.items():
            excess = lengths - (100.0 + np.array([info.ranges_mm[g] for g in group]))
            worst[reading] = max(worst[reading], float(excess.max()))
            out.append(" ".join(f"{x:+4.0f}" for x in excess))
        rows.append(out)
    print("\nroll end length - (100 + RANGE) per actuated tendon 0..5, mm")
    print(f"{'primitive':13s} {'documented (A: 0-2)':29s} | alternating (A: 0,2,4)")
    for name, doc, alt in rows:
        print(f"{name:13s} {doc} | {alt}")
    print("largest excess: " + ", ".join(f"{k} {v:+.0f} mm" for k, v in worst.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
