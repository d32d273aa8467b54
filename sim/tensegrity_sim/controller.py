"""Tendon PID with the firmware's semantics, batched in torch.

The strut firmware runs, per driven tendon at a fixed LOOP_HZ: error e = target - length (mm);
integral += KI e Ts, clamped to +-integral_limit; derivative on measurement (no kick when the
target jumps); u = KP e + integral - KD d(length)/dt, clamped to +-MAX_PWM; |e| <= DEADBAND_MM
gives u = 0; a non-zero |u| is raised to MIN_PWM. Gains are per mm as the protocol's CONFIG
parameters (KP PWM fraction per mm, KI per mm s, KD per mm/s). u > 0 lengthens the tendon; the
firmware multiplies by DIR_FLIP before driving the motor, and so does `motor_commands`.
Between loop ticks the output is held (zero-order hold), as on the board.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class PidConfig:
    kp_per_mm: float
    ki_per_mm_s: float
    kd_per_mm_per_s: float
    loop_hz: float
    deadband_mm: float
    min_pwm: float
    max_pwm: float
    integral_limit_pwm: float

    @staticmethod
    def from_dict(d: dict) -> PidConfig:
        return PidConfig(float(d["kp_per_mm"]), float(d["ki_per_mm_s"]), float(d["kd_per_mm_per_s"]),
                         float(d["loop_hz"]), float(d["deadband_mm"]), float(d["min_pwm"]),
                         float(d["max_pwm"]), float(d.get("integral_limit_pwm", d["max_pwm"])))


class TendonPid:
    """Six tendon PIDs per robot for a batch; call `update` once per simulator step of dt seconds."""

    def __init__(self, config: PidConfig, batch: int, dt: float, dtype: torch.dtype = torch.float64,
                 device: str | torch.device = "cpu") -> None:
        self.cfg = config
        self.period_steps = max(1, round(1.0 / (config.loop_hz * dt)))
        self.ts = self.period_steps * dt
        z = torch.zeros(batch, 6, dtype=dtype, device=device)
        self.integral, self.prev, self.out = z, z.clone(), z.clone()
        self.first = True
        self.ticks = 0

    def update(self, target_mm: torch.Tensor, length_mm: torch.Tensor) -> torch.Tensor:
        """Logical outputs u (B,6) in [-max_pwm, max_pwm] (u > 0 lengthens) for this step."""
        tick = self.ticks % self.period_steps == 0
        self.ticks += 1
        if not tick:
            return self.out
        c = self.cfg
        if self.first:
            self.prev = length_mm
            self.first = False
        err = target_mm - length_mm
        self.integral = (self.integral + c.ki_per_mm_s * err * self.ts).clamp(-c.integral_limit_pwm,
                                                                             c.integral_limit_pwm)
        deriv = (length_mm - self.prev) / self.ts
        self.prev = length_mm
        u = (c.kp_per_mm * err + self.integral - c.kd_per_mm_per_s * deriv).clamp(-c.max_pwm, c.max_pwm)
        if c.deadband_mm > 0:
            u = torch.where(err.abs() <= c.deadband_mm, torch.zeros_like(u), u)
        if c.min_pwm > 0:
            u = torch.where(u != 0, torch.sign(u) * torch.clamp(u.abs(), min=c.min_pwm), u)
        self.out = u
        return u


def motor_commands(u: torch.Tensor, dir_flip: torch.Tensor) -> torch.Tensor:
    """Motor-driver commands (B,6) from logical outputs: the firmware's DIR_FLIP applied."""
    return u * dir_flip
