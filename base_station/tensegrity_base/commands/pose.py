"""`tensegrity-base pose FRAMES_DIR --camera camera.json [--json]`: pose estimation on recorded frames.

A bad folder or first frame stops the run (exit 2). A damaged later frame (unreadable image, all-zero
depth, bad strain file) is reported as an invalid frame with the file's error as its reason, the
run goes on, and the exit status is 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from tensegrity_base.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser("pose", help="estimate the robot's pose in every frame of a frames folder",
                              description="Estimate the six end caps and the SE(2) pose in each frame of a "
                                          "frames folder (ours or the authors' color/ depth/ data/ layout).")
    p.add_argument("frames_dir", metavar="FRAMES_DIR", help="frames folder (color/, depth/, optional strain/)")
    p.add_argument("--camera", metavar="CAMERA.json", default=None,
                   help="camera file (default: FRAMES_DIR/camera.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object per frame instead of a table")
    p.add_argument("--config", metavar="FILE", default=None,
                   help="tracker settings (JSON/YAML, version 1) overriding HSV ranges, weights, thresholds")
    p.add_argument("--no-strain", action="store_true", help="ignore strain lengths even where the folder has them")
    p.add_argument("--limit", type=int, default=None, metavar="N", help="process at most N frames")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be at least 1, got {args.limit}")
    # Inputs are checked before the estimator's import (scipy.optimize, most of the start-up time).
    from tensegrity_base.camera.frames import FramesFolder
    from tensegrity_base.pose.config import load_tracker_config

    folder = FramesFolder(args.frames_dir, args.camera)
    tracker = load_tracker_config(args.config)
    from tensegrity_base.pose.estimator import PoseEstimator

    estimator = PoseEstimator(folder.camera, tracker)
    indices = folder.indices[: args.limit]
    if not args.json:
        print(f"{'frame':>6} {'valid':>5} {'x_m':>8} {'y_m':>8} {'head_deg':>8} {'face':>7} {'ms':>6}  reason")
    failed = 0
    for n, index in enumerate(indices):
        try:
            frame = folder.read(index)
        except InputError as exc:
            if n == 0:
                raise  # the first frame checks the folder as a whole (sizes, depth scale)
            # A damaged frame in a long recording: say so, report it invalid, go on, exit 2 at the end.
            failed += 1
            print(f"tensegrity-base pose: {exc}", file=sys.stderr)
            if args.json:
                print(json.dumps({"frame": index, "valid": False, "reason": str(exc), "endcaps_m": None,
                                  "confidence": [0.0] * 6, "pose": None, "ground_face": None}))
            else:
                print(f"{index:>6} {'no':>5} {'-':>8} {'-':>8} {'-':>8} {'-':>7} {'-':>6}  {exc}")
            continue
        strain = None if args.no_strain else frame.strain_mm
        est = estimator.estimate(frame.rgb, frame.depth, strain, frame=index, timestamp_s=frame.timestamp_s)
        if args.json:
            doc = est.to_json_dict()
            if frame.truth_endcaps_m is not None and est.endcaps_m is not None:
                doc["truth_error_m"] = float(np.median(np.linalg.norm(est.endcaps_m - frame.truth_endcaps_m, axis=1)))
            print(json.dumps(doc))
        elif est.valid:
            x, y, h = est.pose
            face = ",".join(map(str, est.ground_face))
            print(f"{index:>6} {'yes':>5} {x:8.3f} {y:8.3f} {math.degrees(h):8.1f} {face:>7} {est.time_ms:6.1f}")
        else:
            print(f"{index:>6} {'no':>5} {'-':>8} {'-':>8} {'-':>8} {'-':>7} {est.time_ms:6.1f}  {est.reason}")
        sys.stdout.flush()
    return 2 if failed else 0
