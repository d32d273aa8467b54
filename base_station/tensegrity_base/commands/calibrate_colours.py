"""`tensegrity-base calibrate-colours FRAMES_OR_CAMERA --out tracker.json`: the caps' colour ranges
found from the robot itself (shape and depth first, colour second), no hand tuning."""
from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate-colours", help="find the six caps by shape and depth and write their colour ranges",
        description="Find the robot's six end caps in recorded frames (or live camera frames) by what they "
                    "are, saturated spheres of the cap radius standing above the floor in pairs at the rod "
                    "length, group them into three hues, name the hues after the robot file's rod colours "
                    "(nearest hue) and write HSV ranges with margins from the observed spread. Works for any "
                    "three well-separated hues (red across hue 0 included). Use the result with "
                    "'tensegrity-base pose --config TRACKER.json' or 'run --tracker-config TRACKER.json'.")
    p.add_argument("source", metavar="FRAMES_OR_CAMERA",
                   help="a frames folder (color/, depth/, camera.json) or 'realsense' for live frames")
    p.add_argument("--camera", metavar="CAMERA.json", default=None,
                   help="camera file (default: FRAMES/camera.json). Only its intrinsics and depth scale are used, so an uncalibrated camera file will do")
    p.add_argument("--out", metavar="TRACKER.json", default="tracker.json",
                   help="tracker settings file to write (default: tracker.json); other settings keep defaults")
    p.add_argument("--frames", type=int, default=30, metavar="N",
                   help="use at most N frames (default 30; a few with the whole robot in view are enough)")
    p.add_argument("--robot-file", metavar="ROBOT.json", default=None,
                   help="robot file naming the rods' colours and sizes (default: shared robot_3bar.json)")
    p.set_defaults(func=run)


def _realsense(args):
    from tensegrity_base.camera.sources import RealSenseSource, open_source

    if args.camera is None:
        import numpy as np

        return RealSenseSource(np.eye(4))  # intrinsics come from the device; no pose is needed
    return open_source("realsense", args.camera)


def _folder_frames(folder, limit):
    """(rgb, depth) of a frames folder's first `limit` readable frames; a damaged frame is skipped
    with a message naming its file."""
    import sys

    from tensegrity_base.errors import InputError

    for index in folder.indices[:limit]:
        try:
            frame = folder.read(index)
        except InputError as exc:
            print(f"tensegrity-base calibrate-colours: skipping a frame: {exc}", file=sys.stderr)
            continue
        yield frame.rgb, frame.depth


def run(args: argparse.Namespace) -> int:
    import itertools
    import json

    from tensegrity_base.errors import InputError
    from tensegrity_base.pose.colour_cal import calibrate_colours
    from tensegrity_base.pose.config import CONFIG_VERSION, tracker_config_from_dict
    from tensegrity_base.pose.geometry import default_geometry, load_geometry

    if args.frames < 1:
        raise InputError(f"--frames must be at least 1, got {args.frames}")
    geometry = default_geometry() if args.robot_file is None else load_geometry(Path(args.robot_file))
    if args.source == "realsense":
        source = _realsense(args)
        try:
            pairs = ((f.rgb, f.depth) for f in itertools.islice(source.frames(), args.frames))
            result = calibrate_colours(pairs, source.camera, geometry)
        finally:
            source.close()
    else:
        from tensegrity_base.camera.frames import FramesFolder

        folder = FramesFolder(args.source, args.camera)
        result = calibrate_colours(_folder_frames(folder, args.frames), folder.camera, geometry)
    doc = {"version": CONFIG_VERSION,
           "notes": f"calibrate-colours on {args.source}: {result.frames_used} of {result.frames_seen} frames showed "
                    "all six caps",
           "hsv": {name: [list(lo), list(hi)] for name, (lo, hi) in result.hsv.items()}}
    tracker_config_from_dict(doc, args.out)  # what we write must load
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(f"six caps found in {result.frames_used} of {result.frames_seen} frames")
    for name, (lo, hi) in result.hsv.items():
        wrap = " (wraps across hue 0)" if lo[0] > hi[0] else ""
        print(f"  {name:>6}: mean hue {result.mean_hue[name]:5.1f}, range hue {lo[0]}-{hi[0]}{wrap}, "
              f"saturation >= {lo[1]}, value >= {lo[2]} ({result.pixels[name]} pixels)")
    print(f"wrote {args.out}")
    return 0
