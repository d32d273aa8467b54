#!/usr/bin/env python3
"""Power budget of one strut: motor currents against the TB6612's limits, battery run time.

Inputs: hardware/power/power_budget.yaml (battery, driver, motor datasheet figures and stated
assumptions) and the packaged robot_3bar.json (base_station/tensegrity_base/data/reference/; gear ratio, no-load output speed, winch radius).
Model: a brushed DC motor with winding resistance R = V_rated / I_stall and torque constant
Kt = (V_rated - I_0 R) / omega_0 (omega_0 = no-load motor speed); the TB6612 chops the battery
voltage, so the average motor voltage is duty * V_battery and the battery supplies duty * I_motor.

Exit status 0 when every hard limit holds (peak stall current under the driver's peak rating, battery
voltage under the driver's VM limit, pack C-rate), 1 when one fails, 2 on bad input. Limits that
the firmware must enforce in time (continuous stall current) are printed as WARN lines.

    python hardware/power/power_budget.py           # table
    python hardware/power/power_budget.py --json    # the same numbers as one JSON object
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
DEFAULT_INPUTS = HERE / "power_budget.yaml"
DEFAULT_ROBOT = REPO / "base_station" / "tensegrity_base" / "data" / "reference" / "robot_3bar.json"
MOTORS_PER_STRUT = 2


def _get(data: dict, dotted: str, path: Path) -> float:
    node = data
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            raise ValueError(f"{path}: missing field '{dotted}'")
        node = node[key]
    if not isinstance(node, (int, float)) or isinstance(node, bool):
        raise ValueError(f"{path}: field '{dotted}' must be a number, got {node!r}")
    return float(node)


def compute(inputs: dict, robot: dict, inputs_path: Path = DEFAULT_INPUTS) -> dict:
    """All budget figures (SI units: V, A, N, m/s, h) for one strut; pure function of the two inputs."""
    if inputs.get("version") != 1:
        raise ValueError(f"{inputs_path}: field 'version' is {inputs.get('version')!r}; this reader knows [1]")
    g = lambda k: _get(inputs, k, inputs_path)  # noqa: E731
    v_full, v_nom, v_cut = g("battery.full_v"), g("battery.nominal_v"), g("battery.cutoff_v")
    v_rated, i_stall_rated, i0 = g("motor.rated_v"), g("motor.stall_a_at_rated_v"), g("motor.no_load_a_at_rated_v")
    eta, duty = g("motor.gearbox_efficiency"), g("controller.max_duty")
    ratio = float(robot["motors"]["gear_ratio"])
    rpm_out = float(robot["motors"]["no_load_speed_rpm_at_output"])
    r_winch = float(robot["motors"]["winch_radius_m"])
    r_motor = v_rated / i_stall_rated  # the datasheet stall current is the motor alone at rated voltage
    omega0 = rpm_out * ratio * 2 * math.pi / 60  # motor shaft, rad/s
    kt = (v_rated - i0 * r_motor) / omega0  # N m / A (= V s / rad)
    r_total = r_motor + g("driver.on_resistance_ohm")

    stall_full = v_full / r_total  # 100 % duty into a stalled motor on a full pack
    stall_at_max_duty = duty * stall_full
    tension = g("controller.typical_tendon_tension_n")
    i_run = i0 + tension * r_winch / (ratio * eta) / kt
    omega_run = (duty * v_nom - i_run * r_total) / kt
    line_speed = max(omega_run, 0.0) / ratio * r_winch

    loads = inputs["electronics"]["loads_a_at_3v3"]
    p_logic = 3.3 * sum(float(v) for v in loads.values()) / g("electronics.regulator_efficiency")
    i_logic = p_logic / v_nom
    i_motors = MOTORS_PER_STRUT * g("controller.run_fraction") * duty * i_run
    i_avg = i_logic + i_motors
    capacity = g("battery.capacity_ah") * g("battery.usable_fraction")
    i_worst = i_logic + MOTORS_PER_STRUT * stall_at_max_duty
    return {
        "motor_resistance_ohm": r_motor,
        "torque_constant_nm_per_a": kt,
        "stall_current_full_battery_a": stall_full,
        "stall_current_at_max_duty_a": stall_at_max_duty,
        "max_duty_for_continuous_stall": min(1.0, g("driver.continuous_a_per_channel") / stall_full),
        "stall_torque_output_nm_at_max_duty": kt * (stall_at_max_duty - i0) * ratio * eta,
        "stall_line_pull_n": kt * (stall_at_max_duty - i0) * ratio * eta / r_winch,
        "running_current_a": i_run,
        "line_speed_m_per_s": line_speed,
        "logic_current_a": i_logic,
        "average_battery_current_a": i_avg,
        "worst_case_battery_current_a": i_worst,
        "run_time_h": capacity / i_avg,
        "run_time_both_stalled_h": capacity / i_worst,
        "pack_max_current_a": g("battery.capacity_ah") * g("battery.max_c_rate"),
        "driver_continuous_a": g("driver.continuous_a_per_channel"),
        "driver_peak_a": g("driver.peak_a_per_channel"),
        "battery_full_v": v_full,
        "battery_cutoff_v": v_cut,
        "driver_vm_max_v": g("driver.vm_max_v"),
    }


def checks(b: dict) -> list[tuple[str, bool, str]]:
    """(level, passed, text): level 'FAIL' is a hard limit, 'WARN' one the firmware must keep in time."""
    return [
        ("FAIL", b["stall_current_full_battery_a"] <= b["driver_peak_a"],
         f"stall at 100 % duty on a full pack {b['stall_current_full_battery_a']:.2f} A <= TB6612 peak "
         f"{b['driver_peak_a']:.1f} A"),
        ("FAIL", b["battery_full_v"] <= b["driver_vm_max_v"],
         f"full pack {b['battery_full_v']:.1f} V <= TB6612 VM max {b['driver_vm_max_v']:.1f} V"),
        ("FAIL", b["worst_case_battery_current_a"] <= b["pack_max_current_a"],
         f"both motors stalled {b['worst_case_battery_current_a']:.2f} A <= pack rating {b['pack_max_current_a']:.1f} A"),
        ("WARN", b["stall_current_at_max_duty_a"] <= b["driver_continuous_a"],
         f"stall at the 70 % duty cap {b['stall_current_at_max_duty_a']:.2f} A <= TB6612 continuous "
         f"{b['driver_continuous_a']:.1f} A (if not: the firmware must cut a stalled motor within seconds, or "
         f"hold duty <= {b['max_duty_for_continuous_stall']:.2f})"),
        ("WARN", b["running_current_a"] <= b["driver_continuous_a"],
         f"running current {b['running_current_a']:.2f} A <= TB6612 continuous {b['driver_continuous_a']:.1f} A"),
    ]


def render(b: dict) -> str:
    rows = [
        ("motor winding resistance", f"{b['motor_resistance_ohm']:.2f} ohm"),
        ("torque constant Kt", f"{b['torque_constant_nm_per_a'] * 1000:.3f} mN m/A"),
        ("stall current, full pack, 100 % duty", f"{b['stall_current_full_battery_a']:.2f} A"),
        ("stall current, full pack, 70 % duty cap", f"{b['stall_current_at_max_duty_a']:.2f} A"),
        ("stall torque at the winch, 70 % duty", f"{b['stall_torque_output_nm_at_max_duty']:.3f} N m"),
        ("stall line pull at the winch, 70 % duty", f"{b['stall_line_pull_n']:.0f} N"),
        ("running current per motor (typical tension)", f"{b['running_current_a']:.2f} A"),
        ("tendon line speed at 70 % duty, nominal pack", f"{b['line_speed_m_per_s'] * 1000:.0f} mm/s"),
        ("logic (Nano + WiFi + sensors) from the pack", f"{b['logic_current_a'] * 1000:.0f} mA"),
        ("average pack current while navigating", f"{b['average_battery_current_a']:.2f} A"),
        ("expected run time", f"{b['run_time_h'] * 60:.0f} min"),
        ("run time with both motors stalled", f"{b['run_time_both_stalled_h'] * 60:.0f} min"),
    ]
    out = [f"{k:<46} {v}" for k, v in rows]
    out.append("")
    for level, ok, text in checks(b):
        out.append(f"{'ok  ' if ok else level}  {text}")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--inputs", type=Path, default=DEFAULT_INPUTS, help="budget inputs YAML (default: beside this script)")
    ap.add_argument("--robot", type=Path, default=DEFAULT_ROBOT, help="robot file (default: the base station's packaged reference/robot_3bar.json)")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object instead of a table")
    args = ap.parse_args(argv)
    try:
        inputs = yaml.safe_load(args.inputs.read_text())
        robot = json.loads(args.robot.read_text())
        budget = compute(inputs, robot, args.inputs)
    except (OSError, ValueError, KeyError, yaml.YAMLError) as exc:
        print(f"power_budget.py: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({**budget, "checks": [{"level": lv, "ok": ok, "text": t} for lv, ok, t in checks(budget)]}))
    else:
        print(render(budget))
    return 0 if all(ok for level, ok, _ in checks(budget) if level == "FAIL") else 1


if __name__ == "__main__":
    sys.exit(main())
