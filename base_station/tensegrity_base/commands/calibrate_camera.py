"""`tensegrity-base calibrate-camera IMAGE --out camera.json`: world-from-camera from one floor AprilTag."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from tensegrity_base.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate-camera", help="solve the camera's pose from one AprilTag on the floor and write camera.json",
        description="Find exactly one tag36h11 AprilTag lying flat on the floor in a colour image, solve "
                    "world-from-camera (the tag's centre and yaw define the world frame) and write camera.json.")
    p.add_argument("image", metavar="IMAGE", help="colour image (PNG/JPEG) showing the tag")
    p.add_argument("--intrinsics", metavar="CAMERA.json", default=None,
                   help="camera file giving width, height, fx, fy, cx, cy, depth_scale (its extrinsic is "
                        "ignored); default: the L515 example intrinsics of robot_3bar.json")
    p.add_argument("--tag-size", type=float, default=None, metavar="M",
                   help="side of the tag's black square in metres (default: robot_3bar.json camera.apriltag.size_m)")
    p.add_argument("--tag-x", type=float, default=0.0, metavar="M", help="world x of the tag centre (m)")
    p.add_argument("--tag-y", type=float, default=0.0, metavar="M", help="world y of the tag centre (m)")
    p.add_argument("--tag-yaw-deg", type=float, default=0.0, metavar="DEG",
                   help="angle from world +x to the tag's column direction (its top edge faces yaw + 90 deg)")
    p.add_argument("--depth-scale", type=float, default=None, metavar="UNITS",
                   help="depth units per metre to record (default: from --intrinsics, else 4000 for an L515)")
    p.add_argument("--depth", metavar="DEPTH.png", default=None,
                   help="the aligned 16-bit depth image taken with IMAGE: fits the floor plane for an accurate "
                        "tilt and height (recommended for a camera looking straight down)")
    p.add_argument("--detector", choices=("opencv", "pupil"), default="opencv",
                   help="AprilTag detector: OpenCV's tag36h11 dictionary (default) or pupil-apriltags "
                        "(needs the optional extra 'apriltag')")
    p.add_argument("--out", metavar="CAMERA.json", required=True, help="camera file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import cv2

    from tensegrity_base.camera.calibration import calibrate_from_image
    from tensegrity_base.camera.model import CameraModel, load_camera, save_camera
    from tensegrity_base.pose.geometry import robot_reference

    path = Path(args.image)
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"{path}: cannot read the image (missing or not an image)")
    ref_cam = robot_reference()["camera"]
    if args.intrinsics:
        intr = load_camera(args.intrinsics)
    else:
        e = ref_cam["example_intrinsics"]
        intr = CameraModel(bgr.shape[1], bgr.shape[0], e["fx"], e["fy"], e["cx"], e["cy"],
                           float(ref_cam["depth_scale_units_per_m"]["L515"]))
    if args.depth_scale is not None:
        if args.depth_scale <= 0:
            raise InputError(f"--depth-scale must be positive, got {args.depth_scale}")
        intr = CameraModel(intr.width, intr.height, intr.fx, intr.fy, intr.cx, intr.cy, args.depth_scale)
    depth = None
    if args.depth:
        depth = cv2.imread(str(args.depth), cv2.IMREAD_UNCHANGED)
        if depth is None or depth.dtype != "uint16" or depth.ndim != 2:
            raise InputError(f"{args.depth}: expected a 16-bit single-channel depth PNG")
    size = float(ref_cam["apriltag"]["size_m"]) if args.tag_size is None else args.tag_size
    cal = calibrate_from_image(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), intr, size, (args.tag_x, args.tag_y),
                               math.radians(args.tag_yaw_deg), image_name=str(path), depth=depth,
                               detector=args.detector)
    save_camera(cal.camera, args.out)
    print(f"tag {cal.tag_id}: reprojection error {cal.reprojection_rms_px:.3f} px, camera {cal.camera_height_m:.3f} m "
          f"above the floor ({'floor plane from depth' if cal.used_depth else 'colour only'}); wrote {args.out}")
    return 0
