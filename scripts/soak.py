#!/usr/bin/env python3
"""Fault soak of the SIL twin (issue 20 item 10; a script, not a CI test): closed-loop navigation
runs over random courses, back to back until the time budget is spent, on an impaired link, then a
summary of every run's log.

Each run is a full `tensegrity-base run --robot sil` (three strut-sil processes, the plant, the
SIL truth camera) on a fresh random 2.4 m x 1.2 m course with two boxes (redrawn until the robot
can pass), start facing the goal, goal tolerance 0.3 m, with datagram loss at the
base station (`--loss`, each way) and, on the struts' side, jitter (`--jitter-ms`: 0..J ms of
delay, which reorders datagrams) and duplication (`--duplicate`).

Printed (and written to --out as JSON):
  runs, outcomes (ended_by), primitives started / completed / aborted;
  frames lost and recovered: datagrams dropped by the simulated link (base tx, base rx, heartbeats;
  strut side), commands that needed retries and still got through, commands that never did,
  duplicates rejected by the replay guard (rx REPLAY), every strut receive error by code;
  faults (FAULT causes), recoveries, strut_lost events;
  records: every primitive the struts accepted has a record (completed or marked aborted), and each
  run's end record counts the completed ones;
  heartbeats: telemetry frames showing a running motor later than the heartbeat limit after the last
  heartbeat left the base (must be 0), the worst such gap, the struts' longest heartbeat gap;
  step skew: spread of the step-start times (the struts' LOG step_start, base clock) per step.

    python scripts/soak.py --minutes 30 --loss 0.2 --jitter-ms 50 --duplicate 0.05 --out runs/soak.json
"""
from __future__ import annotations

import argparse
import json
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STEP_RE = re.compile(r"step_start exec=(\d+) prim=(\d+) step=(\d+) t_ms=(\d+)")


def make_course(seed: int, folder: Path) -> Path:
    from tensegrity_base.planner.random_courses import disc_can_pass, random_course

    rng = np.random.default_rng(seed)
    while True:  # redrawn until the robot's footprint can pass (planner.random_courses)
        course = random_course(rng, 2.4, 1.2, (0.3, 0.6), (2.1, 0.6), 2, f"soak{seed}")
        if disc_can_pass(course):
            break
    data = course.to_dict()
    data["goal"]["tolerance"] = 0.3  # a reachable target for a 20-primitive budget
    data["start"][2] = 0.0  # facing the goal: a random heading often leaves the planner no first move
    path = folder / f"course{seed}.json"
    path.write_text(json.dumps(data))
    return path


def one_run(seed: int, args: argparse.Namespace, folder: Path) -> dict[str, Any]:
    run_dir = folder / f"run{seed:04d}"
    cmd = [sys.executable, "-m", "tensegrity_base.cli", "run", "--robot", "sil", "--course",
           str(make_course(seed, folder)), "--sil-camera", "truth", "--loss", str(args.loss), "--seed", str(seed),
           "--log", str(run_dir), "--no-plot", "--json", "--max-primitives", str(args.max_primitives),
           "--tendon-speed", str(args.tendon_speed),
           f"--strut-arg=--jitter-ms={args.jitter_ms}", f"--strut-arg=--duplicate={args.duplicate}",
           f"--strut-arg=--seed={seed + 1}", f"--strut-arg=--status-file={run_dir}/status.txt"]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        out, err = proc.communicate(timeout=1800)
    except BaseException:  # Ctrl-C or a hung run: stop the daemon as a user would, so it ESTOPs and closes
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        raise
    r = subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    log = run_dir / "log.jsonl"
    records = [json.loads(x) for x in log.read_text().splitlines() if x.strip()] if log.is_file() else []
    return {"seed": seed, "status": r.returncode, "wall_s": time.monotonic() - t0, "records": records,
            "stderr": r.stderr[-400:], "traceback": "Traceback" in r.stderr}


def _exec_id(message: dict[str, Any]) -> Any:
    """exec_id of a logged EXECUTE command: one message, or one per strut ({strut: message})."""
    if "exec_id" in message:
        return message["exec_id"]
    return next(iter(message.values()))["exec_id"]


def _cause(bit: Any) -> str:
    """A FAULT's cause bit by its fault_bits name."""
    from tensegrity_protocol.table import default_table

    names = {f.value.bit_length() - 1: f.name for f in default_table().FaultBit}
    return names.get(bit, str(bit))


def analyse(run: dict[str, Any]) -> dict[str, Any]:
    recs = run["records"]
    kinds = Counter(r["kind"] for r in recs)
    end = recs[-1] if recs and recs[-1]["kind"] == "end" else {}
    # primitives the struts accepted: distinct exec ids of acknowledged EXECUTEs (a BUSY retry repeats one)
    accepted = len({_exec_id(r["message"]) for r in recs if r["kind"] == "command" and r.get("type") == "EXECUTE"})
    prims = [r for r in recs if r["kind"] == "primitive"]
    done = [p for p in prims if p.get("completed")]
    commands = [r for r in recs if r["kind"] == "command"]
    health = next((r for r in reversed(recs) if r["kind"] == "health"), {})
    struts = health.get("struts", {})
    strut_errors: Counter = Counter()
    for h in struts.values():
        for code, n in ((h.get("strut_counters") or {}).get("rx_errors") or {}).items():
            strut_errors[code] += n
    starts: dict[tuple[int, int], dict[int, int]] = {}
    for r in recs:
        if r["kind"] == "strut_log":
            m = STEP_RE.match(r.get("text", ""))
            if m:
                starts.setdefault((int(m.group(1)), int(m.group(3))), {})[r["strut"]] = int(m.group(4))
    spreads = [max(v.values()) - min(v.values()) for v in starts.values() if len(v) >= 2]
    return {
        "ended_by": end.get("ended_by", "no end record"), "success": bool(end.get("success")),
        "accepted": accepted, "primitives": len(prims), "completed": len(done),
        "aborted": len(prims) - len(done),
        "records_complete": bool(end) and len(prims) >= accepted and end.get("primitives") == len(done),
        "commands": len(commands), "commands_retried": sum(1 for c in commands if c.get("tries", 1) > 1),
        "sends": sum(c.get("tries", 1) for c in commands), "link_timeouts": kinds["link_timeout"],
        "dropped": health.get("dropped", {}),
        "faults": Counter(_cause(r.get("message", {}).get("cause")) for r in recs if r["kind"] == "strut_fault"),
        "recoveries": sum(1 for r in recs if r["kind"] == "recovery" and r.get("step") == "start"),
        "strut_lost": kinds["strut_lost"], "reboots": kinds["strut_reboot"],
        "motor_without_heartbeat": sum(h.get("motor_without_heartbeat", 0) for h in struts.values()),
        "max_motor_heartbeat_gap_s": max([h.get("max_motor_heartbeat_gap_s", 0.0) for h in struts.values()] or [0]),
        "strut_heartbeat_max_gap_ms": max([(h.get("strut_counters") or {}).get("heartbeat_max_gap_ms", 0)
                                           for h in struts.values()] or [0]),
        "strut_rx_errors": strut_errors,
        "strut_retries": sum((h.get("strut_counters") or {}).get("retries", 0) for h in struts.values()),
        "strut_gave_up": sum((h.get("strut_counters") or {}).get("gave_up", 0) for h in struts.values()),
        "step_spreads_ms": spreads, "traceback": run["traceback"], "exit_status": run["status"],
    }


def summary(rows: list[dict[str, Any]], wall_s: float, args: argparse.Namespace) -> dict[str, Any]:
    def total(key: str) -> int:
        return int(sum(r[key] for r in rows))

    spreads = [s for r in rows for s in r["step_spreads_ms"]]
    dropped: Counter = Counter()
    faults: Counter = Counter()
    errors: Counter = Counter()
    for r in rows:
        dropped.update(r["dropped"])
        faults.update(r["faults"])
        errors.update(r["strut_rx_errors"])
    return {
        "settings": {"minutes": args.minutes, "loss": args.loss, "jitter_ms": args.jitter_ms,
                     "duplicate": args.duplicate, "tendon_speed": args.tendon_speed},
        "wall_s": round(wall_s, 1), "runs": len(rows), "ended_by": dict(Counter(r["ended_by"] for r in rows)),
        "successes": sum(r["success"] for r in rows),
        "primitives_accepted": total("accepted"), "primitive_records": total("primitives"),
        "completed": total("completed"), "aborted": total("aborted"),
        "runs_with_incomplete_records": sum(not r["records_complete"] for r in rows),
        "tracebacks": sum(r["traceback"] for r in rows),
        "frames_dropped_by_link": dict(dropped), "commands": total("commands"), "command_sends": total("sends"),
        "commands_recovered_by_retry": total("commands_retried"), "commands_lost": total("link_timeouts"),
        "strut_retries": total("strut_retries"), "strut_commands_lost": total("strut_gave_up"),
        "strut_rx_errors": dict(errors), "faults_by_cause": dict(faults), "recoveries": total("recoveries"),
        "strut_lost_events": total("strut_lost"), "reboots": total("reboots"),
        "motor_without_heartbeat": total("motor_without_heartbeat"),
        "max_motor_heartbeat_gap_s": max([r["max_motor_heartbeat_gap_s"] for r in rows] or [0]),
        "strut_heartbeat_max_gap_ms": max([r["strut_heartbeat_max_gap_ms"] for r in rows] or [0]),
        "step_skew_ms": ({"steps": len(spreads), "median": float(np.median(spreads)), "p95": float(np.percentile(spreads, 95)),
                          "max": int(max(spreads)), "over_20ms": sum(s > 20 for s in spreads)} if spreads else None),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=30.0, help="time budget; the run under way finishes (default 30)")
    p.add_argument("--loss", type=float, default=0.2, help="datagram loss at the base station, each way (default 0.2)")
    p.add_argument("--jitter-ms", type=int, default=50, help="struts' side: 0..J ms extra delay, reorders (default 50)")
    p.add_argument("--duplicate", type=float, default=0.05,
                   help="struts' side: probability a datagram is delivered twice (default 0.05)")
    p.add_argument("--max-primitives", type=int, default=20, help="per run (default 20)")
    p.add_argument("--tendon-speed", type=float, default=3.0, help="strut-sil motor speed factor (default 3)")
    p.add_argument("--seed", type=int, default=0, help="first run's seed; run k uses seed + k (default 0)")
    p.add_argument("--keep", default=None, help="folder for the run folders (default: a temporary one, removed)")
    p.add_argument("--out", default=None, help="write the summary and per-run rows as JSON here")
    args = p.parse_args(argv)
    if not 0 <= args.loss < 1 or not 0 <= args.duplicate <= 1 or args.jitter_ms < 0 or args.minutes <= 0:
        print("soak: --loss and --duplicate are fractions (loss below 1), --jitter-ms >= 0, --minutes > 0",
              file=sys.stderr)
        return 2
    tmp = None if args.keep else tempfile.TemporaryDirectory(prefix="tg-soak-")
    folder = Path(args.keep or tmp.name)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    rows = []
    seed = args.seed
    try:
        while time.monotonic() - t0 < args.minutes * 60.0:
            row = analyse(one_run(seed, args, folder))
            rows.append(row)
            print(f"run {seed}: {row['ended_by']}, {row['completed']}/{row['primitives']} primitives, "
                  f"records {'complete' if row['records_complete'] else 'INCOMPLETE'}, "
                  f"motor without heartbeat {row['motor_without_heartbeat']}", flush=True)
            seed += 1
    except KeyboardInterrupt:
        print("soak: interrupted; summary of the runs so far", file=sys.stderr)
    out = summary(rows, time.monotonic() - t0, args)
    print(json.dumps(out, indent=1))
    if args.out:
        Path(args.out).write_text(json.dumps({"summary": out, "runs": rows}, indent=1, default=dict))
    if tmp is not None:
        tmp.cleanup()
    bad = out["runs_with_incomplete_records"] or out["motor_without_heartbeat"] or out["tracebacks"]
    return 1 if bad or not rows else 0


if __name__ == "__main__":
    sys.exit(main())
