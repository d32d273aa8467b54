"""hardware/power: motor stall current against the TB6612 limits, battery run time, limits enforced."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

POWER = Path(__file__).resolve().parents[3] / "hardware" / "power"


@pytest.fixture(scope="module")
def pb(load_script):
    return load_script("power/power_budget.py")


@pytest.fixture()
def inputs():
    return yaml.safe_load((POWER / "power_budget.yaml").read_text())


def test_stall_current_follows_ohms_law_and_stays_under_the_peak_rating(pb, inputs, robot):
    b = pb.compute(inputs, robot)
    r = inputs["motor"]["rated_v"] / inputs["motor"]["stall_a_at_rated_v"] + inputs["driver"]["on_resistance_ohm"]
    assert b["stall_current_full_battery_a"] == pytest.approx(inputs["battery"]["full_v"] / r)
    assert b["stall_current_full_battery_a"] < inputs["driver"]["peak_a_per_channel"]
    assert b["stall_current_at_max_duty_a"] == pytest.approx(0.7 * b["stall_current_full_battery_a"])


def test_no_load_speed_of_the_model_reproduces_the_robot_file(pb, inputs, robot):
    # at rated voltage with no tension the model must spin at the file's 220 rpm output speed
    inputs["controller"]["typical_tendon_tension_n"] = 0.0
    inputs["controller"]["max_duty"] = 1.0
    inputs["battery"]["nominal_v"] = inputs["motor"]["rated_v"]
    inputs["driver"]["on_resistance_ohm"] = 0.0
    b = pb.compute(inputs, robot)
    rpm = b["line_speed_m_per_s"] / robot["motors"]["winch_radius_m"] * 60 / (2 * 3.141592653589793)
    assert rpm == pytest.approx(robot["motors"]["no_load_speed_rpm_at_output"], rel=1e-6)


def test_run_time_is_capacity_over_average_current_and_grows_with_the_pack(pb, inputs, robot):
    b = pb.compute(inputs, robot)
    usable = inputs["battery"]["capacity_ah"] * inputs["battery"]["usable_fraction"]
    assert b["run_time_h"] == pytest.approx(usable / b["average_battery_current_a"])
    assert 0.25 < b["run_time_h"] < 5, "a 450 mAh pack should last tens of minutes of navigation"
    inputs["battery"]["capacity_ah"] *= 2
    assert pb.compute(inputs, robot)["run_time_h"] == pytest.approx(2 * b["run_time_h"])
    inputs["controller"]["typical_tendon_tension_n"] *= 2
    assert pb.compute(inputs, robot)["running_current_a"] > b["running_current_a"]


def test_cli_fails_when_a_hard_limit_is_broken(tmp_path, inputs):
    ok = subprocess.run([sys.executable, str(POWER / "power_budget.py"), "--json"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["stall_current_full_battery_a"] > 0
    inputs["battery"]["full_v"] = 16.8  # a 4S pack would exceed the TB6612's VM rating and its peak current
    bad = tmp_path / "budget.yaml"
    bad.write_text(yaml.safe_dump(inputs))
    r = subprocess.run([sys.executable, str(POWER / "power_budget.py"), "--inputs", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert any(line.startswith("FAIL") and "VM max" in line for line in r.stdout.splitlines())


def test_missing_or_unknown_fields_are_named(tmp_path, inputs):
    del inputs["motor"]["stall_a_at_rated_v"]
    bad = tmp_path / "budget.yaml"
    bad.write_text(yaml.safe_dump(inputs))
    r = subprocess.run([sys.executable, str(POWER / "power_budget.py"), "--inputs", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "motor.stall_a_at_rated_v" in r.stderr and str(bad) in r.stderr


def test_readme_quotes_the_numbers_the_script_prints(pb, inputs, robot):
    b = pb.compute(inputs, robot)
    for readme in (POWER / "README.md", POWER.parent / "README.md"):
        text = readme.read_text()
        assert f"{b['stall_current_full_battery_a']:.2f} A" in text, readme
        assert f"{b['run_time_h'] * 60:.0f} min" in text, readme
    text = (POWER / "README.md").read_text()
    assert f"{b['stall_current_full_battery_a']:.2f} A" in text
    assert f"{b['stall_current_at_max_duty_a']:.2f} A" in text
    assert f"{b['run_time_h'] * 60:.0f} min" in text
