"""Strain-sensor calibration: the line fit, its refusal rules, the robot file and the SIL walk-through."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from tensegrity_base.daemon.strain_cal import fit_line, update_robot_file
from tensegrity_base.errors import InputError

ROOT = Path(__file__).resolve().parents[3]
REF = ROOT / "base_station" / "tensegrity_base" / "data" / "reference"
CAL = json.loads((REF / "strain_calibration_open_source_platform.json").read_text())
POINTS = json.loads((REF / "robot_3bar.json").read_text())["strain_sensors"]["calibration_points_mm"]


@pytest.mark.parametrize("tendon", range(9))
def test_fit_recovers_the_reference_calibration(tendon):
    rng = np.random.default_rng(tendon)
    L = POINTS["passive" if tendon >= 6 else "actuated"]
    C = [CAL["m"][tendon] * x + CAL["b"][tendon] + rng.normal(0, 0.01) for x in L]
    f = fit_line(tendon, L, C)
    assert f.accepted, f.why
    assert f.m == pytest.approx(CAL["m"][tendon], rel=0.05)
    assert f.b == pytest.approx(CAL["b"][tendon], abs=1.0)
    assert f.r2 > 0.99 and max(abs(r) for r in f.residuals_mm) < 1.0


def test_a_point_off_the_line_or_a_dead_sensor_is_refused():
    m, b = CAL["m"][0], CAL["b"][0]
    L = POINTS["actuated"]
    C = [m * x + b for x in L]
    C[2] += m * 9.0  # one reading 9 mm off: R^2 still above 0.99, but the point is 7 mm off the fitted line
    f = fit_line(0, L, C)
    assert not f.accepted and "off the line" in f.why
    flat = fit_line(8, POINTS["passive"], [22.7] * 5)
    assert not flat.accepted
    with pytest.raises(InputError, match="at least 3"):
        fit_line(1, [100, 200], [1, 2])


def test_robot_file_gets_only_accepted_lines(tmp_path):
    good = fit_line(4, POINTS["actuated"], [0.05 * x + 14.0 for x in POINTS["actuated"]])
    bad = fit_line(8, POINTS["passive"], [22.7] * 5)
    path = tmp_path / "robot.json"
    path.write_text(json.dumps({"version": 1, "name": "my robot"}))
    data = update_robot_file(path, [good, bad], CAL)
    assert data["name"] == "my robot"
    assert data["strain_calibration"]["m"][4] == pytest.approx(0.05)
    assert data["strain_calibration"]["m"][8] == CAL["m"][8]
    assert set(data["strain_calibration"]["fits"]) == {"4"}
    path.write_text(json.dumps({"version": 7}))
    with pytest.raises(InputError, match="'version' is 7"):
        update_robot_file(path, [good], CAL)


@pytest.mark.slow
def test_sil_walkthrough_drives_an_actuated_tendon_and_refuses_a_passive_one_nobody_holds(strut_sil, tmp_path):
    env = dict(os.environ, TG_STRUT_SIL=str(strut_sil))
    robot_file = tmp_path / "robot.json"
    cmd = [sys.executable, "-m", "tensegrity_base.cli", "calibrate-strain", "--robot", "sil", "--robot-file",
           str(robot_file), "--sample-s", "0.4", "--json"]
    r = subprocess.run([*cmd, "--tendons", "4", "--drive"], capture_output=True, text=True, timeout=90, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    fit = json.loads(r.stdout.strip().splitlines()[-1])[0]
    # strut-sil's sensors follow the reference calibration (firmware/README.md), so the fit finds it
    assert fit["accepted"] and fit["m"] == pytest.approx(CAL["m"][4], rel=0.05)
    assert json.loads(robot_file.read_text())["strain_calibration"]["m"][4] == pytest.approx(fit["m"])
    # the SIL passive tendon stays at its in-structure length whatever the prompt says: refused
    r = subprocess.run([*cmd, "--tendons", "8"], input="\n" * 5, capture_output=True, text=True, timeout=90, env=env)
    assert r.returncode == 3 and "REFUSED" in r.stdout


def test_regression_flat_reading_is_refused_not_stored_as_a_near_zero_slope():
    # A tendon nobody moved reads the same capacitance at every point: the fit's slope is ~1e-17 with
    # R^2 = 1 (zero over zero); it used to be accepted and the strut then refused the CONFIG.
    f = fit_line(8, [330, 310, 290, 270, 250], [22.665612648221337] * 5)
    assert not f.accepted and "hardly changes with length" in f.why
