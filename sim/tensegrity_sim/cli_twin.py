"""`tensegrity-sim twin`: the whole stack on the physics (three strut-sil processes on the torch
simulator, the navigation daemon of `tensegrity-base run` over real UDP); see tensegrity_sim/twin/."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from tensegrity_base.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    from tensegrity_sim.twin.run import DEFAULT_LIBRARY, DEFAULT_START_FACE

    p = subparsers.add_parser("twin", help="run the navigation daemon on the physics twin (real firmware, torch physics)",
                              description=__doc__)
    p.add_argument("--course", required=True, help="course file (YAML or JSON, docs/file_formats.md)")
    p.add_argument("--log", required=True, help="run folder to write (log.jsonl, summary.json, trajectory.png)")
    p.add_argument("--mode", choices=["closed", "open"], default="closed",
                   help="closed: re-plan after every primitive (default); open: plan once, execute it all")
    p.add_argument("--robot-file", default="open_source_platform",
                   help="robot file (path, or a built-in platform name) the physics simulates "
                        "(default open_source_platform)")
    p.add_argument("--terrain", default="flat", metavar="SPEC",
                   help="ground the physics runs on (tensegrity_sim/terrain.py specs): flat (default), "
                        "step:EDGE_X_M:DROP_M (a drop the robot rolls off), patches:MU_SCALE:XMIN:XMAX:YMIN:YMAX[,...] "
                        "(friction patches on flat ground), ramp:DEG:X0:X1 (flat, an incline of DEG from x = X0 to X1, "
                        "flat on top: the paper's 8 deg incline on part of the course), BASE+patches:... (patches on "
                        "another terrain); a whole-course incline is refused (the start state is settled on flat ground)")
    p.add_argument("--start-drop-m", type=float, default=0.0, metavar="H",
                   help="the robot starts H metres above its rest pose and falls at t = 0 (the paper's drop "
                        "test used 0.37 m); default 0")
    p.add_argument("--library", default=str(DEFAULT_LIBRARY),
                   help="primitive library the daemon plans with (default: "
                        "sim/libraries/open_source_platform_sim_landing_turns.json, made by `tensegrity-sim "
                        "primitives --faces landing --only ...` with the firmware's controller, from the faces "
                        "every roll after the first starts on: the 5 rolls that land on one of them, cw and ccw; "
                        "see twin/run.py DEFAULT_LIBRARY); or "
                        "the published tables, e.g. base_station/tensegrity_base/data/libraries/published_original_platform.json")
    p.add_argument("--platform", default=None, help="platform inside primitive_tables.json")
    p.add_argument("--start-face", default=DEFAULT_START_FACE,
                   help=f"ground face the robot starts at rest on (default {DEFAULT_START_FACE}, a landing face: "
                        "the face class rolls land on and the default library was made on; 0,2,5 starts on the "
                        "gait tables' roll cycle, which only the first primitive then sees)")
    p.add_argument("--seed", type=int, default=0, help="camera noise seed (with the stepped clock it decides the run)")
    p.add_argument("--camera", choices=["render", "truth"], default="render",
                   help="render (default): the simulated end caps rendered and measured by the robot's pose "
                        "estimator, one frame per reading the loop asks for (0.1-0.7 s of CPU each here); "
                        "truth: the physics' pose + Gaussian noise (3 mm, 0.3 deg)")
    p.add_argument("--truth-noise", default="3,0.3", metavar="MM,DEG",
                   help="--camera truth: standard deviation of the Gaussian noise added to the physics' position "
                        "(mm) and heading (deg); default 3,0.3 (the published tracker's accuracy); 0,0 gives the "
                        "plant's exact pose")
    p.add_argument("--max-pose-age-s", type=float, default=None,
                   help="never use a pose older than this (s); default 2.0 with --camera render (a reading is "
                        "as old as its drawing took), 0.5 with --camera truth")
    p.add_argument("--max-primitives", type=int, default=40, help="end the run after this many primitives")
    p.add_argument("--step-timeout-s", type=float, default=8.0, help="per-step timeout loaded into the struts (s)")
    p.add_argument("--plan-budget-s", type=float, default=2.0, help="planning time budget per plan (s)")
    p.add_argument("--plan-margin-m", type=float, default=0.0,
                   help="grow obstacles by this much for planning (contact is judged on the real course)")
    p.add_argument("--jam-tendon", type=int, default=None, metavar="T",
                   help="fault injection: the winch of actuated tendon T (0-5) jams (its rest length no longer "
                        "changes) after --jam-after-s; the struts should report MOTOR_STALL")
    p.add_argument("--jam-after-s", type=float, default=0.0, help="simulated seconds before the winch jams")
    p.add_argument("--exchange-ticks", type=int, default=1, metavar="K",
                   help="strut control ticks (5 ms each) per sensor/motor exchange with the plant (default 1: "
                        "every tick sees fresh tendon lengths; 2 halves the round trips on a loaded machine, "
                        "with readings up to 5 ms old)")
    p.add_argument("--realtime", action="store_true",
                   help="pace the twin to the wall clock (never faster than real time); the rendered camera is "
                        "then a 30 Hz stream whose frames age while they are drawn, as the robot's. Without it (default) "
                        "the plant owns the clock and the daemon steps with it: nothing waits on the wall "
                        "clock, the camera renders a fresh frame for each read (at least one after each primitive) "
                        "and the same seed gives the same log.jsonl apart from wall-clock fields")
    p.add_argument("--strut-sil", default=None, help="path of the strut-sil binary (default: build/host/firmware)")
    p.add_argument("--no-plot", action="store_true", help="do not draw trajectory.png")
    p.add_argument("--json", action="store_true", help="print the end record as JSON")
    p.set_defaults(func=run)


def parse_truth_noise(text: str) -> tuple[float, float]:
    """--truth-noise "MM,DEG" as (mm, deg); an InputError naming the option for anything else."""
    parts = text.split(",")
    try:
        mm, deg = (float(v) for v in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        mm = deg = None
    if mm is None or deg is None or not (0.0 <= mm <= 100.0 and 0.0 <= deg <= 20.0):
        raise InputError(f"--truth-noise {text!r}: give MM,DEG, two numbers (0-100 mm, 0-20 deg), e.g. 3,0.3")
    return mm, deg


def run(args: argparse.Namespace) -> int:
    from tensegrity_sim.twin.run import TwinOptions, run_twin

    for name in ("course", "library"):
        if not Path(getattr(args, name)).is_file():
            raise InputError(f"--{name} {getattr(args, name)}: no such file")
    # the robot file is read here first (torch-free), so a bad value exits 2 naming its field before any
    # process starts (the plant process reads it again)
    from tensegrity_base.robot_description import load_robot

    load_robot(args.robot_file)
    # checked by name here: tensegrity_sim.terrain imports torch, which this (the daemon's) process never does;
    # the plant process parses the numbers
    base, plus, patches = args.terrain.partition("+")
    kind = base.partition(":")[0]
    if kind == "incline":
        raise InputError(f"--terrain {args.terrain}: a whole-course incline is not offered (the twin's start state "
                         "is settled on flat ground); use ramp:DEG:X0:X1 for an incline on part of the course")
    if kind not in ("flat", "step", "ramp", "patches") or (plus and not patches.startswith("patches:")):
        raise InputError(f"--terrain {args.terrain}: kind must be flat, step, ramp or patches, optionally "
                         "followed by +patches:...")
    from tensegrity_base.gaits import canonical_face, tables

    start_face = canonical_face(args.start_face)  # an unknown face is a GaitError naming it (exit 2)
    if start_face not in tables.FACE_MAPPING:
        raise InputError(f"--start-face {args.start_face}: not a resting face")
    if not 0.0 <= args.start_drop_m <= 1.0:
        raise InputError(f"--start-drop-m {args.start_drop_m}: must be 0 to 1 m")
    if not 1 <= args.exchange_ticks <= 20:
        raise InputError(f"--exchange-ticks {args.exchange_ticks}: must be 1 to 20")
    if args.max_primitives < 1 or args.step_timeout_s <= 0 or args.plan_budget_s <= 0 or args.jam_after_s < 0 \
            or (args.max_pose_age_s is not None and args.max_pose_age_s <= 0) or args.plan_margin_m < 0:
        raise InputError("--max-primitives must be >= 1, --step-timeout-s and --plan-budget-s > 0, "
                         "--jam-after-s >= 0, --max-pose-age-s > 0, --plan-margin-m >= 0")
    truth_noise = parse_truth_noise(args.truth_noise)
    end = run_twin(TwinOptions(course=args.course, log=args.log, mode=args.mode, robot_file=args.robot_file,
                               library=args.library, platform=args.platform, seed=args.seed,
                               strut_sil=args.strut_sil, max_primitives=args.max_primitives,
                               step_timeout_s=args.step_timeout_s, plan_budget_s=args.plan_budget_s,
                               jam_tendon=args.jam_tendon, jam_after_s=args.jam_after_s,
                               exchange_ticks=args.exchange_ticks, camera=args.camera, truth_noise=truth_noise, plan_margin_m=args.plan_margin_m,
                               terrain=args.terrain, start_drop_m=args.start_drop_m, start_face=start_face,
                               realtime=args.realtime,
                               max_pose_age_s=args.max_pose_age_s if args.max_pose_age_s is not None else (
                                   2.0 if args.camera == "render" else 0.5), plot=not args.no_plot))
    if args.json:
        print(json.dumps(end))
    else:
        verdict = "success" if end.get("success") else "failure"
        print(f"twin {verdict}: {end.get('reason')}; {end.get('primitives', 0)} primitives; "
              f"real-time factor {end.get('real_time_factor')}; run folder {args.log}")
    return 0 if end.get("success") else 1
