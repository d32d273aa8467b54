"""End-to-end SIL runs against real strut-sil processes (bounded: each well under a minute).

What a lab would notice: a short course is reached; a strut that dies mid-primitive ends the run
safely and the other struts stop; Ctrl-C stops the motors and leaves a complete log; firmware built
from another message table (or holding another key) is refused by name; an unreachable goal ends
the run with that reason; 20 % datagram loss each way still reaches the goal and no motor runs
without heartbeats.

Clock: the tests of the daemon's logic run on the stepped SIL clock (`--sil-clock stepped`: the
struts and the daemon advance together in 5 ms steps, sil/stepper.py), so a loaded machine cannot
make a heartbeat late or a watcher miss its moment: their hooks run as clock drivers, inside the
step, at a stepped time. Two stay on the real clock on purpose: the rendered camera (a 30 Hz stream
on the wall clock, the robot's timing) and Ctrl-C (a real signal to the real-time daemon).
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from tensegrity_base.commands.run import build_spec, register
from tensegrity_base.daemon.session import run_session

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[3]


def write_course(path: Path, obstacles=(), start=(0.3, 0.6, 0.0), goal=(1.1, 0.6), size=(2.0, 1.2)) -> Path:
    path.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": size[0], "ymin": 0.0,
                                                           "ymax": size[1]},
                                "obstacles": list(obstacles), "start": list(start),
                                "goal": {"position": list(goal), "tolerance": 0.33}}))
    return path


def read_records(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "log.jsonl").read_text().splitlines() if line.strip()]


def last(records: list[dict], kind: str) -> dict:
    return next(r for r in reversed(records) if r["kind"] == kind)


STEPPED = ["--sil-clock", "stepped"]


def _cli(args, env=None, timeout=120):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "run", *args], capture_output=True, text=True,
                          timeout=timeout, env=e, cwd=ROOT)


def _spec(tmp_path, course, *extra):
    import argparse

    p = argparse.ArgumentParser()
    register(p.add_subparsers())
    args = p.parse_args(["run", "--course", str(course), "--sil-camera", "truth", *STEPPED, *extra])
    return build_spec(args, tmp_path / "run")


def at_each_step(ctx, check) -> None:
    """Run check() in every step of the stepped clock, after the link's pump (a clock driver): it
    sees the link as the daemon will at that stepped time, whatever the machine's load."""
    ctx["link"].clock.drivers.append(check)


def running(link, strut) -> bool:
    """Strut `strut`'s latest telemetry (at most 0.2 s old) says RUNNING: a primitive is under way."""
    h = link.health.get(strut)
    return h is not None and h.state == "RUNNING" and h.age_s(link.clock.now()) < 0.2


def _assert_all_stopped(records, struts=(0, 1, 2)):
    stopped = last(records, "stopped")["struts"]
    for s in struts:
        assert stopped[str(s)] is not None, f"strut {s} sent no telemetry after ESTOP"
        assert stopped[str(s)]["state"] == "ESTOP"
        assert stopped[str(s)]["motor_cmd"] == [0, 0]


def test_short_course_reaches_the_goal_with_the_rendered_camera(strut_sil, tmp_path):
    course = write_course(tmp_path / "short.json")
    run = tmp_path / "run"
    r = _cli(["--course", str(course), "--log", str(run), "--tendon-speed", "2", "--sil-camera", "render", "--json"])
    assert r.returncode == 0, r.stdout + r.stderr
    end = json.loads(r.stdout.strip().splitlines()[-1])
    assert end["success"] and end["ended_by"] == "goal"
    assert end["truth_distance_to_goal_m"] <= 0.33 + 0.05
    records = read_records(run)
    assert [x["kind"] for x in records].count("primitive") >= 2
    assert all(p["completed"] for p in records if p["kind"] == "primitive")
    assert any(x["kind"] == "pose" and x["used"] and x["compute_s"] > 0 for x in records)  # estimator ran
    # end -> EXECUTE is split into its parts (daemon.loop), which add up to it
    timed = [x for x in records if x["kind"] == "execute" and x["latency_s"] is not None]
    assert timed
    for x in timed:
        parts = x["latency_parts"]
        assert sum(parts[k] for k in ("settle_s", "pose_s", "plan_s", "load_s", "other_s")) == \
            pytest.approx(x["latency_s"], abs=1e-4)
        assert parts["frame_wait_s"] >= 0.0  # never a frame captured before the robot was at rest
    _assert_all_stopped(records)
    assert (run / "trajectory.png").stat().st_size > 10_000
    rep = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "report", str(run)], capture_output=True,
                         text=True, timeout=60)
    assert rep.returncode == 0 and "SUCCESS" in rep.stdout and "positional error" in rep.stdout


def test_a_strut_killed_mid_primitive_ends_the_run_and_the_others_stop(strut_sil, tmp_path):
    spec = _spec(tmp_path, write_course(tmp_path / "c.json", goal=(1.8, 0.6)), "--seed=1")
    spec.plot = False

    def kill_later(ctx):
        killed = []

        def check():
            # inside the second primitive (about 5 s at real motor speed), past its first step
            if not killed and mid_primitive(ctx["link"], ctx["navigator"], 1, 1):
                ctx["robot"].struts.kill(1)
                killed.append(ctx["link"].clock.now())
        at_each_step(ctx, check)

    spec.on_started = kill_later
    t0 = time.monotonic()
    end = run_session(spec)
    assert time.monotonic() - t0 < 60
    assert not end["success"] and end["ended_by"] == "strut"
    # it never came back: the recovery waited for it (link.recovery) and gave up, naming it
    assert "strut 1" in end["reason"] and "not back within" in end["reason"]
    records = read_records(spec.run_dir)
    steps = [r for r in records if r["kind"] == "recovery"]
    disarm = next(r for r in steps if r["step"] == "disarm")
    assert disarm["unacknowledged"] == [1]  # the others were stopped at once, not at the end
    assert steps[-1]["step"] == "gave_up" and steps[-1]["silent"] == [1]
    assert last(records, "estop")["unacknowledged"] == [1]
    _assert_all_stopped(records, struts=(0, 2))
    assert last(records, "stopped")["struts"]["1"] is None
    assert records[-1]["kind"] == "end"


def test_ctrl_c_stops_the_motors_and_leaves_a_complete_log(strut_sil, tmp_path):
    run = tmp_path / "run"
    course = write_course(tmp_path / "c.json", goal=(1.8, 0.6))
    p = subprocess.Popen([sys.executable, "-m", "tensegrity_base.cli", "run", "--course", str(course), "--log",
                          str(run), "--sil-camera", "truth"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    deadline = time.monotonic() + 90  # a bound for a loaded machine (the real clock on purpose)
    while time.monotonic() < deadline:
        log = run / "log.jsonl"
        if log.is_file() and '"kind":"execute"' in log.read_text():
            break
        time.sleep(0.1)
    else:
        p.kill()
        pytest.fail("the run never started a primitive")
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130, out + err  # 128 + SIGINT, distinct from a failed run's 1
    records = read_records(run)
    assert records[-1]["kind"] == "end" and records[-1]["reason"] == "interrupted (Ctrl-C)"
    assert last(records, "estop")["unacknowledged"] == []
    _assert_all_stopped(records)
    assert json.loads((run / "summary.json").read_text())["reason"] == "interrupted (Ctrl-C)"
    assert (run / "trajectory.png").is_file()
    assert "Traceback" not in err


def test_firmware_from_another_message_table_is_refused_by_name(strut_sil, tmp_path):
    table = json.loads((ROOT / "protocol" / "messages.json").read_text())
    table["nack_codes"].append({"name": "TEST_ONLY", "code": 99})  # any non-doc edit changes the hash
    other = tmp_path / "messages.json"
    other.write_text(json.dumps(table))
    run = tmp_path / "run"
    r = _cli(["--course", str(write_course(tmp_path / "c.json")), "--log", str(run), "--sil-camera", "truth", *STEPPED],
             env={"TG_MESSAGES_JSON": str(other)}, timeout=60)
    assert r.returncode == 1
    end = last(read_records(run), "end")
    assert end["ended_by"] == "link"
    assert "strut 0" in end["reason"] and "refused" in end["reason"]
    assert "messages.json" in end["reason"] or "table" in end["reason"]


def test_a_strut_with_another_key_is_refused_by_name(strut_sil, tmp_path):
    from tensegrity_base.link.keys import write_key

    spec = _spec(tmp_path, write_course(tmp_path / "c.json"))
    spec.plot = False
    write_key(tmp_path / "other.key")
    spec.sil.args_for = {2: ["--key-file", str(tmp_path / "other.key")]}
    end = run_session(spec)
    assert not end["success"] and end["ended_by"] == "link"
    assert "strut 2" in end["reason"] and "key" in end["reason"]


def test_an_unreachable_goal_ends_the_run_with_that_reason(strut_sil, tmp_path):
    walls = [{"type": "box", "center": c, "size": s, "yaw": 0.0} for c, s in
             (([1.5, 0.95], [0.6, 0.1]), ([1.5, 0.25], [0.6, 0.1]), ([1.25, 0.6], [0.1, 0.8]),
              ([1.75, 0.6], [0.1, 0.8]))]
    course = write_course(tmp_path / "walled.json", obstacles=walls, goal=(1.5, 0.6))
    r = _cli(["--course", str(course), "--log", str(tmp_path / "run"), "--sil-camera", "truth", *STEPPED, "--json"], timeout=90)
    assert r.returncode == 1
    end = json.loads(r.stdout.strip().splitlines()[-1])
    assert end["ended_by"] == "planning" and "goal_unreachable" in end["reason"]
    assert end["primitives"] == 0
    assert last(read_records(tmp_path / "run"), "estop")["unacknowledged"] == []


def test_twenty_percent_loss_each_way_still_reaches_the_goal_with_heartbeats_kept(strut_sil, tmp_path):
    course = write_course(tmp_path / "short.json")
    run = tmp_path / "run"
    r = _cli(["--course", str(course), "--log", str(run), "--tendon-speed", "2", "--sil-camera", "truth", *STEPPED,
              "--loss", "0.2", "--seed", "5", "--json"])
    assert r.returncode == 0, r.stdout + r.stderr
    records = read_records(run)
    health = last(records, "health")
    assert health["dropped"]["heartbeat_tx"] > 50 and health["dropped"]["tx"] > 5 and health["dropped"]["rx"] > 20
    for s in ("0", "1", "2"):
        h = health["struts"][s]
        assert 0.1 < h["loss_rate"] < 0.3  # the struts' frames really were lost at about 20 %
        assert h["motor_on_frames"] > 0
        assert h["motor_without_heartbeat"] == 0


def mid_primitive(link, nav, strut, after_exec_id=0) -> bool:
    """A primitive loaded after `after_exec_id` is in its step 1 on `strut` (every primitive has 3
    or 4 steps, so step 1 is never the last one, which a stale frame of the previous would show)."""
    h = link.health.get(strut)
    return (nav.exec_id > after_exec_id and running(link, strut) and h.telemetry is not None
            and h.telemetry["step"] == 1)


def _restart_when_running(ctx, strut, times, done):
    """Restart `strut` `times` times, each in the middle of a primitive started after the last one."""
    link, nav, robot = ctx["link"], ctx["navigator"], ctx["robot"]
    last_exec = [1]  # not during the first primitive: the loop has a completed one behind it

    def check():
        if len(done) < times and mid_primitive(link, nav, strut, last_exec[0]):
            last_exec[0] = nav.exec_id
            robot.restart_strut(strut)
            done.append(link.clock.now())
    at_each_step(ctx, check)


def test_a_strut_rebooted_mid_primitive_is_recovered_and_the_run_reaches_the_goal(strut_sil, tmp_path):
    spec = _spec(tmp_path, write_course(tmp_path / "c.json", goal=(1.6, 0.6)), "--seed=3", "--tendon-speed=2")
    spec.plot = False
    restarts: list[float] = []
    spec.on_started = lambda ctx: _restart_when_running(ctx, 1, 1, restarts)
    t0 = time.monotonic()
    end = run_session(spec)
    assert time.monotonic() - t0 < 120
    assert len(restarts) == 1, "the test never saw strut 1 running a primitive"
    assert end["success"] and end["ended_by"] == "goal", end
    records = read_records(spec.run_dir)
    reboot = last(records, "strut_reboot")
    assert reboot["strut"] == 1 and reboot["boot_id"] > reboot["old_boot_id"]
    # the primitive in flight was aborted, not completed
    aborted = [r for r in records if r["kind"] == "primitive" and not r["completed"]]
    assert len(aborted) == 1 and aborted[0]["status"] in ("reboot", "lost")  # lost: a restart slower than 1 s
    steps = [r for r in records if r["kind"] == "recovery"]
    assert [r["step"] for r in steps] == ["start", "disarm", "back", "config", "arm", "done"]
    assert next(r for r in steps if r["step"] == "back")["rebooted"] == [1]
    assert next(r for r in steps if r["step"] == "config")["struts"] == [1]
    assert any(r["kind"] == "calibration_pushed" and r.get("struts") == [1] for r in records)
    # after the recovery: a fresh pose, a new plan and more completed primitives
    i_done = next(i for i, r in enumerate(records) if r["kind"] == "recovery" and r["step"] == "done")
    after = records[i_done:]
    assert any(r["kind"] == "plan" and r["success"] for r in after)
    assert any(r["kind"] == "primitive" and r["completed"] for r in after)
    assert last(records, "estop")["unacknowledged"] == []
    _assert_all_stopped(records)


def test_a_strut_that_keeps_rebooting_ends_the_run_with_that_reason(strut_sil, tmp_path):
    spec = _spec(tmp_path, write_course(tmp_path / "c.json", goal=(1.8, 0.6)), "--seed=4", "--tendon-speed=2",
                 "--max-reboots=1")  # the second reboot is one too many
    spec.plot = False
    restarts: list[float] = []
    spec.on_started = lambda ctx: _restart_when_running(ctx, 1, 2, restarts)
    end = run_session(spec)
    assert len(restarts) == 2
    assert not end["success"] and end["ended_by"] == "strut"
    assert "strut 1 rebooted 2 times" in end["reason"] and "limit 1" in end["reason"]
    records = read_records(spec.run_dir)
    steps = [r["step"] for r in records if r["kind"] == "recovery"]
    assert steps.count("done") == 1 and steps[-1] == "gave_up"
    assert last(records, "estop")["unacknowledged"] == []
    _assert_all_stopped(records)


def test_a_jammed_winch_raises_motor_stall_and_the_run_ends_with_the_motors_stopped(strut_sil, tmp_path):
    # every strut's motor 0 jams 1.5 s of strut time after start, in the first primitive (strut-sil
    # --plant-jam): winding one in then stalls it; on the stepped clock, as the twin's jam test
    # (tests/python/sim/test_twin.py) is on the physics'
    spec = _spec(tmp_path, write_course(tmp_path / "c.json", goal=(1.8, 0.6)), "--strut-arg=--plant-jam=0@1.5")
    spec.plot = False
    end = run_session(spec)
    assert not end["success"] and end["ended_by"] == "strut" and "MOTOR_STALL" in end["reason"], end
    records = read_records(spec.run_dir)
    assert any(r["kind"] == "strut_fault" and r["message"]["fault_flags"] for r in records)
    assert [r for r in records if r["kind"] == "execute"], "the fault came before any primitive"
    assert records[-1]["kind"] == "end"
    stopped = last(records, "stopped")["struts"]
    assert all(st is not None and st["motor_cmd"] == [0, 0] for st in stopped.values()), stopped


#: log fields that hold wall-clock seconds or OS-chosen ports (as tests/python/sim/test_twin.py)
WALL_FIELDS = {"wall_time", "addr", "startup_s", "compute_s", "sim_s", "time_s", "wall_s", "latency_parts"}


def _comparable(v):
    if isinstance(v, dict):
        return {k: _comparable(x) for k, x in v.items() if k not in WALL_FIELDS}
    if isinstance(v, list):
        return [_comparable(x) for x in v]
    return v


def test_two_stepped_runs_with_one_seed_give_the_same_log(strut_sil, tmp_path):
    course = write_course(tmp_path / "short.json")
    logs = []
    for name in ("a", "b"):
        run = tmp_path / name
        r = _cli(["--course", str(course), "--log", str(run), "--sil-camera", "truth", *STEPPED, "--seed", "7",
                  "--loss", "0.05", "--no-plot", "--quiet"])
        assert r.returncode == 0, r.stdout + r.stderr
        logs.append(_comparable(read_records(run)))
    a, b = logs
    assert {"telemetry", "plan", "execute", "primitive", "strut_step_reached", "health", "end"} <= {r["kind"] for r in a}
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra == rb, (ra, rb)


def test_the_stepped_clock_with_the_rendered_camera_is_refused_before_anything_starts(tmp_path):
    r = _cli(["--course", str(write_course(tmp_path / "c.json")), "--log", str(tmp_path / "run"), *STEPPED,
              "--sil-camera", "render"], timeout=60)
    assert r.returncode == 2 and "--sil-clock stepped needs --sil-camera truth" in r.stderr
    assert not (tmp_path / "run").exists()
