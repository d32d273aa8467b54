"""`tensegrity-base run`: the navigation daemon (closed loop by default) on the SIL twin or the robot."""
from __future__ import annotations

import argparse
import datetime as _dt
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tensegrity_base.errors import InputError

DEFAULT_COURSE = Path(__file__).resolve().parents[1] / "data" / "default_course.yaml"


def default_library(platform: str | None = None) -> Path:
    """The packaged published primitive table of ``platform`` (data/libraries/published_PLATFORM.json)."""
    from tensegrity_base.data_files import DEFAULT_PLATFORM, published_library

    return published_library(platform or DEFAULT_PLATFORM)


def library_path(args: argparse.Namespace) -> str:
    """--library, else the packaged published table of --platform."""
    return str(args.library) if args.library else str(default_library(args.platform))


def _fraction(text: str) -> float:
    v = float(text)
    if not 0.0 <= v < 1.0:
        raise argparse.ArgumentTypeError(f"{text}: must be a fraction in [0, 1)")
    return v


def _bind(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    try:
        return (host or "0.0.0.0", int(port))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: expected HOST:PORT") from None


def robot_bind(robot: str, text: str | None) -> tuple[str, int]:
    """The base station's UDP address for an interactive tool: HOST:PORT if given; otherwise any free
    loopback port for the SIL twin (it tells its struts) and 0.0.0.0:9750 for the robot (the port
    the struts were provisioned to send to)."""
    if text:
        return _bind(text)
    return ("127.0.0.1", 0) if robot == "sil" else ("0.0.0.0", 9750)


def add_link_options(p: argparse.ArgumentParser, default_robot: str) -> None:
    """--robot, --key-file and --bind of the interactive tools (teleop, calibrate-strain)."""
    other = "udp" if default_robot == "sil" else "sil"
    names = {"sil": "the SIL twin", "udp": "the robot over UDP"}
    p.add_argument("--robot", choices=["sil", "udp"], default=default_robot,
                   help=f"{names[default_robot]} (default) or {names[other]}")
    p.add_argument("--key-file", default=None, help="robot key file (64 hex digits); needed with --robot udp")
    p.add_argument("--bind", default=None, help="base station UDP address HOST:PORT (default: 0.0.0.0:9750 for "
                   "--robot udp, the port the struts send to; a free loopback port for --robot sil)")
    p.add_argument("--discover-timeout-s", type=float, default=5.0,
                   help="give up (exit 2, naming the missing struts) when they have not all said HELLO within "
                        "this many seconds (default 5)")


def add_common_options(p: argparse.ArgumentParser) -> None:
    """Options shared by `run` and the SIL benchmark."""
    p.add_argument("--course", default=str(DEFAULT_COURSE), help="course file (YAML or JSON, docs/file_formats.md); "
                   "default: the package's default_course.yaml")
    p.add_argument("--library", default=None,
                   help="primitive library: ours, or the authors' primitive_tables.json (default: the packaged "
                        "published table of --platform)")
    p.add_argument("--platform", default=None,
                   help="robot build (default open_source_platform): picks the default library and the table "
                        "imported from primitive_tables.json")
    p.add_argument("--mode", choices=["closed", "open"], default="closed",
                   help="closed: re-plan after every primitive (default); open: plan once, execute it all")
    p.add_argument("--noise", default="flat", choices=["flat", "drop", "incline", "granular", "none"],
                   help="SIL per-primitive execution noise preset (paper Table II rows; default flat)")
    p.add_argument("--noise-pos-m", type=float, default=None, help="SIL: override the mean position error (m)")
    p.add_argument("--noise-ang-deg", type=float, default=None, help="SIL: override the mean heading error (deg)")
    p.add_argument("--sil-camera", choices=["render", "truth"], default="render",
                   help="SIL camera: render = synthetic renderer + pose estimator; truth = plant pose + noise")
    p.add_argument("--sil-clock", choices=["real", "stepped"], default="real",
                   help="SIL clock: real = the struts and the daemon keep wall-clock time (default, as the robot); "
                        "stepped = the struts' built-in plant and the daemon advance together in 5 ms steps, never "
                        "waiting on the wall clock (needs --sil-camera truth; one seed gives one run)")
    p.add_argument("--seed", type=int, default=0, help="SIL random seed (noise, camera, datagram loss)")
    p.add_argument("--loss", type=_fraction, default=0.0,
                   help="drop this fraction of datagrams in each direction at the base station (tests)")
    p.add_argument("--strut-sil", default=None, help="path of the strut-sil binary (default: build/host/firmware)")
    p.add_argument("--tendon-speed", type=float, default=1.0,
                   help="SIL: speed factor of the struts' built-in motor model (strut-sil --plant-speed); "
                        "1 = the real motors (a roll takes about 5 s), the demo uses 3")
    p.add_argument("--strut-arg", action="append", default=[], metavar="ARG",
                   help="extra option passed to every strut-sil process (repeatable), e.g. --strut-arg=--plant-noise")
    p.add_argument("--max-pose-age-s", type=float, default=0.5, help="never use a pose older than this (s)")
    p.add_argument("--invalid-pose-limit-s", type=float, default=3.0,
                   help="end the run after this long without a valid pose (s)")
    p.add_argument("--plan-budget-s", type=float, default=2.0, help="planning time budget per plan (s)")
    p.add_argument("--plan-margin-m", type=float, default=0.0,
                   help="grow obstacles by this much for planning (contact is judged on the real course)")
    p.add_argument("--footprint", choices=("reference", "caps", "rectangle"), default=None,
                   help="planner footprint: reference (end-cap hull united with the paper's rectangle, default), "
                        "caps (the end-cap hull alone, 0.30 x 0.28 m) or rectangle (the paper's 0.33 x 0.15 m)")
    p.add_argument("--risk-bound", type=float, default=None,
                   help="planner's chance constraint: largest estimated closed-loop chance of contact per plan "
                        "before it searches again with extra margins (default 0.01; 0 = off)")
    p.add_argument("--max-primitives", type=int, default=80, help="end the run after this many primitives")
    p.add_argument("--step-timeout-s", type=float, default=8.0,
                   help="per-step timeout loaded into the struts (s); the base gives up 1 s later")
    p.add_argument("--heartbeat-hz", type=float, default=50.0, help="heartbeat rate to the struts (>= 10 Hz)")
    p.add_argument("--reboot-wait-s", type=float, default=5.0,
                   help="a strut that rebooted or went silent must be heard again within this (s), else the "
                        "run ends; after it is back it is re-configured, re-armed and the loop re-plans")
    p.add_argument("--max-reboots", type=int, default=3,
                   help="reboots of one strut recovered in a run; one more ends the run with that reason")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help="run the navigation loop (SIL twin or robot)",
                              description=__doc__)
    add_common_options(p)
    p.add_argument("--robot", choices=["sil", "udp"], default="sil",
                   help="sil: three strut-sil processes on loopback + the primitive-level plant; udp: the robot")
    p.add_argument("--camera", choices=["sim", "realsense", "replay"], default="sim",
                   help="pose source: sim (the SIL camera, see --sil-camera), realsense or replay (robot)")
    p.add_argument("--log", default=None, help="run folder to write (default runs/<date-time>)")
    p.add_argument("--key-file", default=None, help="robot key (64 hex digits); SIL makes a fresh one")
    p.add_argument("--bind", type=_bind, default=("127.0.0.1", 0),
                   help="base station UDP address HOST:PORT (udp robot: the port the struts send to)")
    p.add_argument("--calibration", default=None,
                   help="strain calibration JSON ({m: [9], b: [9]} or a robot file) to push to the struts "
                        "before arming; SIL default: the reference calibration its plant model uses")
    p.add_argument("--camera-config", metavar="CAMERA.json", default=None,
                   help="calibrated camera file (calibrate-camera): required with --camera realsense (its "
                        "T_world_camera); with --camera replay it defaults to FRAMES/camera.json")
    p.add_argument("--frames", metavar="DIR", default=None,
                   help="--camera replay: the frames folder to play (color/, depth/, optional strain/ truth/), "
                        "at the pace it was recorded")
    p.add_argument("--tracker-config", metavar="FILE", default=None,
                   help="pose-estimator settings for --camera realsense|replay (JSON/YAML, version 1: HSV "
                        "ranges, weights, thresholds); default: the reference settings")
    p.add_argument("--no-strain", action="store_true",
                   help="--robot udp: do not feed the struts' telemetry strain lengths to the pose estimator "
                        "(e.g. sensors not calibrated)")
    p.add_argument("--camera-max-hz", type=float, default=30.0,
                   help="--camera realsense|replay: estimate at most this many frames per second (default 30)")
    p.add_argument("--no-plot", action="store_true", help="do not draw trajectory.png")
    p.add_argument("--json", action="store_true", help="print the end record as JSON")
    add_view_options(p)
    p.set_defaults(func=run)


def add_view_options(p: argparse.ArgumentParser) -> None:
    """--view, --foxglove, --quiet, --no-mcap, --frame-hz (tensegrity_base.view)."""
    p.add_argument("--view", nargs="?", const="127.0.0.1:8750", default=None, metavar="HOST:PORT",
                   help="serve a live view of the run (course, pose, plan, strut health, camera) at "
                        "http://HOST:PORT/ (default 127.0.0.1:8750; port 0 picks a free one)")
    p.add_argument("--foxglove", nargs="?", const="127.0.0.1:8765", default=None, metavar="HOST:PORT",
                   help="serve the run live over the Foxglove WebSocket protocol (the channels of run.mcap) "
                        "for the Foxglove app: ws://HOST:PORT (default 127.0.0.1:8765)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress line per primitive on stderr (the end line on stdout stays)")
    p.add_argument("--no-mcap", action="store_true", help="do not write run.mcap (log.jsonl is always written)")
    p.add_argument("--frame-hz", type=float, default=2.0,
                   help="camera frames kept in run.mcap and shown live, per second at most (new images "
                        "only: a robot at rest is one image; default 2)")


def build_spec(args: argparse.Namespace, run_dir: Path, robot: str = "sil") -> object:
    """A RunSpec from parsed options (shared with the SIL benchmark)."""
    from tensegrity_base.course import load_course
    from tensegrity_base.planner.library import load_library

    course = load_course(args.course)  # bad files stop here, before the daemon's imports
    library = load_library(library_path(args), args.platform)
    from tensegrity_base.daemon.loop import LoopConfig
    from tensegrity_base.daemon.session import RunSpec
    from tensegrity_base.sil.noise import noise_model
    from tensegrity_base.sil.robot import SilOptions

    if args.reboot_wait_s <= 0 or args.max_reboots < 0:
        raise InputError(f"--reboot-wait-s {args.reboot_wait_s} / --max-reboots {args.max_reboots}: "
                         "the wait must be positive and the count zero or more")
    if robot == "sil" and args.sil_clock == "stepped" and args.sil_camera != "truth":
        raise InputError("--sil-clock stepped needs --sil-camera truth: the rendered SIL camera is a 30 Hz "
                         "stream on the wall clock")
    if args.heartbeat_hz < 10:
        raise InputError(f"--heartbeat-hz {args.heartbeat_hz}: the struts need at least 10 Hz")
    loop = LoopConfig(mode=args.mode, max_pose_age_s=args.max_pose_age_s,
                      invalid_pose_limit_s=args.invalid_pose_limit_s, plan_budget_s=args.plan_budget_s,
                      max_primitives=args.max_primitives, step_timeout_s=args.step_timeout_s,
                      reboot_wait_s=args.reboot_wait_s, max_reboots=args.max_reboots)
    sil = SilOptions(noise=noise_model(args.noise, args.noise_pos_m, args.noise_ang_deg), seed=args.seed,
                     camera=args.sil_camera, strut_sil=args.strut_sil, clock=args.sil_clock,
                     strut_args=[*([f"--plant-speed={args.tendon_speed}"] if args.tendon_speed != 1.0 else []),
                                 *args.strut_arg]) if robot == "sil" else None
    from tensegrity_base.link.provision import default_calibration_path

    calibration = Path(args.calibration) if getattr(args, "calibration", None) else (
        default_calibration_path() if robot == "sil" else None)
    return RunSpec(calibration=calibration, course=course, course_path=str(args.course), library=library, library_path=library_path(args),
                   run_dir=run_dir, robot=robot, loop=loop, plan_margin_m=args.plan_margin_m,
                   planner_config=_planner_config(args), sil=sil, loss=args.loss, heartbeat_hz=args.heartbeat_hz,
                   key_file=Path(args.key_file) if getattr(args, "key_file", None) else None,
                   bind=getattr(args, "bind", ("127.0.0.1", 0)))


def _planner_config(args: argparse.Namespace) -> Any:
    """PlannerConfig with --footprint and --risk-bound, or None (the default config) without them."""
    changes = {k: v for k, v in (("footprint", getattr(args, "footprint", None)),
                                 ("risk_bound", getattr(args, "risk_bound", None))) if v is not None}
    if not changes:
        return None
    from tensegrity_base.planner import PlannerConfig

    return PlannerConfig(**changes)


def _check_udp(args: argparse.Namespace) -> None:
    """Options of `--robot udp` a user can get wrong, checked before any camera or strut is touched."""
    from tensegrity_base.link.keys import load_key

    if args.camera == "sim":
        raise InputError("--robot udp needs a real pose source: --camera realsense or replay")
    if not args.key_file:
        raise InputError("--robot udp needs --key-file (the robot's key, 64 hex digits; the struts hold the same)")
    load_key(args.key_file)
    if args.camera_max_hz <= 0:
        raise InputError(f"--camera-max-hz {args.camera_max_hz}: must be a positive rate in Hz")


def camera_started_hook(camera: Any, use_strain: bool,
                        then: Callable[[dict], None] | None = None) -> Callable[[dict], None]:
    """RunSpec.on_started hook for a daemon.camera_pose.CameraPoseSource: once the struts are up,
    feed their strain telemetry to its estimator (unless `use_strain` is False) and log the camera."""
    from tensegrity_base.daemon.telemetry_strain import TelemetryStrain

    def hook(ctx: dict) -> None:
        if use_strain:
            camera.attach_strain(TelemetryStrain(ctx["link"]))
        ctx["navigator"].log.write("camera", name=camera.name, strain="telemetry" if use_strain else "off",
                                   frames_estimated=camera.frames_estimated)
        if then is not None:
            then(ctx)
    return hook


def open_view(args: argparse.Namespace, spec: Any) -> Any:
    """The --view / --foxglove / --quiet / --no-mcap / --frame-hz wiring of a RunSpec."""
    from tensegrity_base.view.wiring import RunViews

    return RunViews.from_args(args, spec)


def run(args: argparse.Namespace) -> int:
    if args.robot == "sil" and args.camera != "sim":
        raise InputError(f"--camera {args.camera}: the SIL robot has only the sim camera")
    if args.robot == "sil":
        used = [o for o, v in (("--camera-config", args.camera_config), ("--frames", args.frames),
                               ("--tracker-config", args.tracker_config)) if v is not None]
        if used:
            raise InputError(f"{', '.join(used)}: for the robot's camera (--robot udp); the SIL camera has its own")
    camera = view = None
    if args.robot == "udp":
        _check_udp(args)
        from tensegrity_base.course import load_course
        from tensegrity_base.planner.library import load_library

        load_course(args.course)  # bad course or library files stop the run before the camera starts
        load_library(library_path(args), args.platform)
        from tensegrity_base.daemon.robot_camera import open_robot_camera

        camera = open_robot_camera(args.camera, args.camera_config, args.frames, args.tracker_config,
                                   args.camera_max_hz)
    try:
        run_dir = Path(args.log) if args.log else Path("runs") / _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        spec = build_spec(args, run_dir, args.robot)
        from tensegrity_base.daemon.session import run_session

        spec.plot = not args.no_plot
        view = open_view(args, spec)
        if camera is not None:
            spec.camera = camera
            spec.on_started = camera_started_hook(camera, not args.no_strain, then=view.on_started)
        else:
            spec.on_started = view.on_started
        end = run_session(spec)
    finally:
        if camera is not None:
            camera.close()
        if view is not None:
            view.close()
    if args.json:
        print(json.dumps(end))
    else:
        verdict = "SUCCESS" if end.get("success") else ("INTERRUPTED" if end.get("signal") else "FAILURE")
        print(f"{verdict}: {end.get('reason')}; {end.get('primitives', 0)} primitives; run folder {run_dir}")
    return exit_status(end)


#: exit status of a run stopped by a signal: 128 + the signal number, as a shell reports it
SIGNAL_EXIT = {"SIGINT": 130, "SIGTERM": 143}


def exit_status(end: dict[str, Any]) -> int:
    """0 on success, 130 after Ctrl-C, 143 after SIGTERM, 1 for any other failed run."""
    if end.get("success"):
        return 0
    return SIGNAL_EXIT.get(str(end.get("signal")), 1)
