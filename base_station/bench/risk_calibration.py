#!/usr/bin/env python3
"""Calibrate the planner's contact-risk estimate (planner/risk.py) against contacts counted by
sampling the SIL plant's own execution noise and contact rule, offline (no real-time struts).

For every course of a course set: plan from the start with the default settings (the risk bound
on), then for each primitive k of the plan draw --samples executions from the planned pose before it,
exactly as sil/plant.py draws them (library mean, then an isotropic world-frame Gaussian position
error and a Gaussian heading error with Table II's flat-ground mean magnitudes, sil/noise.py) and
count the executions in which

* ``outline``: the robot's resting outline (sil/contact.py, the shape the SIL judges contact on)
  touches an obstacle or leaves the boundary at any of the plant's 8 poses along the motion, the
  plant's own rule; or
* ``footprint``: the planning footprint (larger) overlaps at the end pose, the quantity the
  estimate models.

"Closed loop" is a fresh start at the planned pose before every primitive (what re-planning after
each primitive approximates); "open loop" executes the whole plan blind from the start, --samples
times (--chains), and counts chains with any outline contact. Printed: predicted expected contacts per plan
(sum of the per-primitive chances) against the counted ones, pooled over the courses, and the
predicted against counted chance of at least one contact per plan.

    .venv/bin/python base_station/bench/risk_calibration.py base_station/bench/course_sets/sil_six_box.json \
        --samples 100 --out runs/risk_calibration.json
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
from tensegrity_base.course import load_course_set
from tensegrity_base.data_files import published_library
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import canonical_face, next_face_after
from tensegrity_base.planner import Planner, PlannerConfig
from tensegrity_base.planner.library import load_library
from tensegrity_base.planner.risk import footprint_clearances, pose_contact_chance
from tensegrity_base.sil.contact import contact
from tensegrity_base.sil.noise import noise_model
from tensegrity_base.sil.plant import compose, wrap_angle

NEAR_M = 0.15  # planned end poses farther than this from everything are not sampled (no 9-sigma errors)


def _footprint_hits(planner: Planner, poses: np.ndarray) -> np.ndarray:
    return np.array([planner.course.contains_collision(p, planner.footprint) for p in poses], dtype=bool)


def _outline_hit(course, before, after, face_before: str, face_after: str, steps: int = 8) -> bool:
    dth = wrap_angle(after[2] - before[2])
    for k in range(1, steps + 1):
        f = k / steps
        p = (before[0] + f * (after[0] - before[0]), before[1] + f * (after[1] - before[1]),
             wrap_angle(before[2] + f * dth))
        if contact(course, p, face_before if f <= 0.5 else face_after):
            return True
    return False


def calibrate_course(planner: Planner, samples: int, rng: np.random.Generator, start_face: str, chains: int = 50
                     ) -> dict | None:
    result = planner.plan()
    if not result.success:
        return None
    noise = noise_model("flat")
    poses = np.asarray(result.poses, dtype=float)
    clear = footprint_clearances(planner, poses)
    faces = [canonical_face(start_face)]
    for name in result.primitives:
        faces.append(next_face_after(name, faces[-1]))
    pred, got_outline, got_fp = [], [], []
    for k, name in enumerate(result.primitives):
        prim = planner.library.by_name(name)
        c, s = math.cos(poses[k, 2]), math.sin(poses[k, 2])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pred.append(pose_contact_chance(planner, poses[k + 1], R @ np.asarray(prim.cov) @ R.T)
                    if clear[k + 1] < 0.3 else 0.0)
        if clear[k + 1] > NEAR_M:
            got_outline.append(0.0)
            got_fp.append(0.0)
            continue
        mean = compose(tuple(poses[k]), prim.mean)
        ends = np.array([(mean[0] + e[0], mean[1] + e[1], wrap_angle(mean[2] + e[2]))
                         for e in (noise.draw(rng) for _ in range(samples))])
        got_fp.append(float(_footprint_hits(planner, ends).mean()))
        got_outline.append(float(np.mean([_outline_hit(planner.course, tuple(poses[k]), tuple(e), faces[k], faces[k + 1])
                                           for e in ends])))
    hit_chains = 0
    for _ in range(chains):  # open loop: the whole plan blind
        pose = tuple(poses[0])
        for k, name in enumerate(result.primitives):
            m = compose(pose, planner.library.by_name(name).mean)
            e = noise.draw(rng)
            after = (m[0] + e[0], m[1] + e[1], wrap_angle(m[2] + e[2]))
            if _outline_hit(planner.course, pose, after, faces[k], faces[k + 1]):
                hit_chains += 1
                break
            pose = after
    return {"course": planner.course.name, "primitives": len(result.primitives), "margin_m": result.margin_m,
            "risk": result.risk, "risk_first": result.risk_first, "risk_open_loop": result.risk_open_loop,
            "min_clearance_m": result.min_clearance_m,
            "predicted_contacts": float(sum(pred)), "outline_contacts": float(sum(got_outline)),
            "footprint_contacts": float(sum(got_fp)),
            "outline_any": 1.0 - float(np.prod([1.0 - g for g in got_outline])),
            "open_loop_any": hit_chains / chains if chains else None}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("course_set", help="course-set file (e.g. base_station/bench/course_sets/sil_six_box.json)")
    ap.add_argument("--sets", default=None, help="comma list of set names in the file (default: all)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N courses of each set")
    ap.add_argument("--samples", type=int, default=100, help="sampled executions per primitive")
    ap.add_argument("--chains", type=int, default=50, help="open-loop executions of each whole plan")
    ap.add_argument("--risk-bound", type=float, default=None,
                    help="the planner's chance constraint (default PlannerConfig's 0.01; 0 = off)")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the sampled executions")
    ap.add_argument("--start-face", default="0,2,5", help="ground face at the start (the SIL runs' default)")
    ap.add_argument("--out", default=None, help="JSON with one row per planned course")
    a = ap.parse_args(argv)
    try:
        sets = load_course_set(a.course_set)
        if a.sets:
            missing = [s for s in a.sets.split(",") if s not in sets]
            if missing:
                raise InputError(f"{a.course_set}: no set named {missing} (have {sorted(sets)})")
            sets = {s: sets[s] for s in a.sets.split(",")}
        cfg = PlannerConfig() if a.risk_bound is None else PlannerConfig(risk_bound=a.risk_bound)
    except InputError as exc:
        print(f"risk_calibration: {exc}", file=sys.stderr)
        return 2
    lib = load_library(published_library("open_source_platform"))
    rng = np.random.default_rng(a.seed)
    rows = []
    t0 = time.process_time()
    for name, courses in sets.items():
        for c in courses[: a.limit]:
            row = calibrate_course(Planner(lib, c, cfg), a.samples, rng, a.start_face, a.chains)
            if row is not None:
                rows.append({"set": name, **row})
    if not rows:
        print("risk_calibration: no course was planned", file=sys.stderr)
        return 1
    tot = {k: sum(r[k] for r in rows) for k in ("predicted_contacts", "outline_contacts", "footprint_contacts",
                                                 "primitives")}
    print(f"{len(rows)} plans, {tot['primitives']} primitives, risk bound {cfg.risk_bound}, {a.samples} samples "
          f"({time.process_time() - t0:.0f} s CPU)")
    print(f"expected contacts, closed loop (fresh start at each planned pose): predicted {tot['predicted_contacts']:.3f}, "
          f"counted on the planning footprint at the end pose {tot['footprint_contacts']:.3f}, "
          f"counted on the SIL outline along the motion {tot['outline_contacts']:.3f}")
    print(f"chance of >= 1 contact per plan, mean: predicted closed loop {np.mean([r['risk'] for r in rows]):.4f}, "
          f"counted {np.mean([r['outline_any'] for r in rows]):.4f}; predicted open loop "
          f"{np.mean([r['risk_open_loop'] for r in rows]):.3f}, counted ({a.chains} chains per plan) "
          f"{np.mean([r['open_loop_any'] or 0.0 for r in rows]):.3f}")
    print(f"plans within the bound: {sum(r['risk'] <= cfg.risk_bound for r in rows)} of {len(rows)}; "
          f"median margin {np.median([r['margin_m'] for r in rows]) * 100:.1f} cm; median risk {np.median([r['risk'] for r in rows]):.4f}, "
          f"max {max(r['risk'] for r in rows):.4f}; median first-primitive risk {np.median([r['risk_first'] for r in rows]):.5f}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"course_set": a.course_set, "samples": a.samples, "risk_bound": cfg.risk_bound, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
