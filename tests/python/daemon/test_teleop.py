"""Teleoperation: keys run primitives on the SIL twin; tendon targets are checked; quitting stops."""
import os
import subprocess
import sys

import pytest
from tensegrity_base.commands.teleop import parse_targets


def test_tendon_targets_parse_to_dmm_with_keep_markers():
    assert parse_targets("t 200 - 150 100 260 80") == [2000, 0xFFFF, 1500, 1000, 2600, 800]
    with pytest.raises(ValueError, match="six"):
        parse_targets("t 200 200")
    with pytest.raises(ValueError, match="tendon 2: 300.0 mm"):
        parse_targets("t 200 200 300 200 200 200")


@pytest.mark.slow
def test_keys_drive_the_sil_twin_and_quit_stops_it(strut_sil):
    env = dict(os.environ, TG_STRUT_SIL=str(strut_sil))
    keys = "1\nt 200 200 200 200 200 200\ns\nzz\nq\n"
    r = subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "teleop", "--robot", "sil",
                        "--strut-arg=--plant-speed=2"], input=keys, capture_output=True, text=True, timeout=90, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout
    assert "roll_100_100: done" in out and "face 1,2,4" in out  # robot_3bar.json next face after a roll
    poses = [line.split("pose ")[-1] for line in out.splitlines() if "pose (" in line]
    assert len(poses) == 2 and poses[0] != poses[1]  # the plant moved by the primitive
    assert "targets set" in out and "strut 2:" in out and "unknown key 'zz'" in out
    assert out.strip().endswith("ESTOP sent; bye")
