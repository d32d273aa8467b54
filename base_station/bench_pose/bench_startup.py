#!/usr/bin/env python3
"""Start-up cost of the command line: CPU time (user + system) of `tensegrity-base --help` and of
`tensegrity-base pose` on a 1-frame and a 10-frame rendered folder, each run as a fresh process.
Start-up is the 1-frame run less one frame's share of the 10-frame run. CPU time, not wall time,
so other jobs on a shared machine inflate it little.

    .venv/bin/python base_station/bench_pose/bench_startup.py [--rounds 3]
"""
from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from tensegrity_base.camera.model import default_overhead_camera
from tensegrity_base.render.dataset import write_synthetic_folder
from tensegrity_base.render.resting import endcaps_at_pose

CLI = [sys.executable, "-m", "tensegrity_base.cli"]


def child_cpu_s(args: list[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run(args, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed: {r.stderr}")
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="repetitions (default 3)")
    args = ap.parse_args()
    camera = default_overhead_camera((0.0, 0.0), height_m=2.4, tilt_rad=0.1)
    with tempfile.TemporaryDirectory() as tmp:
        folders = {}
        for n in (1, 10):
            folders[n] = Path(tmp) / f"frames{n}"
            scenes = [endcaps_at_pose(0.02 * k, 0.0, 0.05 * k, (0, 2, 5)) for k in range(n)]
            write_synthetic_folder(folders[n], camera, scenes, rng=np.random.default_rng(5))
        for _ in range(args.rounds):
            help_s = child_cpu_s([*CLI, "--help"])
            one = child_cpu_s([*CLI, "pose", str(folders[1]), "--json"])
            ten = child_cpu_s([*CLI, "pose", str(folders[10]), "--json"])
            per_frame = (ten - one) / 9
            print(f"--help {help_s:.3f} s CPU | pose: start-up {one - per_frame:.2f} s CPU, "
                  f"{1000 * per_frame:.0f} ms per frame, a 10-frame folder at {10 / ten:.1f} frames per CPU-second")
    return 0


if __name__ == "__main__":
    sys.exit(main())
