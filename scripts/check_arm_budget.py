#!/usr/bin/env python3
"""Cross-compiles the portable C/C++ code for the SAMD21 (Cortex-M0+, no FPU) and enforces its budget.

Builds every source listed by the parts' `arm_sources.txt` files (protocol/c, firmware/core, and the
RAM probes in scripts/arm_probes that count the board build's static core state) with
arm-none-eabi-gcc -mcpu=cortex-m0plus -mthumb -Os and newlib-nano, warnings as errors, then:
  - reports flash (text + data) and static RAM (data + bss) from arm-none-eabi-size;
  - fails when either exceeds the budget in firmware/budget.json (the one place it is written);
  - fails on any double-precision arithmetic (calls into libgcc's __aeabi_d* / __*df* helpers)
    and on any heap use (malloc, calloc, realloc, free, new, delete, sbrk).
Exit 0 when within budget, 1 otherwise; `--json` prints the numbers as JSON.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PARTS = ["protocol/c", "firmware/core", "scripts/arm_probes"]
CFLAGS = ["-mcpu=cortex-m0plus", "-mthumb", "-Os", "-ffunction-sections", "-fdata-sections",
          "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-Wfloat-conversion",
          "-fsingle-precision-constant", "--specs=nano.specs", "-DTG_TARGET_ARM=1"]
DOUBLE_SYMBOLS = re.compile(r"^(__aeabi_d\w+|__aeabi_[fil]2d|__aeabi_[ui]?l?2d|__\w+df\d?|__extendsfdf2|__truncdfsf2)$")
HEAP_SYMBOLS = {"malloc", "calloc", "realloc", "free", "_sbrk", "sbrk", "_malloc_r", "_free_r",
                "_calloc_r", "_realloc_r", "_Znwj", "_Znaj", "_ZdlPv", "_ZdaPv", "_ZdlPvj"}


def sources() -> tuple[list[Path], list[Path]]:
    srcs, incs = [], []
    for part in PARTS:
        listing = ROOT / part / "arm_sources.txt"
        if not listing.exists():
            continue
        for line in listing.read_text().splitlines():
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            if line.startswith("include "):
                incs.append(ROOT / part / line[len("include "):].strip())
            else:
                srcs.append(ROOT / part / line)
    return srcs, incs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build-dir", default=str(ROOT / "build" / "arm"), help="where objects go")
    ap.add_argument("--json", action="store_true", help="print the size report as JSON")
    args = ap.parse_args()
    budget = json.loads((ROOT / "firmware" / "budget.json").read_text())
    for tool in ("arm-none-eabi-gcc", "arm-none-eabi-g++", "arm-none-eabi-size", "arm-none-eabi-nm"):
        if not shutil.which(tool):
            print(f"arm budget: {tool} not found; run scripts/setup.sh (Debian gcc-arm-none-eabi)")
            return 1
    srcs, incs = sources()
    if not srcs:
        print("arm budget: no portable sources listed yet (arm_sources.txt); nothing to check")
        return 0
    out = Path(args.build_dir)
    out.mkdir(parents=True, exist_ok=True)
    objs = []
    for src in srcs:
        obj = out / (src.relative_to(ROOT).as_posix().replace("/", "__") + ".o")
        cc = "arm-none-eabi-g++" if src.suffix in (".cpp", ".cc") else "arm-none-eabi-gcc"
        std = ["-std=gnu++17", "-fno-exceptions", "-fno-rtti"] if cc.endswith("g++") else ["-std=c99"]
        cmd = [cc, *CFLAGS, *std, *[f"-I{i}" for i in incs], "-c", str(src), "-o", str(obj)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"arm budget: {src.relative_to(ROOT)} does not compile for Cortex-M0+:\n{r.stderr}")
            return 1
        objs.append(obj)
    size = subprocess.run(["arm-none-eabi-size", "-t", *map(str, objs)], capture_output=True, text=True, check=True)
    total = size.stdout.strip().splitlines()[-1].split()
    text, data, bss = int(total[0]), int(total[1]), int(total[2])
    flash, ram = text + data, data + bss
    nm = subprocess.run(["arm-none-eabi-nm", "-u", *map(str, objs)], capture_output=True, text=True, check=True)
    undefined = {ln.split()[-1] for ln in nm.stdout.splitlines() if ln.strip() and not ln.endswith(":")}
    doubles = sorted(s for s in undefined if DOUBLE_SYMBOLS.match(s))
    heap = sorted(s for s in undefined if s in HEAP_SYMBOLS)
    report = {"objects": len(objs), "flash_bytes": flash, "ram_bytes": ram,
              "flash_budget_bytes": budget["flash_bytes"], "ram_budget_bytes": budget["ram_bytes"],
              "double_helpers": doubles, "heap_symbols": heap}
    if args.json:
        print(json.dumps(report, indent=2))
    print(f"arm budget: {len(objs)} objects, flash {flash} B of {budget['flash_bytes']} B, "
          f"static RAM {ram} B of {budget['ram_bytes']} B")
    problems = []
    if flash > budget["flash_bytes"]:
        problems.append(f"FLASH OVER BUDGET by {flash - budget['flash_bytes']} B")
    if ram > budget["ram_bytes"]:
        problems.append(f"RAM OVER BUDGET by {ram - budget['ram_bytes']} B")
    if doubles:
        problems.append(f"double-precision arithmetic found (helpers {', '.join(doubles)})")
    if heap:
        problems.append(f"heap use found ({', '.join(heap)})")
    for p in problems:
        print(f"arm budget: {p}")
    ok = not problems
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
