"""No orphans: a strut-sil whose parent ends in any way (kill -9 included) stops by itself.

The parent here is a separate Python process that starts three struts the way the daemon does
(`tensegrity_base.sil.launcher.StrutSilProcesses`, each in its own session, so a signal to the
parent's process group does not reach them) and then waits. The test ends the parent and checks
that every strut is gone within a few seconds and said why in its log.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: The struts poll their parent at least every 50 ms; 10 s leaves room for a machine kept busy.
GONE_WITHIN_S = 10.0

PARENT = """
import json, signal, sys, time
from pathlib import Path
# Ctrl-C's default action, even when this test runs under a shell that ignores SIGINT (a background
# job of a non-interactive shell, nohup): Python keeps an inherited SIG_IGN for SIGINT.
signal.signal(signal.SIGINT, signal.default_int_handler)
from tensegrity_base.sil.launcher import StrutSilProcesses
work = Path(sys.argv[2])
procs = StrutSilProcesses(Path(sys.argv[1]), work / "robot.key", 9, work, {0: 0, 1: 0, 2: 0})
procs.start()
print(json.dumps([p.pid for p in procs.procs.values()]), flush=True)
time.sleep(600)
"""


def _kill_all(parent: subprocess.Popen, struts: list[int]) -> None:
    """Clean-up after a test, pass or fail: the parent process and any strut still running."""
    if parent.poll() is None:
        parent.kill()
        parent.wait()
    for p in struts:
        if _running(p):
            os.kill(p, signal.SIGKILL)


def _left_after(pids: list[int], seconds: float) -> list[int]:
    """The pids still running once all have ended or `seconds` have passed."""
    deadline = time.monotonic() + seconds
    while any(_running(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [p for p in pids if _running(p)]


def _running(pid: int) -> bool:
    """Whether pid is a live process (a zombie nobody has reaped yet counts as ended)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT], ids=lambda s: s.name)
def test_struts_stop_when_their_parent_ends(strut_sil, tmp_path, how):
    (tmp_path / "robot.key").write_text("ab" * 32 + "\n")
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(strut_sil), str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    struts: list[int] = []
    try:
        struts = json.loads(parent.stdout.readline())
        assert len(struts) == 3 and all(_running(p) for p in struts), "the struts did not start"
        time.sleep(0.3)
        assert all(_running(p) for p in struts), "a strut stopped while its parent was still running"
        parent.send_signal(how)
        parent.wait(timeout=10)
        left = _left_after(struts, GONE_WITHIN_S)
        assert not left, f"strut-sil {left} still running {GONE_WITHIN_S} s after its parent got {how.name}"
        for s in range(3):
            log = (tmp_path / f"strut{s}.log").read_text()
            assert "has ended; stopping" in log and "exit: ticks" in log, log[-400:]
    finally:
        _kill_all(parent, struts)


def _children_named(parent: int, name: str) -> list[int]:
    """Pids of the live processes called `name` whose parent is `parent` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        comm, rest = text[text.index("(") + 1:text.rindex(")")], text[text.rindex(")") + 2:].split()
        if comm == name and int(rest[1]) == parent and rest[0] not in ("Z", "X"):
            out.append(int(stat.parent.name))
    return out


@pytest.mark.slow
def test_the_daemon_killed_by_sigkill_mid_run_leaves_no_strut_sil(strut_sil, tmp_path):
    """`tensegrity-base run --robot sil` has no chance to stop its struts when it is killed -9: they
    must notice by themselves (motors to standby). Its heartbeats come from a thread of its own
    process (link.link); its only Python children are the planner's worker process
    (daemon/planner_worker.py) and multiprocessing's resource tracker, which end when the pipe to
    it closes: nothing of it may be left running either."""
    root = Path(__file__).resolve().parents[3]
    run = tmp_path / "run"
    course = tmp_path / "c.json"
    course.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": 2.0, "ymin": 0.0, "ymax": 1.2},
                                  "obstacles": [], "start": [0.3, 0.6, 0.0],
                                  "goal": {"position": [1.8, 0.6], "tolerance": 0.33}}))
    daemon = subprocess.Popen([sys.executable, "-m", "tensegrity_base.cli", "run", "--course", str(course), "--log",
                               str(run), "--sil-camera", "truth", "--strut-sil", str(strut_sil)], cwd=root,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    struts: list[int] = []
    helpers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        log = run / "log.jsonl"
        while not (log.is_file() and '"kind":"execute"' in log.read_text()):
            assert daemon.poll() is None and time.monotonic() < deadline, "the run never started a primitive"
            time.sleep(0.1)
        struts = _children_named(daemon.pid, "strut-sil")
        assert len(struts) == 3, f"expected the run's three strut-sil processes, found {struts}"
        helpers = _children_named(daemon.pid, "python") + _children_named(daemon.pid, "python3")
        assert 1 <= len(helpers) <= 2, f"expected the planner worker (and a resource tracker), found {helpers}"
        daemon.send_signal(signal.SIGKILL)
        daemon.wait(timeout=10)
        left = _left_after(struts + helpers, GONE_WITHIN_S)
        assert not left, f"{left} still running {GONE_WITHIN_S} s after the daemon was killed -9"
    finally:
        _kill_all(daemon, struts + helpers)
