#!/usr/bin/env python3
"""Instructions per control tick of the strut core, measured with valgrind on the host.

Builds `strut-loop-bench` without sanitizers at -O2 (build/bench), runs it under callgrind and
prints, per control tick (tg::Strut::tick), the mean instruction count, the cost of the event paths
a tick can add (STEP_REACHED / FAULT command, LOG), a worst-case tick (mean + every event path at
once), and per received frame (tg::Strut::handle_datagram) and per telemetry frame.

The 48 MHz estimate: a Cortex-M0+ runs about one Thumb instruction per 1.3 cycles on integer code
(the frame encode / BLAKE2s MAC of the event paths), but has no FPU: every float add / multiply /
divide / compare in the control code is a libgcc call of about 40-100 cycles. The estimate takes
the plain tick (float-heavy: sensing, two PIDs, limits) at 3 cycles per host instruction and the
event paths at 1.3. It is an estimate, not a measurement on the board. Goal: under 10 % of a 5 ms
tick (24,000 cycles).

usage: loop_cost.py [--cycles N] [--build-dir DIR]
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# Functions in other translation units (not inlined at -O2 without LTO), so callgrind sees them.
FUNCS = {
    "tick": "tg::Strut::tick()",
    "poll": "tg::Strut::poll()",
    "send_command": "tg::Link::send_command(tg_frame*, unsigned int)",  # STEP_REACHED, FAULT
    "send_stream": "tg::Link::send(tg_frame*, unsigned char)",          # LOG, TELEMETRY, ACK
    "receive": "tg::Link::receive(unsigned char const*, unsigned long, tg_frame*)",  # per datagram
}
FLOAT_CODE_CYCLES_PER_INSTRUCTION = 3.0  # soft-float control code
CYCLES_PER_INSTRUCTION = 1.3  # Cortex-M0+: loads/stores and taken branches take 2 cycles
TICK_CYCLES_48MHZ = 48_000_000 // 200


def build(build_dir: Path) -> Path:
    if not (build_dir / "build.ninja").exists():
        subprocess.run(["cmake", "-S", str(REPO), "-B", str(build_dir), "-G", "Ninja", "-DTG_SANITIZE=OFF",
                        "-DCMAKE_BUILD_TYPE=Release"], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build_dir), "--target", "strut-loop-bench", "-j2"], check=True,
                   capture_output=True)
    return build_dir / "firmware" / "strut-loop-bench"


def run_bench(exe: Path, cycles: int, tool: list[str]) -> tuple[str, int]:
    r = subprocess.run([*tool, str(exe), str(cycles)], capture_output=True, text=True, check=True)
    m = re.search(r"ticks (\d+)", r.stdout)
    if not m:
        sys.exit(f"loop_cost: unexpected bench output: {r.stdout!r}")
    return r.stderr, int(m.group(1))


def callgrind(exe: Path, cycles: int) -> tuple[dict[str, tuple[int, int]], int]:
    """{name: (inclusive Ir, calls)} and the tick count."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        _, ticks = run_bench(exe, cycles, ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"])
        ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                             capture_output=True, text=True, check=True).stdout
        calls = count_calls(out)
    res = {}
    for key, fn in FUNCS.items():
        for line in ann.splitlines():
            if line.rstrip().endswith(fn) or f" {fn} [" in line or line.rstrip().endswith(f"{fn} [{exe}]"):
                ir = int(line.split()[0].replace(",", ""))
                res[key] = (ir, calls.get(fn, 0))
                break
    return res, ticks


def count_calls(out: Path) -> dict[str, int]:
    """Calls per function from a callgrind output file (sum of the calls= lines into it)."""
    names: dict[str, str] = {}
    calls: dict[str, int] = {}
    cfn = None
    for line in out.read_text().splitlines():
        m = re.match(r"^c?fn=\((\d+)\)(?: (.*))?$", line)
        if m:
            if m.group(2):
                names[m.group(1)] = m.group(2)
            if line.startswith("cfn="):
                cfn = names.get(m.group(1))
            continue
        if line.startswith("calls=") and cfn is not None:
            calls[cfn] = calls.get(cfn, 0) + int(line.split("=")[1].split()[0])
    return calls


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=2, help="forward-roll cycles the bench runs (default 2)")
    ap.add_argument("--build-dir", default=str(REPO / "build" / "bench"), help="non-sanitized build folder")
    args = ap.parse_args()
    exe = build(Path(args.build_dir))
    res, ticks = callgrind(exe, args.cycles)
    per = {k: (ir / c if c else 0.0) for k, (ir, c) in res.items() for c in [res[k][1]]}
    tick_ir, tick_calls = res["tick"]
    # The tick only queues event frames (Strut::post); poll() sends one frame per pass after the tick.
    # A loop pass at worst: the tick, one command frame out, and one datagram in (decode + ACK).
    events = per.get("send_command", 0.0) + per.get("receive", 0.0) + per.get("send_stream", 0.0)
    mean = tick_ir / tick_calls
    plain = mean
    worst = plain + events
    print(f"strut-loop-bench: {tick_calls} control ticks (3 struts, {args.cycles} forward rolls)")
    print(f"  tick mean            {mean:10.0f} instructions (x86-64, -O2)")
    for k in ("send_command", "send_stream", "receive", "poll"):
        if k in res:
            print(f"  {k:20s} {per[k]:10.0f} per call ({res[k][1]} calls)")
    print(f"  loop pass worst case {worst:10.0f} (tick + one command frame out + one frame in and its ACK)")
    cyc_plain = plain * FLOAT_CODE_CYCLES_PER_INSTRUCTION
    cyc = cyc_plain + events * CYCLES_PER_INSTRUCTION
    print(f"  at 48 MHz, typical tick: about {cyc_plain:,.0f} cycles = {cyc_plain / 48:.0f} us = "
          f"{100 * cyc_plain / TICK_CYCLES_48MHZ:.1f} % of a 5 ms tick")
    how = f"plain x {FLOAT_CODE_CYCLES_PER_INSTRUCTION} + events x {CYCLES_PER_INSTRUCTION}"
    print(f"  at 48 MHz, worst pass:   about {cyc:,.0f} cycles = {cyc / 48:.0f} us = {100 * cyc / TICK_CYCLES_48MHZ:.1f} % "
          f"of a 5 ms tick ({how})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
