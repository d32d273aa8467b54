#!/usr/bin/env python3
"""Bytes on the wire per second per strut, idle and while running a primitive (strut-sil, loopback).

Starts three strut-sil processes and the base station's own link (tensegrity_base.link.StrutLink:
heartbeats at 50 Hz, retries, answers; dispatch.execute for the primitive), then measures, per
strut, the datagram bytes it sends (strut -> base) and the bytes the base station sends it
(heartbeats, commands, ACKs), in three phases: disarmed, armed and idle, and running the published
forward roll (several times back to back). Prints a table; --json writes it as JSON.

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

from tensegrity_base.dispatch.execute import execute
from tensegrity_base.dispatch.load import CANONICAL_FACE, load_messages, n_steps
from tensegrity_base.link.keys import next_boot_id
from tensegrity_base.link.link import StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration
from tensegrity_base.sil.launcher import StrutSilProcesses, find_strut_sil

ROLL = "roll_100_100"


class Counted:
    """(wall time, strut, bytes) of every datagram each way, read from the link's session."""

    def __init__(self, link: StrutLink) -> None:
        self.up: list[tuple[float, int, int]] = []    # strut -> base
        self.down: list[tuple[float, int, int]] = []  # base -> strut
        deliver, receive = link._deliver, link.session.receive

        def counting_deliver(out):
            for snd in out.sends:
                self.down.append((time.monotonic(), snd.strut, len(snd.data)))
            deliver(out)

        def counting_receive(data, addr, now):
            strut = next((s for s, i in link.struts.items() if tuple(i.addr) == tuple(addr)), None)
            out = receive(data, addr, now)
            strut = next((s for s, i in link.struts.items() if tuple(i.addr) == tuple(addr)), strut)
            if strut is not None:
                self.up.append((time.monotonic(), strut, len(data)))
            return out

        link._deliver, link.session.receive = counting_deliver, counting_receive

    @staticmethod
    def rate(rows: list[tuple[float, int, int]], strut: int, t0: float, t1: float) -> float:
        return sum(n for t, s, n in rows if s == strut and t0 <= t < t1) / (t1 - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=3.0, help="length of each idle phase (default 3 s)")
    ap.add_argument("--rolls", type=int, default=2, help="forward rolls in the running phase (default 2)")
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    args = ap.parse_args()
    exe = find_strut_sil()
    key = secrets.token_bytes(32)
    with tempfile.TemporaryDirectory() as tmp:
        wd = Path(tmp)
        (wd / "key").write_text(key.hex())
        link = StrutLink(key, next_boot_id())
        counted = Counted(link)
        procs = StrutSilProcesses(exe, wd / "key", link.port, wd, {s: 0 for s in range(3)})
        procs.start()
        try:
            link.discover(timeout_s=10.0)
            time.sleep(1.0)
            phases = {}
            t0 = time.monotonic()
            time.sleep(args.seconds)
            phases["disarmed"] = (t0, time.monotonic())
            push_calibration(link, load_calibration(default_calibration_path()))
            msgs = load_messages(0, ROLL, CANONICAL_FACE)
            link.command_each(msgs, "LOAD_PRIMITIVE")
            link.arm()
            time.sleep(0.5)
            t0 = time.monotonic()
            time.sleep(args.seconds)
            phases["armed_idle"] = (t0, time.monotonic())
            t0 = time.monotonic()
            for r in range(args.rolls):
                res = execute(link, 0, n_steps(ROLL), exec_id=r + 1, step_timeout_s=8.0)
                if res.status != "done":
                    print(f"sil_link_bench: roll {r + 1} ended {res.status}: {res.detail}", file=sys.stderr)
                    return 1
            phases["running"] = (t0, time.monotonic())
        finally:
            link.close()
            procs.stop()
    out = {}
    print(f"{'phase':12s} {'strut':>5s} {'strut->base B/s':>16s} {'base->strut B/s':>16s}")
    for name, (a, b) in phases.items():
        for s in range(3):
            up, down = Counted.rate(counted.up, s, a, b), Counted.rate(counted.down, s, a, b)
            out.setdefault(name, {})[f"strut{s}"] = {"strut_to_base_Bps": round(up, 1), "base_to_strut_Bps": round(down, 1)}
            print(f"{name:12s} {s:5d} {up:16.1f} {down:16.1f}")
    print(f"(running phase: {args.rolls} forward rolls in {phases['running'][1] - phases['running'][0]:.1f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
