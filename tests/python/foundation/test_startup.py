"""`tensegrity-base --help`, every command's --help and a command's input error answer in well under
0.5 s: the command modules import their heavy dependencies (numpy, scipy, OpenCV, matplotlib, the
daemon) only once the inputs are checked. Measured as the child's CPU time (user + system), which a
busy machine inflates far less than the wall clock."""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
LIMIT_S = 0.5
HEAVY = ("numpy", "scipy", "cv2", "matplotlib", "tensegrity_base.planner.planner",
         "tensegrity_base.daemon.session", "tensegrity_base.pose.estimator")
CLI = [sys.executable, "-m", "tensegrity_base.cli"]


def cpu_seconds(args: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    """Run a child and return its CPU time (s) and result."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, timeout=60)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), r


def commands() -> list[str]:
    from tensegrity_base.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return sorted(sub.choices)


def test_help_imports_none_of_the_heavy_modules():
    probe = ("import json, sys; from tensegrity_base.cli import build_parser; build_parser(); "
             f"print(json.dumps([m for m in {list(HEAVY)!r} if m in sys.modules]))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert json.loads(r.stdout) == []


@pytest.mark.parametrize("args", [["--help"]] + [[c, "--help"] for c in commands()], ids=" ".join)
def test_help_is_fast(args):
    cpu, r = cpu_seconds([*CLI, *args])
    assert r.returncode == 0, r.stderr
    assert cpu < LIMIT_S, f"{' '.join(args)}: {cpu:.2f} s CPU"


@pytest.mark.parametrize("args", [
    ["plan", "missing_course.yaml"],
    ["plan", "base_station/tensegrity_base/data/default_course.yaml", "--library", "missing.json"],
    ["plan", "base_station/tensegrity_base/data/default_course.yaml", "--platform", "no_such_build"],
    ["bench-plan", "missing_set.json", "--out", os.devnull],
    ["run", "--course", "missing_course.yaml"],
    ["run", "--library", "missing.json"],
    ["run", "--robot", "udp", "--camera", "sim"],
    ["pose", "missing_frames_folder"],
    ["teleop", "--library", "missing.json", "--robot", "udp"],
    ["report", "missing_run_folder"],
], ids=" ".join)
def test_an_input_error_is_fast_and_plain(args):
    cpu, r = cpu_seconds([*CLI, *args])
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.startswith(f"tensegrity-base {args[0]}: ") and "Traceback" not in r.stderr, r.stderr
    assert cpu < LIMIT_S, f"{' '.join(args)}: {cpu:.2f} s CPU"
