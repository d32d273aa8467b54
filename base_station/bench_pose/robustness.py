#!/usr/bin/env python3
"""Robustness benchmark of perception (issue 18): robots painted and lit unlike ours, calibrated
by `calibrate-colours`, then tracked through hard scenes. Prints a table.

For each of R robots: cap hues drawn within +-20 degrees of nominal (red across hue 0), colours
calibrated from 6 clean frames with `calibrate_colours` (no hand tuning), then for each scene kind
(clean, one cap occluded, partly out of view, red distractors on the floor, motion blur) F frames
as independent frames (no stamps) and F frames as a sequence (stamped at 30 Hz, the robot moving
about 1 cm and 1 degree a frame). Every frame has brightness 0.6-1.4 x and 2-5 mm of depth noise
at the robot, and is estimated with and without strain lengths (2 mm noise). Total frames rendered:
R x 5 kinds x 2 modes x F.

    .venv/bin/python base_station/bench_pose/robustness.py --robots 10 --frames 10 --out base_station/bench_pose/results
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the issue asks

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from tensegrity_base.camera.model import default_overhead_camera  # noqa: E402
from tensegrity_base.errors import InputError  # noqa: E402
from tensegrity_base.pose.colour_cal import calibrate_colours  # noqa: E402
from tensegrity_base.pose.config import TrackerConfig  # noqa: E402
from tensegrity_base.pose.estimator import PoseEstimator  # noqa: E402
from tensegrity_base.pose.geometry import default_geometry  # noqa: E402
from tensegrity_base.pose.se2 import heading_error, pose_from_endcaps  # noqa: E402
from tensegrity_base.render.dataset import strain_from_endcaps  # noqa: E402
from tensegrity_base.render.resting import place  # noqa: E402
from tensegrity_base.render.variations import KINDS, painted_caps, random_variation, render_variation  # noqa: E402

FAR_M = 0.03  # a valid frame with any cap further off than this is a wrong pose reported as valid


def _sequence(rng, camera, kind, paint, n):
    """n variations of one scene whose robot drifts ~1 cm and ~1 degree per frame."""
    first = random_variation(rng, camera, kind, paint)
    x, y, h = pose_from_endcaps(first.caps)
    centred = place(first.caps, 0.0, 0.0, 0.0)
    vx, vy, w = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)  # m/s, rad/s
    out = []
    for k in range(n):
        v = random_variation(rng, camera, kind, paint) if k else first
        v.caps = place(centred, x + vx * k / 30, y + vy * k / 30, h + w * k / 30)
        v.noise, v.scene, v.hidden = first.noise, first.scene, first.hidden
        out.append(v)
    return out


def _row(est, v, mode, strain, cpu_ms):
    caps, kind = v.caps, v.kind
    row = {"kind": kind, "mode": mode, "strain": strain, "valid": bool(est.valid), "cpu_ms": cpu_ms,
           "reason": est.reason, "fully_visible": v.fully_visible}
    if est.valid:
        err = np.linalg.norm(est.endcaps_m - caps, axis=1)
        row.update(cap_err_m=float(np.median(err)), max_err_m=float(err.max()),
                   heading_err_deg=math.degrees(heading_error(est.pose[2], pose_from_endcaps(caps)[2])))
    return row


def _summary(rows):
    valid = [r for r in rows if r["valid"]]
    cap = np.array([r["cap_err_m"] for r in valid]) * 1000 if valid else np.array([np.nan])
    head = np.array([r["heading_err_deg"] for r in valid]) if valid else np.array([np.nan])
    return {"frames": len(rows), "valid_rate": len(valid) / max(1, len(rows)),
            "median_cap_err_mm": float(np.median(cap)), "p95_cap_err_mm": float(np.percentile(cap, 95)),
            "median_heading_err_deg": float(np.median(head)),
            "valid_far_off": int(sum(r["max_err_m"] > FAR_M for r in valid)),
            "median_cpu_ms": float(np.median([r["cpu_ms"] for r in rows])),
            "p95_cpu_ms": float(np.percentile([r["cpu_ms"] for r in rows], 95))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=10, help="differently painted robots (default 10)")
    ap.add_argument("--frames", type=int, default=10,
                    help="frames per robot, scene kind and mode (independent / sequence); default 10")
    ap.add_argument("--seed", type=int, default=0, help="random seed")
    ap.add_argument("--out", type=Path, default=None, help="folder for robustness.md and robustness.json")
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    camera = default_overhead_camera((0.0, 0.0), height_m=2.4, tilt_rad=0.1)
    g = default_geometry()
    rows, calib = [], []
    for robot in range(args.robots):
        paint = painted_caps(rng)
        clean = [render_variation(camera, v, rng) for v in (random_variation(rng, camera, "clean", paint)
                                                             for _ in range(6))]
        try:
            cal = calibrate_colours(clean, camera, g)
        except InputError as exc:
            calib.append({"robot": robot, "paint": paint, "error": str(exc)})
            print(f"robot {robot}: colour calibration failed: {exc}")
            continue
        calib.append({"robot": robot, "paint": paint, "hsv": cal.hsv, "frames_used": cal.frames_used})
        cfg = TrackerConfig(hsv=cal.hsv)
        for kind in KINDS:
            for mode in ("independent", "sequence"):
                scenes = ([random_variation(rng, camera, kind, paint) for _ in range(args.frames)]
                          if mode == "independent" else _sequence(rng, camera, kind, paint, args.frames))
                trackers = {s: PoseEstimator(camera, cfg) for s in (False, True)}
                for k, v in enumerate(scenes):
                    rgb, depth = render_variation(camera, v, rng)
                    strain = strain_from_endcaps(v.caps, rng, 2.0)
                    for use in (False, True):
                        stamp = None if mode == "independent" else k / 30.0
                        t0 = time.process_time()
                        est = trackers[use].estimate(rgb, depth, strain if use else None, frame=k, timestamp_s=stamp)
                        cpu = (time.process_time() - t0) * 1000
                        rows.append(_row(est, v, mode, use, cpu))
        print(f"robot {robot + 1}/{args.robots} done, {len(rows)} estimates", flush=True)
    groups = {}
    for kind in KINDS:
        for use in (True, False):
            sel = [r for r in rows if r["kind"] == kind and r["strain"] == use]
            groups[f"{kind}, {'strain' if use else 'no strain'}"] = _summary(sel)
    for use in (True, False):
        label = "strain" if use else "no strain"
        groups[f"ALL, {label}"] = _summary([r for r in rows if r["strain"] == use])
        groups[f"fully visible, {label}"] = _summary([r for r in rows if r["strain"] == use and r["fully_visible"]])
        groups[f"fully visible, no motion blur, {label}"] = _summary(
            [r for r in rows if r["strain"] == use and r["fully_visible"] and r["kind"] != "motion_blur"])
    for mode in ("independent", "sequence"):
        groups[f"ALL {mode}, with and without strain (estimates)"] = _summary([r for r in rows if r["mode"] == mode])
    reasons = Counter(r["reason"].split(":")[0][:70] for r in rows if not r["valid"])
    visible_reasons = Counter(r["reason"].split(":")[0][:70] for r in rows if not r["valid"] and r["fully_visible"])
    frames = len(rows) // 2
    lines = [f"Robustness benchmark (issue 18): {args.robots} robots painted within +-20 deg of nominal hue, colours "
             f"from calibrate_colours on 6 clean frames each; {frames} rendered 640x480 frames, each estimated with "
             f"and without strain; seed {args.seed}; one core, CPU time.", "",
             "| scenes | frames | valid | cap err median / p95 (mm) | heading err median (deg) | valid but a cap > 3 cm off "
             "| CPU ms median / p95 |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, s in groups.items():
        lines.append(f"| {name} | {s['frames']} | {s['valid_rate']:.1%} | {s['median_cap_err_mm']:.2f} / "
                     f"{s['p95_cap_err_mm']:.2f} | {s['median_heading_err_deg']:.2f} | {s['valid_far_off']} | "
                     f"{s['median_cpu_ms']:.1f} / {s['p95_cpu_ms']:.1f} |")
    lines += ["", f"Colour calibration failed for {sum('error' in c for c in calib)} of {len(calib)} robots.", "",
              "Most common reasons for invalid frames:", ""]
    lines += [f"- {n} x {reason}" for reason, n in reasons.most_common(8)]
    lines += ["", "... of which on fully visible frames (every cap shows at least half a sphere's pixels):", ""]
    lines += [f"- {n} x {reason}" for reason, n in visible_reasons.most_common(8)]
    table = "\n".join(lines)
    print(table)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "robustness.md").write_text(table + "\n")
        (args.out / "robustness.json").write_text(json.dumps({"groups": groups, "calibration": calib}, indent=1,
                                                             default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
