"""`tensegrity-base pose FRAMES_DIR --camera camera.json [--json]`: pose estimation on recorded frames.

A bad folder (missing, no colour images, unreadable camera file) stops the run (exit 2). A damaged
frame, the first one included (unreadable image, all-zero depth, bad strain file), is reported as an
invalid frame with the file's error as its reason, the run goes on, and the exit status is 2.
Frames with capture stamps (`timestamp_s` in their strain or truth files) are tracked as a
sequence; frames without are estimated independently (an invented stamp would let one frame's
answer choose the next frame's labelling).

Only argparse is imported until the command runs, so `--help` and start-up stay fast.
"""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser("pose", help="estimate the robot's pose in every frame of a frames folder",
                              description="Estimate the six end caps and the SE(2) pose in each frame of a "
                                          "frames folder (ours or the authors' color/ depth/ data/ layout). "
                                          "Frames with capture stamps are tracked as a sequence; frames "
                                          "without are independent.")
    p.add_argument("frames_dir", metavar="FRAMES_DIR", help="frames folder (color/, depth/, optional strain/)")
    p.add_argument("--camera", metavar="CAMERA.json", default=None,
                   help="camera file (default: FRAMES_DIR/camera.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object per frame instead of a table")
    p.add_argument("--config", "--tracker-config", dest="config", metavar="FILE", default=None,
                   help="tracker settings (JSON/YAML, version 1), e.g. from calibrate-colours: HSV ranges, "
                        "weights, thresholds")
    p.add_argument("--no-strain", action="store_true", help="ignore strain lengths even where the folder has them")
    p.add_argument("--strain-residual-mm", type=float, default=None, metavar="MM",
                   help="the strain sensors' calibration residual (one sigma, mm, as calibrate-strain prints); "
                        "the strain gate is 3 x this (default: the tracker file's, else 2 mm)")
    p.add_argument("--strain-calibration", metavar="FILE", default=None,
                   help="robot or calibration file written by calibrate-strain: its recorded residuals set "
                        "--strain-residual-mm (the largest tendon's)")
    p.add_argument("--independent", action="store_true",
                   help="estimate every frame on its own even when the folder has capture stamps")
    p.add_argument("--limit", type=int, default=None, metavar="N", help="process at most N frames")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import math
    import sys
    from dataclasses import replace

    import numpy as np

    from tensegrity_base.camera.frames import FramesFolder
    from tensegrity_base.errors import InputError
    from tensegrity_base.pose.config import load_tracker_config, strain_residual_from_calibration
    from tensegrity_base.pose.estimator import PoseEstimator

    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be at least 1, got {args.limit}")
    folder = FramesFolder(args.frames_dir, args.camera)
    config = load_tracker_config(args.config)
    if args.strain_calibration is not None:
        if args.strain_residual_mm is not None:
            raise InputError("--strain-calibration and --strain-residual-mm both set the strain residual; give one")
        args.strain_residual_mm = strain_residual_from_calibration(args.strain_calibration)
    if args.strain_residual_mm is not None:
        if not 0.05 <= args.strain_residual_mm <= 50:
            raise InputError(f"--strain-residual-mm must be between 0.05 and 50 mm, got {args.strain_residual_mm}")
        config = replace(config, strain_residual_mm=args.strain_residual_mm)
    estimator = PoseEstimator(folder.camera, config)
    indices = folder.indices[: args.limit]
    if not args.json:
        print(f"{'frame':>6} {'valid':>5} {'x_m':>8} {'y_m':>8} {'head_deg':>8} {'face':>7} {'ms':>6}  reason")
    failed = 0
    for index in indices:
        try:
            frame = folder.read(index)
        except InputError as exc:
            # A damaged frame (the first one too): say so, report it invalid, go on, exit 2 at the end.
            failed += 1
            print(f"tensegrity-base pose: {exc}", file=sys.stderr)
            if args.json:
                print(json.dumps({"frame": index, "valid": False, "reason": str(exc), "endcaps_m": None,
                                  "confidence": [0.0] * 6, "pose": None, "ground_face": None}))
            else:
                print(f"{index:>6} {'no':>5} {'-':>8} {'-':>8} {'-':>8} {'-':>7} {'-':>6}  {exc}")
            continue
        strain = None if args.no_strain else frame.strain_mm
        stamp = frame.timestamp_s if frame.stamped and not args.independent else None
        est = estimator.estimate(frame.rgb, frame.depth, strain, frame=index, timestamp_s=stamp)
        if args.json:
            doc = est.to_json_dict()
            if stamp is None:
                doc["timestamp_s"] = None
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
