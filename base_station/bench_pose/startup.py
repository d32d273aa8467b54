#!/usr/bin/env python3
"""Start-up time of the pose path (issue 18 goal: 0.5 s): prints CPU and wall seconds of a fresh
interpreter that loads only the `pose` subcommand and runs it on a one-frame folder, next to an empty
interpreter, and the full `tensegrity-base pose` for comparison (which also pays for every other
subcommand's imports until the CLI imports them lazily).

    .venv/bin/python base_station/bench_pose/startup.py --runs 5
"""
from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

POSE_ONLY = ("import argparse, sys; from tensegrity_base.commands import pose; p = argparse.ArgumentParser(); "
             "s = p.add_subparsers(); pose.register(s); a = p.parse_args(['pose', sys.argv[1], '--limit', '1']); "
             "sys.exit(a.func(a))")


def _time(cmd: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per command (medians are printed)")
    args = ap.parse_args(argv)
    from tensegrity_base.camera.model import default_overhead_camera
    from tensegrity_base.render.dataset import write_synthetic_folder
    from tensegrity_base.render.resting import endcaps_at_pose

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "frames"
        write_synthetic_folder(folder, default_overhead_camera((0.0, 0.0), 2.4, 0.1), [endcaps_at_pose(0, 0, 0)])
        cli = Path(sys.executable).with_name("tensegrity-base")
        commands = {"empty interpreter": [sys.executable, "-c", "pass"],
                    "pose path only, one frame": [sys.executable, "-c", POSE_ONLY, str(folder)],
                    "tensegrity-base pose, one frame": [str(cli), "pose", str(folder), "--limit", "1"]}
        print(f"{'command':<34} {'CPU s':>7} {'wall s':>7}   (median of {args.runs})")
        for name, cmd in commands.items():
            runs = [_time(cmd) for _ in range(args.runs)]
            print(f"{name:<34} {statistics.median(r[0] for r in runs):7.2f} {statistics.median(r[1] for r in runs):7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
