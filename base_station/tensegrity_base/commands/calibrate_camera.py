"""`tensegrity-base calibrate-camera IMAGE --out camera.json`: world-from-camera from one floor AprilTag.

The depth image is used whenever one exists (given with --depth, IMAGE is a frames folder, or IMAGE
lies in a frames folder's color/ with its depth/ twin beside it); --no-depth forces colour only.
The report gives the floor residual in mm, warns when a colour-only solution is ill-conditioned
(with the floor error to expect) and when the tag measured on the depth image disagrees with
--tag-size by more than 5 %.
"""
from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate-camera", help="solve the camera's pose from one AprilTag on the floor and write camera.json",
        description="Find exactly one tag36h11 AprilTag lying flat on the floor in a colour image, solve "
                    "world-from-camera (the tag's centre and yaw define the world frame) and write camera.json. "
                    "The aligned depth image is used by default whenever one exists.")
    p.add_argument("image", metavar="IMAGE",
                   help="colour image (PNG/JPEG) showing the tag, or a frames folder (its first frame is used)")
    p.add_argument("--intrinsics", metavar="CAMERA.json", default=None,
                   help="camera file giving width, height, fx, fy, cx, cy, depth_scale (its extrinsic is "
                        "ignored); default: the frames folder's camera.json, else the L515 example intrinsics "
                        "of robot_3bar.json")
    p.add_argument("--tag-size", type=float, default=None, metavar="M",
                   help="side of the tag's black square in metres (default: robot_3bar.json camera.apriltag.size_m)")
    p.add_argument("--tag-x", type=float, default=0.0, metavar="M", help="world x of the tag centre (m)")
    p.add_argument("--tag-y", type=float, default=0.0, metavar="M", help="world y of the tag centre (m)")
    p.add_argument("--tag-yaw-deg", type=float, default=0.0, metavar="DEG",
                   help="angle from world +x to the tag's column direction (its top edge faces yaw + 90 deg)")
    p.add_argument("--depth-scale", type=float, default=None, metavar="UNITS",
                   help="depth units per metre to record (default: from --intrinsics, else 4000 for an L515)")
    p.add_argument("--depth", metavar="DEPTH.png", default=None,
                   help="the aligned 16-bit depth image taken with IMAGE (default: found beside IMAGE when it is "
                        "in a frames folder's color/); fits the floor plane for an accurate tilt and height")
    p.add_argument("--no-depth", action="store_true",
                   help="solve from the colour image only even when a depth image exists (not recommended for a "
                        "camera looking straight down)")
    p.add_argument("--detector", choices=("opencv", "pupil"), default="opencv",
                   help="AprilTag detector: OpenCV's tag36h11 dictionary (default) or pupil-apriltags "
                        "(needs the optional extra 'apriltag')")
    p.add_argument("--out", metavar="CAMERA.json", required=True, help="camera file to write")
    p.set_defaults(func=run)


def _find_inputs(image: Path, depth_arg: str | None, no_depth: bool) -> tuple[Path, Path | None, Path | None]:
    """(colour image, depth image or None, the frames folder's camera.json or None)."""
    camera_file = None
    if image.is_dir():
        colours = sorted((image / "color").glob("*.png"))
        if not colours:
            raise_input(f"{image}: a folder, but no color/NNNNNN.png images in it")
        camera_file = image / "camera.json" if (image / "camera.json").is_file() else None
        image = colours[0]
    if no_depth:
        return image, None, camera_file
    if depth_arg:
        return image, Path(depth_arg), camera_file
    twin = image.parent.parent / "depth" / image.name
    if image.parent.name == "color" and twin.is_file():
        if camera_file is None and (image.parent.parent / "camera.json").is_file():
            camera_file = image.parent.parent / "camera.json"
        return image, twin, camera_file
    return image, None, camera_file


def raise_input(message: str) -> None:
    from tensegrity_base.errors import InputError

    raise InputError(message)


def run(args: argparse.Namespace) -> int:
    import math

    import cv2

    from tensegrity_base.camera.calibration import calibrate_from_image
    from tensegrity_base.camera.model import CameraModel, load_camera, save_camera
    from tensegrity_base.errors import InputError
    from tensegrity_base.pose.geometry import robot_reference

    if args.depth and args.no_depth:
        raise InputError("--depth and --no-depth contradict each other; give one")
    path, depth_path, folder_camera = _find_inputs(Path(args.image), args.depth, args.no_depth)
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"{path}: cannot read the image (missing or not an image)")
    ref_cam = robot_reference()["camera"]
    intrinsics_file = args.intrinsics or folder_camera
    if intrinsics_file:
        intr = load_camera(intrinsics_file)
    else:
        e = ref_cam["example_intrinsics"]
        intr = CameraModel(bgr.shape[1], bgr.shape[0], e["fx"], e["fy"], e["cx"], e["cy"],
                           float(ref_cam["depth_scale_units_per_m"]["L515"]))
    if args.depth_scale is not None:
        if args.depth_scale <= 0:
            raise InputError(f"--depth-scale must be positive, got {args.depth_scale}")
        intr = CameraModel(intr.width, intr.height, intr.fx, intr.fy, intr.cx, intr.cy, args.depth_scale)
    depth = None
    if depth_path is not None:
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if depth is None or depth.dtype != "uint16" or depth.ndim != 2:
            raise InputError(f"{depth_path}: expected a 16-bit single-channel depth PNG")
    size = float(ref_cam["apriltag"]["size_m"]) if args.tag_size is None else args.tag_size
    cal = calibrate_from_image(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), intr, size, (args.tag_x, args.tag_y),
                               math.radians(args.tag_yaw_deg), image_name=str(path), depth=depth,
                               detector=args.detector)
    save_camera(cal.camera, args.out)
    how = f"floor plane from depth {depth_path}" if cal.used_depth else "colour only"
    print(f"tag {cal.tag_id}: camera {cal.camera_height_m:.3f} m above the floor ({how})")
    print(f"  tag corners: reprojection error {cal.reprojection_rms_px:.3f} px, on the floor {cal.floor_rms_mm:.1f} mm rms")
    if cal.expected_floor_error_mm is not None:
        print(f"  expected floor error at the image edges (0.25 px corner noise): {cal.expected_floor_error_mm:.1f} mm")
    if cal.measured_tag_size_m is not None:
        print(f"  tag side measured on the depth image: {cal.measured_tag_size_m:.3f} m (--tag-size {size:g} m)")
    for warning in cal.warnings:
        print(f"warning: {warning}")
    print(f"wrote {args.out}")
    return 0
