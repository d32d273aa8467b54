"""The simulator's tendon PID is the strut's: same configuration, same outputs on the same trace.

The strut firmware runs core/pid.cpp with its config_defaults() gains (the base station pushes no
gains, only the strain calibration), so the robot files' `pid` sections must hold those defaults and
`controller.TendonPid` must compute what `TendonPid::update` computes. `tg-pid-trace` (built by the
CMake host build, firmware/tools/pid_trace.cpp) runs the real C++ on a trace.
"""
import json
import subprocess
from pathlib import Path

import pytest
import torch
from tensegrity_sim.controller import PidConfig, TendonPid
from tensegrity_sim.robot import load_robot

ROOT = Path(__file__).resolve().parents[3]
TOOL = ROOT / "build" / "host" / "firmware" / "tg-pid-trace"
PLATFORMS = ("open_source_platform", "original_platform", "reproduced_platform")

pytestmark = pytest.mark.skipif(not TOOL.exists(), reason=f"{TOOL} not built (scripts/test.sh builds it first)")


def _firmware_defaults() -> dict:
    out = subprocess.run([str(TOOL), "--defaults"], capture_output=True, text=True, check=True, timeout=30)
    return json.loads(out.stdout)


@pytest.mark.parametrize("platform", PLATFORMS)
def test_robot_files_hold_the_firmware_pid_defaults(platform):
    fw = _firmware_defaults()
    pid = load_robot(platform).pid
    for key in ("kp_per_mm", "ki_per_mm_s", "kd_per_mm_per_s", "max_pwm", "min_pwm", "deadband_mm", "d_tau_s",
                "loop_hz", "stall_ms", "len_min_mm", "len_max_mm"):
        assert pid[key] == pytest.approx(fw[key], rel=1e-6), f"{platform}: pid.{key} differs from the firmware's"


def _closed_loop_trace(cfg: PidConfig, dt: float, n: int, seed: int) -> tuple[list[float], list[float], list[float]]:
    """Targets and measured lengths of the Python PID driving a winch-like plant (45 mm/s at 0.7 PWM,
    sensor noise, target steps up and down, a spell inside the deadband), and the PID's outputs."""
    gen = torch.Generator().manual_seed(seed)
    pid = TendonPid(cfg, 1, dt, dtype=torch.float32)
    assert pid.period_steps == 1
    length, targets, meas, outs = 150.0, [], [], []
    schedule = [(0, 200.0), (400, 120.0), (800, 121.0), (900, 240.0), (1400, 100.0), (1900, 180.0)]
    for k in range(n):
        target = [t for start, t in schedule if k >= start][-1]
        m = float(torch.tensor(length + float(0.3 * torch.randn(1, generator=gen)), dtype=torch.float32))
        u = float(pid.update(torch.tensor([[target] * 6], dtype=torch.float32),
                             torch.tensor([[m] * 6], dtype=torch.float32))[0, 0])
        targets.append(target)
        meas.append(m)
        outs.append(u)
        length += u / 0.7 * 45.0 * dt
    return targets, meas, outs


def test_python_pid_matches_the_firmware_pid_on_closed_loop_traces():
    pid = load_robot("open_source_platform").pid
    cfg = PidConfig.from_dict(pid)
    dt = 1.0 / cfg.loop_hz
    floor_hit = False
    for seed in (0, 1, 2):
        targets, meas, outs = _closed_loop_trace(cfg, dt, 2300, seed)
        lines = [f"{pid['kp_per_mm']} {pid['ki_per_mm_s']} {pid['kd_per_mm_per_s']} {pid['max_pwm']} "
                 f"{pid['min_pwm']} {pid['deadband_mm']} {pid['d_tau_s']} {dt}"]
        lines += [f"{t:.9g} {m:.9g}" for t, m in zip(targets, meas, strict=True)]
        out = subprocess.run([str(TOOL)], input="\n".join(lines) + "\n", capture_output=True, text=True,
                             check=True, timeout=30)
        fw = [float(x) for x in out.stdout.split()]
        assert len(fw) == len(outs)
        worst = max(abs(a - b) for a, b in zip(fw, outs, strict=True))
        assert worst < 1e-5, f"seed {seed}: largest output difference {worst:.3g} (PWM fraction)"
        # each trace exercised saturation both ways and the deadband
        assert max(outs) == pytest.approx(cfg.max_pwm) and min(outs) == pytest.approx(-cfg.max_pwm)
        assert outs.count(0.0) > 10
        floor_hit |= any(0 < abs(u) <= cfg.min_pwm + 1e-7 for u in outs)
    assert floor_hit  # and the stiction floor, in one of them at least


def test_pid_trace_names_a_bad_line():
    out = subprocess.run([str(TOOL)], input="defaults 0.005\n200 abc\n", capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "line 2" in out.stderr
