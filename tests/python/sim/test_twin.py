"""The physics twin end to end (`tensegrity-sim twin`): three real strut-sil processes on the torch
physics, the daemon of `tensegrity-base run` over real UDP.

- On a short flat course with no obstacles (ci_flat.yaml: one forward roll reaches the goal; chained
  rolls are not reliable on the physics yet, twin/README.md) the closed loop, seeing the
  robot through rendered frames of the simulated end caps and the pose estimator, reaches the goal: the command says success, writes log.jsonl, summary.json (run's keys + real_time_factor) and
  trajectory.png, the robot's TRUE position (from the physics) is within the goal's tolerance, and
  all motors are stopped at the end.
- A winch jammed in the plant makes a strut report MOTOR_STALL, which ends the run; the struts are in
  ESTOP with their motors at 0.
- Bad input stops with exit 2 and names the option.

- Two runs with the same seed give the same log.jsonl apart from wall-clock fields: the plant owns
  the clock, and the daemon and the struts step with it.

The plant owns the clock (the daemon and the struts step with it), so a loaded machine only makes a
run take longer in wall seconds; `--realtime` keeps it from running ahead of the wall clock.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.torch]

REPO = Path(__file__).resolve().parents[3]
COURSE = REPO / "sim" / "tensegrity_sim" / "twin" / "courses" / "ci_flat.yaml"
EXE = Path(os.environ.get("TG_STRUT_SIL") or REPO / "build" / "host" / "firmware" / "strut-sil")
needs_strut_sil = pytest.mark.skipif(not EXE.exists(), reason=f"strut-sil is not built ({EXE}); build it with "
                                     "`cmake --build build/host -j2 --target strut-sil`")
RUN_KEYS = {"version", "success", "reason", "ended_by", "primitives", "collisions", "distance_to_goal_m"}


def twin(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tensegrity_sim.cli", "twin", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=REPO)


def records(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "log.jsonl").read_text().splitlines() if line.strip()]


def assert_all_stopped(recs: list[dict]) -> None:
    stopped = [r for r in recs if r["kind"] == "stopped"]
    assert stopped, "no 'stopped' record: the session did not confirm the motors stopped"
    for s, st in stopped[-1]["struts"].items():
        assert st is not None, f"strut {s} sent no telemetry after ESTOP"
        assert st["motor_cmd"] == [0, 0], (s, st)


@needs_strut_sil
def test_the_twin_reaches_the_goal_of_a_short_flat_course(tmp_path):
    run_dir = tmp_path / "run"
    p = twin("--course", str(COURSE), "--log", str(run_dir), "--seed", "3", "--max-primitives", "8")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "twin success: goal reached" in p.stdout
    summary = json.loads((run_dir / "summary.json").read_text())
    assert RUN_KEYS <= set(summary), summary
    assert summary["real_time_factor"] > 0.0
    assert (run_dir / "trajectory.png").stat().st_size > 1000
    # the goal is reached in the physics, not only in the camera's reading
    assert summary["truth_distance_to_goal_m"] <= 0.33 + 0.02
    recs = records(run_dir)
    prims = [r for r in recs if r["kind"] == "primitive" and r.get("completed")]
    assert 1 <= len(prims) == summary["primitives"]
    # the robot moved by the physics: each primitive's true start and end differ
    for r in prims:
        (x0, y0, _), (x1, y1, _) = r["truth_before"], r["truth_after"]
        assert abs(x1 - x0) + abs(y1 - y0) > 0.02, r
    twin_rec = [r for r in recs if r["kind"] == "twin"][0]
    assert twin_rec["robot_file"] == "open_source_platform" and twin_rec["camera"] == "render"
    assert twin_rec["torch_in_daemon"] is False  # the physics is in the plant process only
    # the poses the loop used were measured by the estimator on rendered frames, close to the physics
    used = [r for r in recs if r["kind"] == "pose" and r["used"]]
    assert used and all(abs(r["pose"][0] - r["truth"][0]) + abs(r["pose"][1] - r["truth"][1]) < 0.05 for r in used)
    assert_all_stopped(recs)


@needs_strut_sil
def test_a_jammed_winch_raises_motor_stall_and_the_run_ends_with_the_motors_stopped(tmp_path):
    run_dir = tmp_path / "jam"
    p = twin("--course", str(COURSE), "--log", str(run_dir), "--jam-tendon", "0", "--camera", "truth", "--no-plot")
    assert p.returncode == 1, p.stdout + p.stderr
    assert "twin failure" in p.stdout and "MOTOR_STALL" in p.stdout
    recs = records(run_dir)
    faults = [r for r in recs if r["kind"] == "strut_fault"]
    assert any(r["message"]["tendon"] == 0 for r in faults), faults
    end = recs[-1]
    assert end["kind"] == "end" and end["ended_by"] == "strut" and "MOTOR_STALL" in end["reason"]
    assert_all_stopped(recs)


#: log fields that hold wall-clock seconds or OS-chosen ports, which may differ between two runs
WALL_FIELDS = {"wall_time", "addr", "startup_s", "compute_s", "sim_s", "time_s", "wall_s", "latency_parts"}


def comparable(recs: list[dict]) -> list[dict]:
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items() if k not in WALL_FIELDS}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v
    return [clean(r) for r in recs]


@needs_strut_sil
def test_two_runs_with_the_same_seed_give_the_same_log(tmp_path):
    logs = []
    for run in ("a", "b"):
        p = twin("--course", str(COURSE), "--log", str(tmp_path / run), "--seed", "5", "--max-primitives", "3",
                 "--no-plot")
        assert "twin success" in p.stdout, p.stdout + p.stderr
        logs.append(comparable(records(tmp_path / run)))
    a, b = logs
    kinds = {r["kind"] for r in a}
    assert {"telemetry", "pose", "plan", "execute", "primitive", "strut_step_reached", "end"} <= kinds, kinds
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra == rb, (ra, rb)


def test_bad_input_names_the_option(tmp_path):
    p = twin("--course", str(tmp_path / "missing.yaml"), "--log", str(tmp_path / "r"), timeout=120)
    assert p.returncode == 2
    assert "--course" in p.stderr and "missing.yaml" in p.stderr
    p = twin("--course", str(COURSE), "--log", str(tmp_path / "r"), "--jam-tendon", "7", timeout=120)
    assert p.returncode == 2 and "--jam-tendon 7" in p.stderr
    p = twin("--course", str(COURSE), "--log", str(tmp_path / "r"), "--terrain", "incline:8", timeout=120)
    assert p.returncode == 2 and "--terrain incline:8" in p.stderr
    p = twin("--course", str(COURSE), "--log", str(tmp_path / "r"), "--truth-noise", "3", timeout=120)
    assert p.returncode == 2 and "--truth-noise '3'" in p.stderr
    # an error found in the plant process (the terrain's numbers) reaches the command line the same way
    p = twin("--course", str(COURSE), "--log", str(tmp_path / "r"), "--terrain", "step:abc", "--camera", "truth",
             timeout=120)
    assert p.returncode == 2 and "step:abc" in p.stderr, p.stdout + p.stderr


@needs_strut_sil
def test_a_start_drop_lets_the_robot_fall_and_land(tmp_path):
    """The plant alone (no daemon): raised 0.37 m at the start, the robot is first seen high and lands
    on the floor within 2 s of simulated time."""
    import secrets
    import time

    from tensegrity_sim.twin.plant_process import PlantSettings, start_plant, stop_plant

    key = tmp_path / "robot.key"
    key.write_text(secrets.token_bytes(32).hex() + "\n")
    settings = PlantSettings(robot="open_source_platform", start=(0.3, 0.8, 0.0), start_face="0,2,5",
                             strut_sil=str(EXE), key_file=str(key), base_port=9, workdir=str(tmp_path / "w"),
                             start_drop_m=0.37, lockstep=False, realtime=True)
    # Paced to the wall clock: free-running, the plant (fused step) was 0.26 s into the fall before this
    # process first looked. Falling freely from 0.37 m above rest, the lowest cap is at
    # cap radius + 0.37 - g t^2 / 2 at simulated time t, until it lands after about 0.27 s.
    proc, shared = start_plant(settings)
    try:
        while shared.snapshot()["seq"] == 0:
            time.sleep(0.002)
        first = shared.snapshot()
        t = first["sim_t"]
        assert t < 0.2, f"first seen {t:.3f} s into the fall (a very loaded machine?)"
        expected = 0.0175 + 0.37 - 9.81 * t * t / 2
        assert abs(first["caps_m"][:, 2].min() - expected) < 0.03, (t, first["caps_m"])
        while shared.snapshot()["sim_t"] < 2.0:
            time.sleep(0.05)
        landed = shared.snapshot()
        assert landed["caps_m"][:, 2].min() < 0.03, landed["caps_m"]
        assert abs(landed["pose"][0] - 0.3) < 0.2 and abs(landed["pose"][1] - 0.8) < 0.2
    finally:
        stop_plant(proc, shared)
