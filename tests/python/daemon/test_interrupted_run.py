"""Ctrl-C or SIGTERM in the middle of a run (issue 20 item 5): the motors stop, the end record
gives the primitives done, collisions and distance, the primitive in flight has a record marked
aborted, the console summary counts the primitives right, and the exit status is 130 (SIGINT) or
143 (SIGTERM), not a failed run's 1.
"""
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_mid_primitive_leaves_complete_records(strut_sil, tmp_path, sig, status):
    course = tmp_path / "c.json"
    course.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": 2.6, "ymin": 0.0, "ymax": 1.2},
                                  "obstacles": [], "start": [0.3, 0.6, 0.0],
                                  "goal": {"position": [2.4, 0.6], "tolerance": 0.2}}))
    run = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "tensegrity_base.cli", "run", "--course", str(course), "--log",
                          str(run), "--sil-camera", "truth", "--tendon-speed", "2", "--no-plot"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    deadline = time.monotonic() + 60
    log = run / "log.jsonl"
    while time.monotonic() < deadline:  # two primitives done, the third under way
        text = log.read_text() if log.is_file() else ""
        if text.count('"kind":"execute"') >= 2 and text.count('"type":"EXECUTE"') >= 3:  # the struts accepted it
            break
        time.sleep(0.02)
    else:
        p.kill()
        pytest.fail("the run never started its second primitive")
    time.sleep(0.2)
    p.send_signal(sig)
    out, err = p.communicate(timeout=30)
    assert p.returncode == status, out + err
    assert "Traceback" not in err
    records = [json.loads(x) for x in log.read_text().splitlines()]
    end = records[-1]
    assert end["kind"] == "end" and end["signal"] == signal.Signals(sig).name
    prims = [r for r in records if r["kind"] == "primitive"]
    executes = [r for r in records if r["kind"] == "execute"]
    done = [r for r in prims if r["completed"]]
    # every primitive that ran to its end has its record (an "execute" record is written when the
    # struts finish), and the one in flight has one marked aborted
    assert len(done) == len(executes), "a completed primitive has no record"
    assert len(prims) == len(done) + 1
    assert prims[-1]["completed"] is False and prims[-1]["status"] == "aborted", prims[-1]
    assert end["primitives"] == len(done) >= 1
    assert end["collisions"] == 0
    assert end["distance_to_goal_m"] is not None and end["distance_to_goal_m"] > 0.2
    m = re.search(r"(\d+) primitives", out)
    assert m and int(m.group(1)) == len(done), out
    assert "INTERRUPTED" in out
    stopped = next(r for r in reversed(records) if r["kind"] == "stopped")["struts"]
    assert all(v is not None and v["motor_cmd"] == [0, 0] for v in stopped.values()), stopped
