"""The live view in a real headless browser (Debian's chromium driven by playwright): the page
loads from the base station alone (no CDN), updates at 10 Hz or more, the pose changes as the
robot moves, an injected fault appears, and a real SIL run can be watched."""
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.live_server import LiveServer
from tensegrity_base.view.live_state import LiveState

ROOT = Path(__file__).resolve().parents[3]
COURSE = {"version": 1, "boundary": {"xmin": 0, "xmax": 2, "ymin": 0, "ymax": 1.2},
          "obstacles": [{"type": "box", "center": [1, 0.3], "size": [0.2, 0.2], "yaw": 0.3}],
          "start": [0.3, 0.6, 0], "goal": {"position": [1.1, 0.6], "tolerance": 0.33}}


@pytest.fixture
def live(tmp_path):
    state = LiveState()
    server = LiveServer(state, "127.0.0.1", 0)
    log = RunLog(tmp_path, {"mode": "closed", "robot": "sil"}, observers=[state])
    log.save_json("course.json", COURSE)
    yield log, server
    log.close(success=False, reason="test over")
    server.close()


def _pose(log, x):
    log.write("pose", valid=True, used=True, pose=[x, 0.6, 0.0], face="0,2,5", truth=None)


def test_the_page_loads_locally_updates_at_10_hz_follows_the_pose_and_shows_a_fault(live, browser):
    log, server = live
    page = browser.new_page()
    requests, errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    _pose(log, 0.3)
    for s in range(3):
        log.write("telemetry", strut=s, state="ARMED_IDLE", motor_cmd=[0, 0], fault_flags=0)
    page.goto(server.url)
    page.wait_for_function("document.getElementById('pose').textContent.startsWith('(0.300')", timeout=10000)
    assert page.inner_text("#link") == "live"
    assert page.locator("#struts tbody tr").count() == 3

    n0, t0 = page.evaluate("window.liveUpdates"), time.monotonic()
    page.wait_for_timeout(3000)
    rate = (page.evaluate("window.liveUpdates") - n0) / (time.monotonic() - t0)
    assert rate >= 10.0, f"{rate:.1f} updates/s"  # the server sends 12.5 a second

    _pose(log, 0.55)  # the robot moved
    page.wait_for_function("document.getElementById('pose').textContent.startsWith('(0.550')", timeout=5000)
    assert "0.55" in page.inner_text("#to-goal")  # 1.1 - 0.55

    assert "STEP_TIMEOUT" not in page.inner_text("#faults")
    log.write("strut_fault", strut=2, message={"fault_flags": 128, "cause": 7, "tendon": 1, "value": 0})
    log.write("telemetry", strut=2, state="FAULT", motor_cmd=[0, 0], fault_flags=128)
    page.wait_for_function("document.getElementById('faults').textContent.includes('strut 2: STEP_TIMEOUT')",
                           timeout=5000)
    row = page.inner_text("#strut-2")
    assert "FAULT" in row and "STEP_TIMEOUT" in row
    assert requests and all(u.startswith(server.url) for u in requests), requests  # nothing from elsewhere
    assert errors == []  # the page's script never failed
    page.close()


@pytest.mark.slow
def test_a_sil_run_with_view_can_be_watched_live(strut_sil, browser, tmp_path):
    course = tmp_path / "course.json"
    course.write_text(json.dumps(COURSE))
    proc = subprocess.Popen([sys.executable, "-m", "tensegrity_base.cli", "run", "--robot", "sil", "--course",
                             str(course), "--tendon-speed", "3", "--max-primitives", "5", "--log",
                             str(tmp_path / "run"), "--no-plot", "--strut-sil", str(strut_sil),
                             "--view", "127.0.0.1:0"], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            cwd=ROOT)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")), daemon=True).start()
    try:
        deadline = time.monotonic() + 60
        url = None
        while url is None and time.monotonic() < deadline and proc.poll() is None:
            url = next((x.split("live view: ", 1)[1].strip() for x in list(lines) if x.startswith("live view: ")),
                       None)
            time.sleep(0.1)
        assert url, "".join(lines)
        page = browser.new_page()
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_function("document.getElementById('pose').textContent.startsWith('(')", timeout=60000)
        first = page.inner_text("#pose")
        page.wait_for_function(f"document.getElementById('pose').textContent !== {json.dumps(first)}",
                               timeout=60000)  # the robot rolled
        page.wait_for_function("document.getElementById('camera').naturalWidth > 0", timeout=30000)
        assert page.locator("#struts tbody tr").count() == 3
        assert "ms" in page.inner_text("#strut-0")  # a live link age
        proc.wait(timeout=240)
        # the run's end reaches the page before its server goes, and the page keeps it
        page.wait_for_function("document.getElementById('link').textContent === 'run over'", timeout=10000)
        assert page.inner_text("#status").startswith(("SUCCESS: ", "FAILURE: "))
        assert errors == []
        page.close()
    finally:
        out, _ = proc.communicate(timeout=240)
    assert proc.returncode in (0, 1), "".join(lines)
    assert (tmp_path / "run" / "run.mcap").is_file()
