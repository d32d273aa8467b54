"""End-to-end SIL runs against real strut-sil processes (bounded: each well under a minute).

What a lab would notice: a short course is reached; a strut that dies mid-primitive ends the run
safely and the other struts stop; Ctrl-C stops the motors and leaves a complete log; firmware built
from another message table (or holding another key) is refused by name; an unreachable goal ends
the run with that reason; 20 % datagram loss each way still reaches the goal and no motor runs
without heartbeats.
"""
import json
import os
import signal
import subprocess
import sys
import threading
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


def _cli(args, env=None, timeout=120):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "run", *args], capture_output=True, text=True,
                          timeout=timeout, env=e, cwd=ROOT)


def _spec(tmp_path, course, *extra):
    import argparse

    p = argparse.ArgumentParser()
    register(p.add_subparsers())
    args = p.parse_args(["run", "--course", str(course), "--sil-camera", "truth", *extra])
    return build_spec(args, tmp_path / "run")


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
    _assert_all_stopped(records)
    assert (run / "trajectory.png").stat().st_size > 10_000
    rep = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "report", str(run)], capture_output=True,
                         text=True, timeout=60)
    assert rep.returncode == 0 and "SUCCESS" in rep.stdout and "positional error" in rep.stdout


def test_a_strut_killed_mid_primitive_ends_the_run_and_the_others_stop(strut_sil, tmp_path):
    spec = _spec(tmp_path, write_course(tmp_path / "c.json", goal=(1.8, 0.6)), "--seed=1")
    spec.plot = False

    def kill_later(ctx):
        def go():
            deadline = time.monotonic() + 20
            while ctx["navigator"].executed < 1 and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(1.0)  # well inside the second primitive (about 5 s at real motor speed)
            ctx["robot"].struts.kill(1)
        threading.Thread(target=go, daemon=True).start()

    spec.on_started = kill_later
    t0 = time.monotonic()
    end = run_session(spec)
    assert time.monotonic() - t0 < 40
    assert not end["success"] and end["ended_by"] == "strut"
    assert "strut 1" in end["reason"]
    records = read_records(spec.run_dir)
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
    deadline = time.monotonic() + 30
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
    assert p.returncode == 1, out + err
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
    r = _cli(["--course", str(write_course(tmp_path / "c.json")), "--log", str(run), "--sil-camera", "truth"],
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
    r = _cli(["--course", str(course), "--log", str(tmp_path / "run"), "--sil-camera", "truth", "--json"], timeout=90)
    assert r.returncode == 1
    end = json.loads(r.stdout.strip().splitlines()[-1])
    assert end["ended_by"] == "planning" and "goal_unreachable" in end["reason"]
    assert end["primitives"] == 0
    assert last(read_records(tmp_path / "run"), "estop")["unacknowledged"] == []


def test_twenty_percent_loss_each_way_still_reaches_the_goal_with_heartbeats_kept(strut_sil, tmp_path):
    course = write_course(tmp_path / "short.json")
    run = tmp_path / "run"
    r = _cli(["--course", str(course), "--log", str(run), "--tendon-speed", "2", "--sil-camera", "truth",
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
