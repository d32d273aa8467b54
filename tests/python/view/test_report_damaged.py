"""`tensegrity-base report` on a damaged run folder: the bad log line and the cut-short run.mcap
are named (file and line, file and byte) and the readable part is still summarised."""
import subprocess
import sys
from pathlib import Path

from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.record import FoxgloveRecorder

ROOT = Path(__file__).resolve().parents[3]


def _run(tmp_path):
    log = RunLog(tmp_path, {"mode": "closed", "robot": "sil"}, observers=[FoxgloveRecorder(tmp_path)])
    for k in range(3000):
        log.write("telemetry", strut=k % 3, state="RUNNING", motor_cmd=[k, 0], fault_flags=0, pad="y" * 100)
    for _ in range(4):
        log.write("primitive", name="ccw", completed=True, error=[0.01, 0.0, 0.02], collided=False)
    log.close(success=True, reason="goal reached", primitives=4, collisions=0)
    return tmp_path


def _report(run_dir):
    return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "report", str(run_dir)],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)


def test_report_names_the_damage_and_summarises_what_is_readable(tmp_path):
    run_dir = _run(tmp_path)
    r = _report(run_dir)
    assert r.returncode == 0 and r.stderr == ""
    assert "3006 messages on 2 topics" in r.stdout  # start + 3000 telemetry + 4 primitives + end
    log = run_dir / "log.jsonl"
    lines = log.read_text().splitlines()
    lines[100] = "{not json"
    log.write_text("\n".join(lines) + "\n")
    mcap = run_dir / "run.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    r = _report(run_dir)
    assert r.returncode == 0, r.stderr
    assert f"{log}: line 101: not JSON" in r.stderr
    assert f"{mcap}: damaged or cut short after byte" in r.stderr
    assert "SUCCESS (goal reached)" in r.stdout and "ccw" in r.stdout  # the rest of the log still counts
    kept = int(r.stdout.split(f"{mcap}: ", 1)[1].split(" messages")[0])
    assert 0 < kept < 3006 and "DAMAGED" in r.stdout
