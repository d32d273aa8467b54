"""Run folders: the JSON-lines log, its reader, the report and the plot."""
import json
import math
import subprocess
import sys

import pytest
from tensegrity_base.daemon.plot import plot_run
from tensegrity_base.daemon.report import format_report, primitive_errors, summarize
from tensegrity_base.daemon.runlog import RunLog, read_log
from tensegrity_base.errors import InputError

COURSE = {"version": 1, "boundary": {"xmin": 0, "xmax": 2, "ymin": 0, "ymax": 1},
          "obstacles": [{"type": "box", "center": [1, 0.5], "size": [0.2, 0.2], "yaw": 0.3},
                        {"type": "circle", "center": [1.5, 0.2], "radius": 0.1}],
          "start": [0.2, 0.5, 0], "goal": {"position": [1.8, 0.5], "tolerance": 0.33}}


def _write_run(d, complete=True):
    log = RunLog(d, {"mode": "closed", "robot": "sil", "course_path": "c.yaml"})
    log.save_json("course.json", COURSE)
    log.write("plan", success=True, reason="none", primitives=["a", "b"], poses=[[0.2, 0.5, 0], [0.4, 0.5, 0]],
              time_s=0.01)
    log.write("pose", used=True, valid=True, pose=[0.2, 0.5, 0.0], truth=[0.2, 0.5, 0.0])
    for err in ([0.03, 0.04, math.radians(10)], [0.0, 0.01, math.radians(-2)]):
        log.write("primitive", name="roll_100_100", completed=True, error=err, collided=False)
    log.write("primitive", name="cw", completed=True, error=[0.0, 0.0, 0.0], collided=False)
    log.write("primitive", name="cw", completed=False, status="lost")
    log.write("execute", name="cw", latency_s=0.05)
    log.write("execute", name="cw", latency_s=0.07)
    log.write("pose", used=True, valid=True, pose=[0.5, 0.5, 0.1], truth=[0.5, 0.51, 0.1])
    if complete:
        log.close(success=True, reason="goal reached", collisions=0, primitives=3, distance_to_goal_m=0.2)
    return d


def test_table_ii_columns_are_mean_and_std_of_error_magnitudes(tmp_path):
    rows = primitive_errors(read_log(_write_run(tmp_path)))
    r = rows["roll_100_100"]
    assert r["n"] == 2
    assert r["pos_mean_m"] == pytest.approx((0.05 + 0.01) / 2)
    assert r["pos_std_m"] == pytest.approx(0.02)
    assert r["ang_mean_deg"] == pytest.approx(6.0)
    assert rows["cw"]["n"] == 1  # the primitive that did not complete is left out
    assert rows["all"]["n"] == 3


def test_summary_reports_outcome_and_latency(tmp_path):
    s = summarize(read_log(_write_run(tmp_path)))
    assert s["success"] and s["complete"] and s["reason"] == "goal reached"
    assert s["primitives_executed"] == 3
    assert s["end_to_execute_s"]["median"] == pytest.approx(0.06)
    text = format_report(tmp_path)
    assert "SUCCESS" in text and "roll_100_100" in text and "positional error" in text


def test_a_killed_run_reads_as_incomplete(tmp_path):
    _write_run(tmp_path, complete=False)
    with (tmp_path / "log.jsonl").open("a") as f:
        f.write('{"t": 1.0, "kind": "po')  # cut off mid-line by a power loss
    s = summarize(read_log(tmp_path))
    assert not s["complete"] and not s["success"]
    assert "killed" in s["reason"]


def test_reader_refuses_unknown_version_naming_file_and_field(tmp_path):
    (tmp_path / "log.jsonl").write_text(json.dumps({"t": 0, "kind": "start", "version": 99}) + "\n")
    with pytest.raises(InputError, match=r"log\.jsonl.*'version' is 99"):
        read_log(tmp_path)
    with pytest.raises(InputError, match="no run log"):
        read_log(tmp_path / "nothing")


def test_plot_is_written(tmp_path):
    out = plot_run(_write_run(tmp_path))
    assert out.is_file() and out.stat().st_size > 10_000
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_report_command_prints_summary_and_refuses_a_non_run(tmp_path):
    _write_run(tmp_path)
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "report", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "goal reached" in r.stdout
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "report", str(tmp_path / "x")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no run log" in r.stderr and "Traceback" not in r.stderr


def test_end_is_the_last_record_even_while_other_threads_still_write(tmp_path):
    # The link's receive thread logs telemetry until the link is closed, which is after the log's
    # end record; the SIL kill test once found a telemetry record after "end" before close() wrote
    # "end" and closed the file under one lock.
    import threading

    for attempt in range(20):
        log = RunLog(tmp_path / f"run{attempt}", {"mode": "closed"})
        stop = threading.Event()

        def chatter(log=log, stop=stop):
            while not stop.is_set():
                log.write("telemetry", strut=1)

        writers = [threading.Thread(target=chatter) for _ in range(2)]
        for w in writers:
            w.start()
        log.write("primitive", name="roll_100_100")
        log.close(success=True, reason="goal")
        stop.set()
        for w in writers:
            w.join()
        records = read_log(tmp_path / f"run{attempt}")
        assert records[-1]["kind"] == "end", records[-3:]
        assert [r["kind"] for r in records].count("end") == 1
