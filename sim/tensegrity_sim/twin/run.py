"""One twin run: the plant process (physics + three strut-sil) and the navigation daemon of
`tensegrity-base run`, talking real UDP on 127.0.0.1.

The daemon is `tensegrity_base.daemon.session.run_session` with robot "twin": its own StrutLink
(discover, calibration CONFIG, ARM, heartbeats), planner and Navigator loop, exactly as on the robot;
only its pose source is the twin's camera and its hooks read the plant's true pose. It runs in this
process, which never imports torch; the physics runs in the spawned plant process.

Clock: the plant owns it. The daemon runs on a `SteppedClock` (tensegrity_base.clock) that this
process's clock thread advances to each plant tick's simulated time: it runs the daemon link's pump
(the struts' datagrams, heartbeats, retries), lets the loop's thread do what is due, and tells the
plant once that thread sleeps until a later time. So nothing waits on the wall clock (planning and
rendering take no simulated time) and two runs with the same seed give the same log apart from
wall-clock fields. `--realtime` also keeps the plant from running ahead of the wall clock.
`real_time_factor` in summary.json is simulated seconds per wall second; its parts say where the
time went.
"""
from __future__ import annotations

import json
import math
import secrets
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tensegrity_base.clock import SteppedClock
from tensegrity_base.sil.plant_port import free_udp_port

from tensegrity_sim.twin.plant_process import PlantSettings, start_plant, stop_plant
from tensegrity_sim.twin.robot import TwinCamera, TwinHooks, TwinRenderCamera

REPO = Path(__file__).resolve().parents[3]
#: Made from rest states on the landing faces (1,2,5; 1,3,4; 0,3,5), where every roll after the first
#: starts (sim/tensegrity_sim/rest.py), and the twin starts the robot on one of them (DEFAULT_START_FACE);
#: every primitive ends back at the rest shape (gaits.execution_targets_mm). Made by `tensegrity-sim
#: primitives --faces landing --only roll_100_100,roll_100_120,roll_120_120,roll_120_140,roll_140_140,cw,ccw`:
#: the other four rolls never end on a landing face (`--chainable 0.9` finds them: roll_100_140,
#: roll_120_100, roll_140_100, roll_140_120), so after them the next primitive starts where the library
#: has no prediction. cw ends on a roll-cycle face too (its share is 0.17), but it is the only motion
#: that backs away from an obstacle: without it 2 of 5 runs on the default course ended with every
#: motion blocked ("start hugs an obstacle"); the roll after it lands back on a landing face.
DEFAULT_LIBRARY = REPO / "sim" / "libraries" / "open_source_platform_sim_landing_turns.json"
DEFAULT_START_FACE = "0,3,5"


@dataclass
class TwinOptions:
    """Options of `tensegrity-sim twin` (see cli_twin for their meaning)."""

    course: str
    log: str
    mode: str = "closed"
    robot_file: str = "open_source_platform"
    library: str = str(DEFAULT_LIBRARY)
    platform: str | None = None
    seed: int = 0
    strut_sil: str | None = None
    max_primitives: int = 40
    step_timeout_s: float = 8.0
    plan_budget_s: float = 2.0
    jam_tendon: int | None = None
    jam_after_s: float = 0.0
    exchange_ticks: int = 1
    camera: str = "render"  # or "truth"
    truth_noise: tuple[float, float] = (3.0, 0.3)  # --camera truth: noise sigma of position (mm), heading (deg)
    max_pose_age_s: float = 2.0
    plan_margin_m: float = 0.0
    terrain: str = "flat"
    start_drop_m: float = 0.0
    plot: bool = True
    start_face: str = DEFAULT_START_FACE
    realtime: bool = False


def _follow_plant(shared: Any, clock: SteppedClock, ticking: threading.Event) -> None:
    """The daemon's clock thread: at each plant tick, advance the clock to its simulated time (the
    clock's drivers, the link's pump, run first), wait until the daemon's thread is idle, tell the
    plant."""
    while ticking.is_set():
        if not shared.tick.acquire(timeout=0.2):
            continue
        with shared.arr.get_lock():
            t = float(shared.arr[1])
        clock.advance_to(t)
        while ticking.is_set() and not clock.wait_idle(wall_timeout_s=0.5):
            pass
        shared.idle.release()


def run_twin(opts: TwinOptions) -> dict[str, Any]:
    """Run once; returns the end record (as summary.json holds it, with real_time_factor)."""
    from tensegrity_base.course import load_course
    from tensegrity_base.daemon.loop import LoopConfig
    from tensegrity_base.daemon.session import RunSpec, run_session
    from tensegrity_base.errors import InputError
    from tensegrity_base.link.provision import default_calibration_path
    from tensegrity_base.planner.library import load_library
    from tensegrity_base.sil.launcher import find_strut_sil

    if opts.jam_tendon is not None and not 0 <= opts.jam_tendon <= 5:
        raise InputError(f"--jam-tendon {opts.jam_tendon}: the actuated tendons are 0 to 5")
    course = load_course(opts.course)
    library = load_library(opts.library, opts.platform)
    exe = find_strut_sil(opts.strut_sil)
    run_dir = Path(opts.log)
    work = run_dir / "twin"
    work.mkdir(parents=True, exist_ok=True)
    key_file = work / "robot.key"
    key_file.write_text(secrets.token_bytes(32).hex() + "\n")
    port = free_udp_port()
    settings = PlantSettings(robot=opts.robot_file, start=tuple(course.start), start_face=opts.start_face,
                             strut_sil=str(exe), key_file=str(key_file), base_port=port, workdir=str(work),
                             jam_tendon=opts.jam_tendon, jam_after_s=opts.jam_after_s,
                             exchange_ticks=opts.exchange_ticks, terrain=opts.terrain,
                             start_drop_m=opts.start_drop_m, realtime=opts.realtime)
    wall0 = time.monotonic()
    proc, shared = start_plant(settings)
    startup_s = time.monotonic() - wall0
    clock = SteppedClock(start=0.0, wall_timeout_s=300.0)
    hooks = TwinHooks(shared, course, clock)

    def started(ctx: dict) -> None:
        nav = ctx["navigator"]
        nav.hooks.on_start, nav.hooks.on_aborted = hooks.on_start, hooks.on_aborted
        nav.hooks.on_done = nav.on_done = hooks.on_done
        nav.log.write("twin", plant="torch physics + 3 strut-sil, the daemon in lockstep on the plant's clock"
                      + (", paced to the wall clock" if opts.realtime else ""),
                      robot_file=opts.robot_file, terrain=opts.terrain, start_drop_m=opts.start_drop_m,
                      camera=opts.camera, seed=opts.seed,
                      truth_noise=list(opts.truth_noise) if opts.camera == "truth" else None,
                      jam_tendon=opts.jam_tendon, jam_after_s=opts.jam_after_s,
                      exchange_ticks=opts.exchange_ticks, startup_s=startup_s,
                      torch_in_daemon="torch" in sys.modules)

    loop = LoopConfig(mode=opts.mode, max_primitives=opts.max_primitives, step_timeout_s=opts.step_timeout_s,
                      plan_budget_s=opts.plan_budget_s, max_pose_age_s=opts.max_pose_age_s, start_face=opts.start_face)
    if opts.camera == "render" and opts.realtime:  # the wall-paced twin: a 30 Hz stream, as the robot's camera
        from tensegrity_sim.twin.stream_camera import TwinStreamCamera

        camera: Any = TwinStreamCamera(shared, course, opts.seed, clock)
    else:  # stepped: rendered on demand, a fresh frame for each read (at least one after each primitive)
        camera = TwinRenderCamera(shared, course, opts.seed, clock) if opts.camera == "render" \
            else TwinCamera(shared, opts.seed, clock, pos_sigma_m=opts.truth_noise[0] / 1000.0,
                            ang_sigma_rad=math.radians(opts.truth_noise[1]))
    spec = RunSpec(course=course, course_path=str(opts.course), library=library, library_path=str(opts.library),
                   run_dir=run_dir, robot="twin", loop=loop, key_file=key_file, bind=("127.0.0.1", port),
                   camera=camera, calibration=default_calibration_path(),
                   plan_margin_m=opts.plan_margin_m, plot=opts.plot, on_started=started, clock=clock)
    cpu0 = time.process_time()
    ticking = threading.Event()
    ticking.set()
    agent = threading.Thread(target=_follow_plant, args=(shared, clock, ticking), name="twin-clock", daemon=True)
    clock.join()  # this thread runs the daemon: the plant waits for it at every tick
    agent.start()
    try:
        end = run_session(spec)
    finally:
        clock.leave()  # first: the plant ticks on without this thread, so the camera's sleep ends
        if hasattr(camera, "close"):
            camera.close()  # the --realtime stream's thread
        daemon_cpu_s = time.process_time() - cpu0
        stop_plant(proc, shared)
        ticking.clear()
        agent.join(timeout=5.0)
        snap = shared.snapshot()
    failure = shared.error_text(timeout_s=1.0)
    err = None if failure is None else f"{failure[0]}: {failure[1]}"
    loop_wall = snap["loop_wall_s"]
    sim_t = snap["sim_t"]
    rtf = {
        "real_time_factor": round(sim_t / loop_wall, 4) if loop_wall > 0 else None,
        "real_time_factor_parts": {
            "sim_s": round(sim_t, 3), "wall_s": round(loop_wall, 3), "behind_s": round(snap["behind_s"], 3),
            "physics_cpu_s": round(snap["physics_cpu_s"], 3),
            "physics_rtf": round(sim_t / snap["physics_cpu_s"], 3) if snap["physics_cpu_s"] > 0 else None,
            "struts_exchange_wall_s": round(snap["exchange_wall_s"], 3),
            "struts_rtf": round(sim_t / snap["exchange_wall_s"], 3) if snap["exchange_wall_s"] > 0 else None,
            "plant_capacity_rtf": round(sim_t / (snap["physics_cpu_s"] + snap["exchange_wall_s"]), 3)
            if sim_t > 0 else None,
            "plant_loop_cpu_s": round(snap["loop_cpu_s"], 3),
            "struts_cpu_s": round(snap["struts_cpu_s"], 3),
            "daemon_cpu_s": round(daemon_cpu_s, 3),
            # CPU seconds per simulated second of each part: on an idle machine the twin keeps real
            # time when each process's is below 1 and their sum below the number of cores
            "cpu_per_sim_s": {k: round(v / sim_t, 3) if sim_t > 0 else None for k, v in (
                ("physics", snap["physics_cpu_s"]), ("plant_loop", snap["loop_cpu_s"]),
                ("struts", snap["struts_cpu_s"]), ("daemon", daemon_cpu_s))},
            "daemon_wait_wall_s": round(snap["daemon_wait_wall_s"], 3),
            "startup_s": round(startup_s, 3), "ticks": snap["ticks"]},
        "truth_pose": list(snap["pose"]),
        "truth_distance_to_goal_m": float(((snap["pose"][0] - course.goal[0]) ** 2 +
                                           (snap["pose"][1] - course.goal[1]) ** 2) ** 0.5),
    }
    if err:
        rtf["plant_error"] = err.splitlines()[0]
    end.update(rtf)
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    summary.update(rtf)
    summary_path.write_text(json.dumps(summary, indent=1))
    return end
