"""Console progress lines (one per primitive, silenced by --quiet) and the trajectory legend."""
import argparse
import io

from tensegrity_base.daemon.plot import plan_label
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.progress import ConsoleProgress
from tensegrity_base.view.wiring import RunViews

COURSE = {"version": 1, "boundary": {"xmin": 0, "xmax": 2, "ymin": 0, "ymax": 1}, "obstacles": [],
          "start": [0.2, 0.5, 0], "goal": {"position": [1.2, 0.5], "tolerance": 0.33}}


def test_one_line_per_primitive_with_pose_distance_plan_time_and_faults(tmp_path):
    out = io.StringIO()
    log = RunLog(tmp_path, {"mode": "closed"}, observers=[ConsoleProgress(out)])
    log.save_json("course.json", COURSE)
    log.write("plan", success=True, time_s=0.0123, poses=[], primitives=["roll_100_100"])
    log.write("strut_fault", strut=1, message={"cause": 7, "fault_flags": 128})
    log.write("primitive", name="roll_100_100", completed=True, pose_after=[0.4, 0.5, 0.0])
    log.write("plan", success=True, time_s=0.002, poses=[], primitives=["cw"])
    log.write("primitive", name="cw", completed=False, status="timeout", detail="strut 2 silent")
    log.close(success=False, reason="strut 2 lost")
    lines = out.getvalue().splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("[  1] roll_100_100") and "pose (0.400, 0.500,    0.0 deg)" in lines[0]
    assert "to goal 0.80 m" in lines[0] and "plan 12 ms" in lines[0] and "faults strut 1 STEP_TIMEOUT" in lines[0]
    assert lines[1].startswith("[  2] cw") and "NOT COMPLETED (timeout: strut 2 silent)" in lines[1]
    assert "faults -" in lines[1]  # faults are shown once, on the line after they came
    assert lines[2] == "[end] FAILURE: strut 2 lost"


def _args(**kw):
    base = dict(view=None, foxglove=None, quiet=False, no_mcap=False, frame_hz=2.0)
    return argparse.Namespace(**{**base, **kw})


def test_quiet_leaves_the_progress_lines_out_and_no_mcap_turns_the_recording_off():
    spec = argparse.Namespace(observers=[], mcap=True, frame_hz=0.0, foxglove_ws=None)
    RunViews.from_args(_args(), spec)
    assert [type(o).__name__ for o in spec.observers] == ["ConsoleProgress"] and spec.mcap
    spec = argparse.Namespace(observers=[], mcap=True, frame_hz=0.0, foxglove_ws=None)
    RunViews.from_args(_args(quiet=True, no_mcap=True), spec)
    assert spec.observers == [] and spec.mcap is False


def test_the_open_loop_plan_is_not_called_each_re_plan():
    assert plan_label("open", 1) == "planned"
    assert plan_label("closed", 12) == "planned (each re-plan)"


def test_a_busy_or_malformed_view_address_exits_2_before_the_robot_starts(tmp_path):
    import socket
    import subprocess
    import sys

    def run(*extra):
        return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "run", "--robot", "sil",
                               "--log", str(tmp_path / "run"), *extra], capture_output=True, text=True, timeout=60)

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        r = run("--view", f"127.0.0.1:{busy.getsockname()[1]}")
    assert r.returncode == 2 and "--view 127.0.0.1:" in r.stderr and "cannot serve there" in r.stderr
    r = run("--view", "localhost:http")
    assert r.returncode == 2 and "expected HOST:PORT" in r.stderr
    r = run("--frame-hz", "0")
    assert r.returncode == 2 and "--frame-hz 0" in r.stderr
    assert not (tmp_path / "run" / "sil").exists()  # no strut was started


def test_the_command_line_loads_no_viewer_module_until_a_command_needs_it():
    import subprocess
    import sys

    code = ("import sys, tensegrity_base.cli as c; c.build_parser(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('foxglove', 'mcap', 'playwright') "
            "or m.startswith('tensegrity_base.view')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
