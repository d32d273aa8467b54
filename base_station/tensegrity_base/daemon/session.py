"""One run of the daemon from start to a complete log: set up the robot (SIL or UDP), discover and
arm the struts, run the loop, and on every way out (the loop's end, a fault, a lost strut, an
exception, Ctrl-C, SIGTERM) send ESTOP to the struts before closing the log and drawing the plot.
"""
from __future__ import annotations

import shutil
import signal
import tempfile
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tensegrity_base.daemon.loop import LoopConfig, Navigator, Outcome, RobotHooks
from tensegrity_base.daemon.margin import inflate
from tensegrity_base.daemon.plot import plot_run
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.errors import InputError
from tensegrity_base.link.keys import load_key, next_boot_id, write_key
from tensegrity_base.link.link import LinkError, StrutLink
from tensegrity_base.link.provision import load_calibration, push_calibration


@dataclass
class RunSpec:
    """Everything a run needs (the `run` command fills it from its options)."""

    course: Any
    course_path: str
    library: Any
    library_path: str
    run_dir: Path
    robot: str = "sil"
    loop: LoopConfig = field(default_factory=LoopConfig)
    sil: Any = None  # sil.robot.SilOptions when robot == "sil"
    key_file: Path | None = None
    bind: tuple[str, int] = ("127.0.0.1", 0)
    loss: float = 0.0
    heartbeat_hz: float = 50.0
    discover_timeout_s: float = 8.0
    planner_config: Any = None
    camera: Any = None  # a PoseSource for robot == "udp"
    plan_margin_m: float = 0.0  # obstacles grown by this for planning (daemon.margin)
    calibration: Path | None = None  # strain calibration to push before ARM (SIL: the reference one)
    plot: bool = True
    on_started: Any = None  # callable(session) for tests: called once the loop is about to start
    mcap: bool = True  # write run.mcap beside log.jsonl (view.record)
    foxglove_ws: tuple[str, int] | None = None  # also serve run.mcap's channels live to Foxglove here
    observers: list[Any] = field(default_factory=list)  # more RunLog observers (live view, progress lines)
    frame_hz: float = 2.0  # camera frames kept for run.mcap and the live view, per second at most
    clock: Any = None  # the run's clock (tensegrity_base.clock); None: real time. The twin's is stepped


class _Terminated(Exception):
    pass


def _sigterm(signum: int, frame: Any) -> None:
    raise _Terminated()


def make_planner(library: Any, course: Any, config: Any = None, worker: bool = False) -> Any:
    """The run's planner; with `worker` its searches run in a worker process (daemon/planner_worker.py:
    on the real clock a search in this process starves the heartbeat thread on a loaded machine)."""
    import multiprocessing

    from tensegrity_base.planner import Planner, PlannerConfig

    # a daemonic process (a pool's worker) may not start processes of its own: it plans in process
    if worker and not multiprocessing.current_process().daemon:
        from tensegrity_base.daemon.planner_worker import PlannerWorker

        return PlannerWorker(library, course, config or PlannerConfig())
    return Planner(library, course, config or PlannerConfig())


def run_session(spec: RunSpec) -> dict[str, Any]:
    """Run once; returns the end record (also written to the log and summary.json)."""
    from tensegrity_base.planner.library import library_to_dict
    from tensegrity_base.view.observers import run_observers

    run_dir = Path(spec.run_dir)
    clock, own_clock = _run_clock(spec)
    log = RunLog(run_dir, {"mode": spec.loop.mode, "robot": spec.robot, "course_path": spec.course_path,
                           "library_path": spec.library_path, "loss": spec.loss, "heartbeat_hz": spec.heartbeat_hz, "plan_margin_m": spec.plan_margin_m,
                           "loop": asdict(spec.loop),
                           "sil": _sil_meta(spec.sil) if spec.sil is not None else None},
                 observers=run_observers(spec, run_dir), clock=clock)
    log.save_json("course.json", spec.course.to_dict())
    log.save_json("library.json", library_to_dict(spec.library))
    robot = None
    planner: Any = None
    link: StrutLink | None = None
    nav: Navigator | None = None
    private: Path | None = None
    end: dict[str, Any] = {"success": False, "reason": "not started", "ended_by": "setup"}
    old_term = signal.signal(signal.SIGTERM, _sigterm) if _main_thread() else None
    # Ctrl-C must stop the robot even when the daemon was started with SIGINT ignored (a shell's
    # background job, nohup, some CI runners): Python then leaves SIGINT ignored, so set it here.
    old_int = signal.signal(signal.SIGINT, signal.default_int_handler) if _main_thread() else None
    try:
        if spec.robot == "sil":
            from tensegrity_base.sil.robot import SilRobot

            work = run_dir / "sil"  # the struts' logs
            work.mkdir(exist_ok=True)
            # the key and the struts' stored configs (which hold it) live in a private folder (0700),
            # removed at the end: run folders are what people share
            private = Path(tempfile.mkdtemp(prefix="tg-sil-"))
            key_file = spec.key_file or private / "robot.key"
            key = load_key(key_file) if spec.key_file else write_key(key_file)
            link = StrutLink(key, next_boot_id(), bind=spec.bind, heartbeat_hz=spec.heartbeat_hz, loss=spec.loss,
                             seed=spec.sil.seed + 2, on_record=log.write, clock=clock)
            robot = SilRobot(spec.course, spec.library, key_file, work, spec.sil, state_root=private, clock=clock)
            from tensegrity_base.view.frames import attach_frames

            attach_frames(robot.camera, log, spec.frame_hz)
            robot.start(link.port)
            camera, on_done = robot.camera, robot.on_primitive_done
        else:
            if spec.key_file is None:
                raise LinkError("--robot udp needs --key-file (the robot's key)")
            link = StrutLink(load_key(spec.key_file), next_boot_id(), bind=spec.bind, heartbeat_hz=spec.heartbeat_hz,
                             loss=spec.loss, on_record=log.write, clock=clock)
            camera, on_done = spec.camera, None
            from tensegrity_base.view.frames import attach_frames

            attach_frames(camera, log, spec.frame_hz)
        # Built before discovery starts the heartbeats (building it holds this process's interpreter
        # lock for a while). Its searches run in a worker process on the real clock; on a stepped clock
        # a search takes no stepped time and cannot delay a heartbeat, so it stays in this process.
        planner = make_planner(spec.library, inflate(spec.course, spec.plan_margin_m), spec.planner_config,
                               worker=not getattr(clock, "stepped", False))
        found = link.discover(timeout_s=spec.discover_timeout_s)
        log.write("discovered", struts={s: {"fw": i.fw, "addr": list(i.addr), "boot_id": i.boot_id}
                                        for s, i in found.items()})
        hooks = RobotHooks(on_done=on_done)
        if robot is not None:
            hooks.on_start, hooks.on_aborted = robot.on_primitive_start, robot.on_primitive_aborted
        if spec.calibration is not None:
            cal = load_calibration(spec.calibration)
            push_calibration(link, cal)
            log.write("calibration_pushed", source=str(spec.calibration))
            hooks.reconfigure = _repush(link, cal, log, str(spec.calibration))
        link.arm(found)
        nav = Navigator(spec.course, spec.library, planner, link, camera, log, spec.loop, hooks=hooks)
        if spec.on_started is not None:
            spec.on_started({"link": link, "robot": robot, "navigator": nav})
        out: Outcome = nav.run()
        end = {"success": out.success, "reason": out.reason, "ended_by": out.ended_by,
               "primitives": out.primitives, "collisions": out.collisions,
               "distance_to_goal_m": out.distance_to_goal_m}
    except InputError as exc:  # bad options or files: the CLI prints it plainly (exit 2) after cleanup
        end = {"success": False, "reason": f"input: {exc}", "ended_by": "input"}
        raise
    except KeyboardInterrupt:
        end = {"success": False, "reason": "interrupted (Ctrl-C)", "ended_by": "interrupt", "signal": "SIGINT",
               **_so_far(nav)}
    except _Terminated:
        end = {"success": False, "reason": "terminated (SIGTERM)", "ended_by": "interrupt", "signal": "SIGTERM",
               **_so_far(nav)}
    except LinkError as exc:
        end = {"success": False, "reason": f"link: {exc}", "ended_by": "link"}
    except Exception as exc:  # noqa: BLE001 - any failure must still stop the motors and close the log
        log.write("exception", error=repr(exc), traceback=traceback.format_exc())
        end = {"success": False, "reason": f"exception: {exc!r}", "ended_by": "exception"}
    finally:
        if _main_thread():  # a second Ctrl-C or SIGTERM must not cut the ESTOP and the records short
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        try:
            if link is not None and link.struts:
                t0 = link.clock.now()
                # SPEC ESTOP reasons: 0 operator, 1 planner or dispatcher, 2 pose lost, 3 link, 4 other
                reason = {"interrupt": 0, "pose": 2, "link": 3, "strut": 3, "exception": 4}.get(end.get("ended_by"), 1)
                silent = link.estop(reason=reason)
                log.write("estop", struts=sorted(link.struts), unacknowledged=silent, took_s=link.clock.now() - t0)
                log.write("stopped", struts=_wait_stopped(link, t0))
                link.stop_heartbeats()
                health = {s: h.as_dict(link.clock.now()) for s, h in link.health.items()}
                log.write("health", struts=health, dropped={**link.dropped, "heartbeat_tx": link.heartbeats_dropped})
        finally:
            if robot is not None and hasattr(robot, "plant"):
                end.setdefault("truth_pose", list(robot.plant.pose))
                end.setdefault("truth_distance_to_goal_m", float(
                    ((robot.plant.pose[0] - spec.course.goal[0]) ** 2 +
                     (robot.plant.pose[1] - spec.course.goal[1]) ** 2) ** 0.5))
            log.close(**end)
            if robot is not None and hasattr(robot, "stop_clock"):
                robot.stop_clock()  # a stepped SIL clock runs the link's pump: it stops first
            if own_clock:
                clock.leave()
            if link is not None:
                link.close()
            if robot is not None:
                robot.close()
            if hasattr(planner, "close"):
                planner.close()
            if private is not None:
                shutil.rmtree(private, ignore_errors=True)
            if old_term is not None:
                signal.signal(signal.SIGTERM, old_term)
            if old_int is not None:
                signal.signal(signal.SIGINT, old_int)
    if spec.plot:
        end["plot"] = str(plot_run(run_dir))
    return end


def _run_clock(spec: RunSpec) -> tuple[Any, bool]:
    """The run's clock and whether this run owns it: the spec's (the twin's); a SteppedClock for a
    SIL run on the stepped clock (its SilStepper advances it, and waits for this thread: joined
    here); else None (real time)."""
    if spec.clock is not None or spec.robot != "sil" or spec.sil is None or spec.sil.clock != "stepped":
        return spec.clock, False
    from tensegrity_base.clock import SteppedClock

    clock = SteppedClock(start=0.0, wall_timeout_s=60.0)
    clock.join()  # this thread runs the daemon: the stepper waits for it at every step
    return clock, True


def _so_far(nav: Navigator | None) -> dict[str, Any]:
    """An interrupted run's end fields: what the loop had done (records of completed primitives
    written first), or zeros when it never started."""
    if nav is None:
        return {"primitives": 0, "collisions": 0, "distance_to_goal_m": None}
    try:
        nav.finish_records()
    except Exception as exc:  # noqa: BLE001 - the end record matters more than one primitive's
        nav.log.write("exception", error=repr(exc), where="finish_records")
    return nav.summary()


def _repush(link: StrutLink, cal: dict[str, list[float]], log: RunLog, source: str) -> Any:
    """The recovery's CONFIG step: the strain calibration again, to the struts that rebooted."""
    def push(struts: list[int]) -> None:
        push_calibration(link, cal, struts)
        log.write("calibration_pushed", source=source, struts=struts, after="reboot")
    return push


def _wait_stopped(link: StrutLink, since: float, timeout_s: float = 0.5) -> dict[int, Any]:
    """Per strut: the first telemetry after ESTOP (state, motor commands), or None if it went silent."""
    out: dict[int, Any] = {}
    deadline = link.clock.now() + timeout_s
    while link.clock.now() < deadline:
        for s, h in link.health.items():
            # a telemetry frame sent after the ESTOP arrived (50 ms margin for frames already in flight)
            if s in link.struts and s not in out and h.telemetry_rx_t is not None and h.telemetry_rx_t > since + 0.05:
                out[s] = {"state": h.state, "motor_cmd": list(h.telemetry["motor_cmd"])}
        if len(out) == len(link.struts):
            break
        link.clock.sleep(0.02)
    return {s: out.get(s) for s in sorted(link.struts)}


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _sil_meta(sil: Any) -> dict[str, Any]:
    return {"noise": {"name": sil.noise.name, "pos_m": sil.noise.pos_m, "ang_rad": sil.noise.ang_rad},
            "seed": sil.seed, "camera": sil.camera, "start_face": sil.start_face, "clock": sil.clock}
