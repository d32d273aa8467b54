#!/usr/bin/env python3
"""Bytes on the wire per second per strut, idle and while running a primitive (strut-sil, loopback).

Starts three strut-sil processes and a minimal base station (sil_base.py), then measures, per strut,
the datagram bytes it sends (strut -> base) and the bytes it receives from the base station
(heartbeats at 50 Hz, commands, ACKs), in three phases: disarmed, armed and idle, and running the
published forward roll (several times back to back). Prints a table; --json writes it as JSON.

usage: sil_link_bench.py [--seconds S] [--rolls N] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import secrets
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sil_base as sb  # noqa: E402 (a sibling script, not an installed package)


def rate(base: sb.SilBase, src: int, t0: float, t1: float) -> float:
    return sum(n for t, n in base.rx_bytes[src] if t0 <= t < t1) / (t1 - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=3.0, help="length of each idle phase (default 3 s)")
    ap.add_argument("--rolls", type=int, default=2, help="forward rolls in the running phase (default 2)")
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    args = ap.parse_args()
    exe = sb.strut_sil_binary()
    key = secrets.token_bytes(32)
    with tempfile.TemporaryDirectory() as tmp:
        wd = Path(tmp)
        (wd / "key").write_text(key.hex())
        base = sb.SilBase(key)
        sent_to: dict[int, list[tuple[float, int]]] = {1: [], 2: [], 3: []}
        orig_out = base._out

        def counting_out(datagrams):
            for dst, wire in datagrams:
                for n in ([1, 2, 3] if dst == sb.ALL_STRUTS else [dst]):
                    sent_to.setdefault(n, []).append((time.monotonic(), len(wire)))
            orig_out(datagrams)

        base._out = counting_out
        procs = sb.launch_struts(exe, wd / "key", base.port, wd)
        try:
            base.wait_for(lambda: {e.src for e in base.of("HELLO")} == {1, 2, 3}, 10, "HELLO from three struts")
            base.pump(1.0)
            phases = {}
            t0 = time.monotonic()
            base.pump(args.seconds)
            phases["disarmed"] = (t0, time.monotonic())
            for s in range(3):
                base.command(s + 1, "CONFIG", {"op": 0, "entries": sb.calibration_entries(s)})
                base.command(s + 1, "LOAD_PRIMITIVE", {"primitive_id": 0, "flags": 0, "steps": sb.roll_steps(s)})
            base.command(15, "ARM", {})
            base.pump(0.5)
            t0 = time.monotonic()
            base.pump(args.seconds)
            phases["armed_idle"] = (t0, time.monotonic())
            t0 = time.monotonic()
            for r in range(args.rolls):
                exec_id = r + 1
                base.command(15, "EXECUTE", {"primitive_id": 0, "exec_id": exec_id, "start_time_ms": base.base_ms() + 50})
                step = 0
                while step < 3:
                    base.pump(0.005)
                    got = {e.src for e in base.of("STEP_REACHED") if e.msg["exec_id"] == exec_id and e.msg["step"] == step}
                    if got == {1, 2, 3}:
                        step += 1
                        base.command(15, "STEP_ADVANCE", {"exec_id": exec_id, "primitive_id": 0, "step": step,
                                                           "start_time_ms": base.base_ms() + 120})
            phases["running"] = (t0, time.monotonic())
        finally:
            sb.stop_struts(procs)
    out = {}
    print(f"{'phase':12s} {'strut':>5s} {'strut->base B/s':>16s} {'base->strut B/s':>16s}")
    for name, (a, b) in phases.items():
        for s in (1, 2, 3):
            up = rate(base, s, a, b)
            down = sum(n for t, n in sent_to[s] if a <= t < b) / (b - a)
            out.setdefault(name, {})[f"strut{s - 1}"] = {"strut_to_base_Bps": round(up, 1),
                                                          "base_to_strut_Bps": round(down, 1)}
            print(f"{name:12s} {s - 1:5d} {up:16.1f} {down:16.1f}")
    print(f"(running phase: {args.rolls} forward rolls in {phases['running'][1] - phases['running'][0]:.1f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
