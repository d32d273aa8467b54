#!/usr/bin/env python3
"""The heartbeat margin under load: the longest gap between two heartbeats, as the base station sent
them and as each strut saw them, while the daemon's process plans.

Starts three strut-sil processes (real clock) and the base station's own link (StrutLink: its
heartbeats come from a timer thread of this process), arms the struts, then for --seconds keeps the
main thread planning (the default course from its start, the packaged published library, one
search after another: what the daemon's thread does between primitives), with --busy CPU-bound
loops beside it (separate processes, killed at the end). Prints the worst gaps:
  base  the longest time between two heartbeat sends of the link (this process's own stalls);
  strut each strut's heartbeat_max_gap_ms (its HEALTH counter: the gap at the receiving end,
        scheduling of the strut-sil process included), against the 200 ms brake.

usage: heartbeat_gap_bench.py [--seconds S] [--busy N] [--no-plan | --in-process] [--switch-interval-ms MS]
                              [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import secrets
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tensegrity_base.course import load_course
from tensegrity_base.link.keys import next_boot_id
from tensegrity_base.link.link import StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration
from tensegrity_base.sil.launcher import StrutSilProcesses, find_strut_sil

REPO = Path(__file__).resolve().parents[2]
BRAKE_MS = 200


def busy_loops(n: int) -> list[subprocess.Popen]:
    return [subprocess.Popen(["bash", "-c", "while :; do :; done"]) for _ in range(n)]


def make_default_planner(worker: bool) -> tuple[object, object]:
    """The default course and a planner of it with the packaged published library (worker: its
    searches in the daemon's planner worker process, daemon/planner_worker.py). Built before the
    struts are armed, as the daemon does."""
    from tensegrity_base.commands.run import DEFAULT_COURSE, default_library
    from tensegrity_base.daemon.session import make_planner
    from tensegrity_base.planner.library import load_library

    course = load_course(DEFAULT_COURSE)
    return course, make_planner(load_library(default_library()), course, worker=worker)


def plan_until(deadline: float, course: object, planner: object) -> int:
    """Plan the course from its start, search after search, until `deadline`; the count."""
    n = 0
    while time.monotonic() < deadline:
        planner.plan(course.start, 2.0)
        n += 1
    return n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0, help="how long to measure (default 20 s)")
    ap.add_argument("--busy", type=int, default=2, help="CPU-bound loops beside it (default 2)")
    ap.add_argument("--no-plan", action="store_true", help="the main thread sleeps instead of planning")
    ap.add_argument("--in-process", action="store_true",
                    help="search in this process (the design before issue 16) instead of the daemon's planner "
                         "worker process")
    ap.add_argument("--switch-interval-ms", type=float, default=None,
                    help="sys.setswitchinterval for this process (default: Python's 5 ms)")
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    args = ap.parse_args()
    if args.switch_interval_ms is not None:
        sys.setswitchinterval(args.switch_interval_ms / 1000.0)
    key = secrets.token_bytes(32)
    sent: list[float] = []
    loops: list[subprocess.Popen] = []
    with tempfile.TemporaryDirectory() as tmp:
        wd = Path(tmp)
        (wd / "key").write_text(key.hex())
        link = StrutLink(key, next_boot_id())
        deliver = link._deliver

        def noting_deliver(out):
            if any(s.heartbeat for s in out.sends):
                sent.append(time.monotonic())
            deliver(out)
        link._deliver = noting_deliver
        procs = StrutSilProcesses(find_strut_sil(), wd / "key", link.port, wd, {s: 0 for s in range(3)})
        procs.start()
        course, planner = make_default_planner(worker=not args.in_process) if not args.no_plan else (None, None)
        try:
            link.discover(timeout_s=10.0)
            push_calibration(link, load_calibration(default_calibration_path()))
            link.arm()
            loops = busy_loops(args.busy)
            t0 = time.monotonic()
            cpu0 = time.process_time()
            plans = 0
            if args.no_plan:
                time.sleep(args.seconds)
            else:
                plans = plan_until(t0 + args.seconds, course, planner)
            cpu = time.process_time() - cpu0
            time.sleep(1.2)  # a HEALTH frame (1 Hz) after the measurement
            faults = {s: h.fault_flags for s, h in link.health.items()}
            strut_gap = {s: (h.counters or {}).get("heartbeat_max_gap_ms") for s, h in sorted(link.health.items())}
        finally:
            if hasattr(planner, "close"):
                planner.close()
            for p in loops:
                p.kill()
                p.wait()
            link.close()
            procs.stop()
    during = [t for t in sent if t >= t0]
    base_gap_ms = max((b - a for a, b in zip(during[:-1], during[1:], strict=True)), default=0.0) * 1000.0
    out = {"seconds": args.seconds, "busy_loops": args.busy,
           "planning": "none" if args.no_plan else "in process" if args.in_process else "worker process", "plans": plans,
           "daemon_cpu_s": round(cpu, 2), "switch_interval_ms": sys.getswitchinterval() * 1000.0,
           "base_max_gap_ms": round(base_gap_ms, 1), "strut_max_gap_ms": strut_gap,
           "heartbeat_lost": {s: bool(f & 1) for s, f in faults.items()}}
    print(json.dumps(out))
    worst = max([base_gap_ms] + [g or 0 for g in strut_gap.values()])
    print(f"worst heartbeat gap {worst:.0f} ms (brake at {BRAKE_MS} ms): margin {BRAKE_MS - worst:.0f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
