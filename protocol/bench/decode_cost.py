#!/usr/bin/env python3
"""What receiving one TELEMETRY frame costs: host instructions (callgrind), Cortex-M0+ instructions
(counted under qemu-arm) and an estimate of M0+ cycles and time at 48 MHz; plus the codec's flash
and RAM on the SAMD21.

Receiving = tg_decode_frame (steps 1-8, BLAKE2s-64 MAC verified) + tg_replay_check (step 9).

1. Host: protocol/bench/decode_bench.c and the codec, gcc -Os (no sanitizers), run under
   `valgrind --tool=callgrind` with N and 1 frames; instructions per frame = the difference / (N-1).
2. Cortex-M0+: protocol/bench/arm_bench.c and the codec, arm-none-eabi-gcc with the flags of
   scripts/check_arm_budget.py (-mcpu=cortex-m0plus -mthumb -Os), run under `qemu-arm -singlestep
   -d nochain,exec`, which logs every instruction executed; again the difference of two runs.
   Cycle model: every executed instruction is looked up in the disassembly and given its
   Cortex-M0+ cycle count from the ARM Cortex-M0+ Technical Reference Manual (ALU 1, LDR/STR 2,
   LDM/STM/PUSH/POP 1+N, +2 when POP loads PC, branch taken 2 / not taken 1, BL 3, BX/BLX 2,
   MULS 1 on the SAMD21's single-cycle multiplier): that is the zero-wait-state count. The SAMD21
   runs its flash with 1 wait state at 48 MHz; as an upper bound every 32-bit fetch (one per two
   sequential 16-bit instructions, one more per taken branch) pays one extra cycle, i.e. no help
   from the NVM cache. Not modelled: interrupts, bus contention with DMA.
   Without qemu-arm (Debian package qemu-user, installed by scripts/setup.sh) step 2 falls back to
   the host count times the static ratio of M0+ to x86-64 instructions in the codec objects and a
   CPI range of 1.3-2.0, and says so. That estimate is cruder: where both ran (2026-12-13) it
   gave 4150 M0+ instructions per frame against 5700 counted, because the static ratio misses
   that the hot BLAKE2s loop grows more on Thumb-1 (8 low registers) than the rest of the code.
Options: --frames N, --build-dir DIR, --json. Prints numbers; asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CODEC = ROOT / "protocol" / "c"
BENCH = ROOT / "protocol" / "bench"
CLOCK_HZ = 48_000_000
GOAL_S = 0.5e-3
ARM_CFLAGS = ["-mcpu=cortex-m0plus", "-mthumb", "-Os", "-ffunction-sections", "-fdata-sections", "-Wall",
              "-Wextra", "-Werror", "-Wdouble-promotion", "-std=c99", "--specs=nano.specs", "-DTG_TARGET_ARM=1"]


def codec_sources() -> list[Path]:
    """The portable codec sources, from protocol/c/arm_sources.txt."""
    out = []
    for line in (CODEC / "arm_sources.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line and not line.startswith("include "):
            out.append(CODEC / line)
    return out


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise SystemExit(f"decode_cost: command failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    return r


def need(tool: str, package: str) -> None:
    if not shutil.which(tool):
        raise SystemExit(f"decode_cost: {tool} not found (Debian package {package}; scripts/setup.sh installs it)")


# ---- 1. host instructions under callgrind ---------------------------------------------------

def callgrind_ir(exe: Path, frames: int, out: Path) -> int:
    run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), str(frames)])
    m = re.search(r"^summary:\s+(\d+)", out.read_text(), re.M)
    if not m:
        raise SystemExit(f"decode_cost: no summary line in {out}")
    return int(m.group(1))


def host_cost(build: Path, frames: int) -> dict:
    need("valgrind", "valgrind")
    exe = build / "decode_bench"
    run(["gcc", "-std=c99", "-Os", "-g", f"-I{CODEC / 'include'}", f"-I{CODEC / 'src'}",
         str(BENCH / "decode_bench.c"), *map(str, codec_sources()), "-o", str(exe)])
    one = callgrind_ir(exe, 1, build / "callgrind.out.1")
    many = callgrind_ir(exe, frames, build / f"callgrind.out.{frames}")
    per_frame = (many - one) / (frames - 1)
    ann = run(["callgrind_annotate", str(build / f"callgrind.out.{frames}")]).stdout
    shares: dict[str, float] = {}  # per function, summed over files (inlined header code is listed apart)
    for line in ann.splitlines():
        m = re.match(r"\s*([\d,]+) \(\s*([\d.]+)%\)\s+\S+:(\w+)", line)
        if m:
            shares[m.group(3)] = shares.get(m.group(3), 0.0) + float(m.group(2)) / 100.0
    top = [{"function": f, "share": v} for f, v in sorted(shares.items(), key=lambda kv: -kv[1])[:5]]
    return {"x86_64_instructions_per_frame": per_frame, "top_functions": top}


# ---- 2. Cortex-M0+ instructions under qemu-arm, cycles by the TRM's table -------------------

INSN = re.compile(r"^\s*([0-9a-f]+):\s+([0-9a-f]{4})(?: ([0-9a-f]{4}))?\s+(\S+)\s*(.*)$")


def disassembly(elf: Path) -> dict[int, tuple[int, str, str]]:
    """address -> (size in bytes, mnemonic, operands) of every instruction of the program."""
    out = {}
    for line in run(["arm-none-eabi-objdump", "-d", str(elf)]).stdout.splitlines():
        m = INSN.match(line)
        if m:
            out[int(m.group(1), 16)] = (4 if m.group(3) else 2, m.group(4), m.group(5))
    return out


def m0plus_cycles(mnemonic: str, operands: str, taken: bool) -> int:
    """Cycles of one instruction on a Cortex-M0+ at zero wait states (ARM DDI 0484C, table 3-1)."""
    op = mnemonic.split(".")[0]
    nregs = 0
    if "{" in operands:
        regs = operands[operands.index("{") + 1:operands.index("}")]
        for part in regs.split(","):
            part = part.strip()
            if "-" in part:
                a, b = (int(x.strip()[1:]) for x in part.split("-"))
                nregs += b - a + 1
            elif part:
                nregs += 1
    if op in ("push", "stmia", "stm", "ldmia", "ldm"):
        return 1 + nregs
    if op == "pop":
        return 1 + nregs + (2 if "pc" in operands else 0)
    if op.startswith(("ldr", "str")):
        return 2
    if op == "bl":
        return 3
    if op in ("bx", "blx"):
        return 2
    if op.startswith("b") and op not in ("bic", "bics", "bkpt"):
        return 2 if taken else 1
    return 1


def trace_cost(elf: Path, log: Path) -> dict:
    """Executed instructions and modelled cycles of one qemu-arm run of elf."""
    r = subprocess.run(["qemu-arm", "-singlestep", "-d", "nochain,exec", "-D", str(log), str(elf)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"decode_cost: {elf.name} under qemu-arm exited {r.returncode} (a frame was refused?)")
    dis = disassembly(elf)
    pcs = [int(m.group(1), 16) for m in re.finditer(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/",
                                                     log.read_text(), re.M)]
    cycles = fetch_extra = 0
    for i, pc in enumerate(pcs):
        size, mnem, ops = dis.get(pc, (2, "?", ""))
        taken = i + 1 < len(pcs) and pcs[i + 1] != pc + size
        cycles += m0plus_cycles(mnem, ops, taken)
        fetch_extra += 1 if taken else 0
    # one 32-bit flash fetch per two sequential 16-bit instructions, plus a refetch per taken branch
    fetch_extra += len(pcs) // 2
    return {"instructions": len(pcs), "cycles_0ws": cycles, "cycles_1ws_max": cycles + fetch_extra}


def arm_counted(build: Path, frames: int) -> dict:
    need("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    runs = {}
    for n in (1, frames):
        elf = build / f"arm_bench_{n}.elf"
        run(["arm-none-eabi-gcc", *ARM_CFLAGS, "-nostartfiles", f"-DTG_BENCH_FRAMES={n}",
             f"-I{CODEC / 'include'}", f"-I{CODEC / 'src'}", str(BENCH / "arm_bench.c"), *map(str, codec_sources()),
             "-Wl,--gc-sections", "-o", str(elf)])
        runs[n] = trace_cost(elf, build / f"qemu_{n}.log")
    d = {k: (runs[frames][k] - runs[1][k]) / (frames - 1) for k in runs[1]}
    return {"method": "counted under qemu-arm, cycles from the Cortex-M0+ TRM table",
            "m0plus_instructions_per_frame": d["instructions"],
            "m0plus_cycles_per_frame_0ws": d["cycles_0ws"],
            "m0plus_cycles_per_frame_1ws_max": d["cycles_1ws_max"]}


def static_instructions(objdump: str, objs: list[Path]) -> int:
    text = run([objdump, "-d", *map(str, objs)]).stdout
    return sum(1 for line in text.splitlines() if re.match(r"^\s+[0-9a-f]+:\s+[0-9a-f]{2,4}[ \t]", line))


def arm_ratio_estimate(build: Path, host: dict) -> dict:
    """Fallback without qemu-arm: host count x static M0+/x86-64 instruction ratio, CPI 1.3-2.0."""
    arm_objs, x86_objs = [], []
    for src in codec_sources():
        a, x = build / f"{src.stem}.arm.o", build / f"{src.stem}.x86.o"
        run(["arm-none-eabi-gcc", *ARM_CFLAGS, f"-I{CODEC / 'include'}", f"-I{CODEC / 'src'}", "-c", str(src),
             "-o", str(a)])
        run(["gcc", "-std=c99", "-Os", f"-I{CODEC / 'include'}", f"-I{CODEC / 'src'}", "-c", str(src), "-o", str(x)])
        arm_objs.append(a)
        x86_objs.append(x)
    ratio = static_instructions("arm-none-eabi-objdump", arm_objs) / static_instructions("objdump", x86_objs)
    n = host["x86_64_instructions_per_frame"] * ratio
    return {"method": f"estimated: host count x static M0+/x86-64 ratio {ratio:.2f}, CPI 1.3 (0 WS) to 2.0",
            "m0plus_instructions_per_frame": n, "m0plus_cycles_per_frame_0ws": 1.3 * n,
            "m0plus_cycles_per_frame_1ws_max": 2.0 * n}


def arm_footprint(build: Path) -> dict:
    """Flash (text + data) and static RAM (data + bss) of the codec alone in the M0+ build."""
    objs = []
    for src in codec_sources():
        o = build / f"{src.stem}.size.o"
        run(["arm-none-eabi-gcc", *ARM_CFLAGS, f"-I{CODEC / 'include'}", f"-I{CODEC / 'src'}", "-c", str(src),
             "-o", str(o)])
        objs.append(o)
    total = run(["arm-none-eabi-size", "-t", *map(str, objs)]).stdout.strip().splitlines()[-1].split()
    text, data, bss = int(total[0]), int(total[1]), int(total[2])
    return {"codec_flash_bytes": text + data, "codec_static_ram_bytes": data + bss}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=1001, help="frames of the long run (default 1001; >= 2)")
    ap.add_argument("--build-dir", type=Path, default=ROOT / "build" / "bench",
                    help="where binaries, callgrind and qemu logs go (default build/bench)")
    ap.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    args = ap.parse_args()
    if args.frames < 2:
        ap.error(f"--frames: {args.frames} is below 2")
    args.build_dir.mkdir(parents=True, exist_ok=True)
    host = host_cost(args.build_dir, args.frames)
    arm_frames = min(args.frames, 11)  # the qemu log holds every instruction: keep it small
    arm = arm_counted(args.build_dir, arm_frames) if shutil.which("qemu-arm") else \
        arm_ratio_estimate(args.build_dir, host)
    foot = arm_footprint(args.build_dir)
    t_lo = arm["m0plus_cycles_per_frame_0ws"] / CLOCK_HZ
    t_hi = arm["m0plus_cycles_per_frame_1ws_max"] / CLOCK_HZ
    report = {**host, **arm, **foot, "clock_hz": CLOCK_HZ, "time_per_frame_s_0ws": t_lo,
              "time_per_frame_s_1ws_max": t_hi, "goal_s": GOAL_S, "within_goal": t_hi < GOAL_S}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"receive one TELEMETRY frame (decode + MAC verify + replay check), {args.frames} frames on the host:")
    print(f"  x86-64 (gcc -Os, callgrind):   {host['x86_64_instructions_per_frame']:9.0f} instructions per frame")
    for t in host["top_functions"]:
        print(f"      {t['share']:6.1%}  {t['function']}")
    print(f"  Cortex-M0+ ({arm['method']}):")
    print(f"                                 {arm['m0plus_instructions_per_frame']:9.0f} instructions per frame")
    print(f"                                 {arm['m0plus_cycles_per_frame_0ws']:9.0f} cycles (0 wait states) .. "
          f"{arm['m0plus_cycles_per_frame_1ws_max']:.0f} (1 wait state, no cache)")
    print(f"  at 48 MHz:                     {t_lo * 1e3:9.3f} .. {t_hi * 1e3:.3f} ms per frame "
          f"(goal < {GOAL_S * 1e3:.1f} ms: {'met' if t_hi < GOAL_S else 'NOT met'})")
    print(f"  codec on the SAMD21 (-Os):     flash {foot['codec_flash_bytes']} B, static RAM "
          f"{foot['codec_static_ram_bytes']} B")
    return 0


if __name__ == "__main__":
    sys.exit(main())
