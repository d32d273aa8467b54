#!/usr/bin/env python3
"""Benchmark of the pose estimator on rendered frames with realistic noise (prints a table).

For N random robot poses (any reference shape, any heading, anywhere in view) it renders RGB-D
frames with the default noise model and runs the estimator on one core, in four scenarios: all
caps visible without / with strain lengths, and one random cap hidden with / without strain. It
prints median and 95th-percentile end-cap and heading errors, validity rates, the share of
hidden-cap frames that came out valid but more than 2 cm off (dishonest), and per-frame times.

    .venv/bin/python base_station/bench_pose/bench_pose.py --frames 200 --out base_station/bench_pose/results
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the issue asks

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from tensegrity_base.camera.model import default_overhead_camera  # noqa: E402
from tensegrity_base.pose.estimator import PoseEstimator  # noqa: E402
from tensegrity_base.pose.se2 import ground_face, heading_error, pose_from_endcaps  # noqa: E402
from tensegrity_base.render.dataset import random_endcaps, strain_from_endcaps  # noqa: E402
from tensegrity_base.render.noise import NoiseModel  # noqa: E402
from tensegrity_base.render.renderer import render_frame  # noqa: E402
from tensegrity_base.render.resting import is_resting  # noqa: E402
from tqdm import tqdm  # noqa: E402


def _summary(rows: list[dict], hidden: bool) -> dict:
    valid = [r for r in rows if r["valid"]]
    cap = np.array([r["cap_err_m"] for r in valid]) * 1000 if valid else np.array([np.nan])
    head = np.array([r["heading_err_deg"] for r in valid]) if valid else np.array([np.nan])
    times = np.array([r["time_ms"] for r in rows])
    out = {
        "frames": len(rows), "valid_rate": len(valid) / len(rows),
        "median_cap_err_mm": float(np.median(cap)), "p95_cap_err_mm": float(np.percentile(cap, 95)),
        "median_heading_err_deg": float(np.median(head)), "p95_heading_err_deg": float(np.percentile(head, 95)),
        "face_correct_rate": float(np.mean([r["face_ok"] for r in valid])) if valid else float("nan"),
        "face_correct_rate_resting": float(np.mean([r["face_ok"] for r in valid if r["resting"]]))
        if any(r["resting"] for r in valid) else float("nan"),
        "median_time_ms": float(np.median(times)), "p95_time_ms": float(np.percentile(times, 95)),
    }
    if hidden:
        out["valid_within_2cm_rate"] = float(np.mean([r["valid"] and r["max_err_m"] < 0.02 for r in rows]))
        out["valid_but_off_rate"] = float(np.mean([r["valid"] and r["max_err_m"] >= 0.02 for r in rows]))
    return out


def _row(est, caps) -> dict:
    if not est.valid:
        return {"valid": False, "time_ms": est.time_ms, "reason": est.reason}
    err = np.linalg.norm(est.endcaps_m - caps, axis=1)
    return {"valid": True, "time_ms": est.time_ms, "cap_err_m": float(np.median(err)), "max_err_m": float(err.max()),
            "heading_err_deg": math.degrees(heading_error(est.pose[2], pose_from_endcaps(caps)[2])),
            "face_ok": est.ground_face == ground_face(caps), "resting": is_resting(caps)}


def _plot(scenarios: dict[str, list[dict]], path: Path) -> None:
    """Cumulative distributions of per-frame cap error and heading error, one line per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for name, rows in scenarios.items():
        valid = [r for r in rows if r["valid"]]
        if not valid:
            continue
        for ax, key, scale in ((ax1, "cap_err_m", 1000.0), (ax2, "heading_err_deg", 1.0)):
            v = np.sort([r[key] * scale for r in valid])
            ax.plot(v, np.arange(1, len(v) + 1) / len(rows), label=name)
    ax1.axvline(10, color="k", ls=":", lw=1)
    ax2.axvline(3, color="k", ls=":", lw=1)
    ax1.set(xlabel="median end-cap error per frame (mm)", ylabel="fraction of all frames (valid ones)", xlim=(0, 15))
    ax2.set(xlabel="heading error (deg)", xlim=(0, 3.5))
    ax1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200, help="random robot poses per scenario")
    ap.add_argument("--seed", type=int, default=0, help="random seed")
    ap.add_argument("--strain-sigma-mm", type=float, default=2.0, help="strain-sensor noise (mm)")
    ap.add_argument("--out", type=Path, default=None,
                    help="folder for pose_benchmark.md, pose_benchmark.json and the plot pose_errors.png")
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    camera = default_overhead_camera((0.0, 0.0), height_m=2.4, tilt_rad=0.1)
    noise = NoiseModel()
    scenarios = {k: [] for k in ("all caps, no strain", "all caps, strain", "one cap hidden, strain",
                                 "one cap hidden, no strain")}
    render_ms = []
    for _ in tqdm(range(args.frames), desc="poses"):
        caps = random_endcaps(rng, camera)
        strain = strain_from_endcaps(caps, rng, args.strain_sigma_mm)
        t0 = time.perf_counter()
        rgb, depth = render_frame(camera, caps, noise=noise, rng=rng)
        render_ms.append((time.perf_counter() - t0) * 1000)
        scenarios["all caps, no strain"].append(_row(PoseEstimator(camera).estimate(rgb, depth), caps))
        scenarios["all caps, strain"].append(_row(PoseEstimator(camera).estimate(rgb, depth, strain), caps))
        hidden = int(rng.integers(6))
        rgb, depth = render_frame(camera, caps, noise=noise, rng=rng, hidden_caps=(hidden,))
        scenarios["one cap hidden, strain"].append(_row(PoseEstimator(camera).estimate(rgb, depth, strain), caps))
        scenarios["one cap hidden, no strain"].append(_row(PoseEstimator(camera).estimate(rgb, depth), caps))
    results = {name: _summary(rows, "hidden" in name) for name, rows in scenarios.items()}
    meta = {"frames_per_scenario": args.frames, "seed": args.seed, "image": f"{camera.width}x{camera.height}",
            "camera_height_m": 2.4, "noise": noise.__dict__, "strain_sigma_mm": args.strain_sigma_mm,
            "median_render_ms": float(np.median(render_ms)), "python": platform.python_version(),
            "machine": platform.processor() or platform.machine()}
    lines = [f"Pose benchmark: {args.frames} random poses per scenario, {meta['image']}, camera 2.4 m up, "
             f"default NoiseModel, strain noise {args.strain_sigma_mm} mm, one core, seed {args.seed}", "",
             "| scenario | valid | cap err median / p95 (mm) | heading err median / p95 (deg) | face ok (resting) "
             "| valid <2 cm | valid but >2 cm | ms median / p95 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    def pct(v: float) -> str:
        return "-" if not math.isfinite(v) else f"{v:.1%}"

    for name, s in results.items():
        lines.append(f"| {name} | {pct(s['valid_rate'])} | {s['median_cap_err_mm']:.2f} / {s['p95_cap_err_mm']:.2f} "
                     f"| {s['median_heading_err_deg']:.2f} / {s['p95_heading_err_deg']:.2f} "
                     f"| {pct(s['face_correct_rate'])} ({pct(s['face_correct_rate_resting'])}) "
                     f"| {pct(s.get('valid_within_2cm_rate', float('nan')))} "
                     f"| {pct(s.get('valid_but_off_rate', float('nan')))} "
                     f"| {s['median_time_ms']:.1f} / {s['p95_time_ms']:.1f} |")
    lines += ["", f"Renderer: median {meta['median_render_ms']:.1f} ms per frame. 'face ok (resting)': ground face "
              "right, over all shapes and over shapes whose three lowest caps touch the floor (the reference "
              "start shape does not rest on a face: its third and fourth lowest caps differ by 4.6 mm, and by "
              "a few mm in some end shapes)."]
    table = "\n".join(lines)
    print(table)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "pose_benchmark.md").write_text(table + "\n")
        (args.out / "pose_benchmark.json").write_text(json.dumps({"meta": meta, "results": results}, indent=2) + "\n")
        _plot(scenarios, args.out / "pose_errors.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
