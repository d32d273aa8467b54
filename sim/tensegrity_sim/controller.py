"""The strut's tendon control, batched in torch: its PID and its slack rule.

`TendonPid` is firmware/core/pid.cpp term by term, per driven tendon at the strut's LOOP_HZ (at most
once per simulator step): e = target - length (mm); derivative on measurement (no kick when the
target jumps), low-pass filtered with time constant d_tau_s; conditional integration (KI e Ts is
added unless the output is saturated in the error's direction, or |e| is inside the deadband), the
integral clamped to +-MAX_PWM; u = KP e + integral - KD d_filt, clamped to +-MAX_PWM; |e| <=
DEADBAND_MM gives u = 0; a non-zero |u| is raised to MIN_PWM. Gains are per mm as the protocol's
CONFIG parameters (KP PWM fraction per mm, KI per mm s, KD per mm/s). u > 0 lengthens the tendon;
the firmware multiplies by DIR_FLIP before driving the motor, and so does `motor_commands`.
Between loop ticks the output is held (zero-order hold), as on the board. Targets are clamped to
[LEN_MIN, LEN_MAX] and an output driving a tendon further past a limit is 0 (failsafe.h
limit_target / limit_output). tests/python/sim/test_pid_mirror.py runs the strut's own code on the
same trace (`tg-pid-trace`) and compares.

`SlackRule` is the strut's slack rule and stall fault (firmware/core/failsafe.h), evaluated at the
PID's ticks on the measured lengths; `FirmwareTendonControl` is the PID with that rule in front of
the motors, i.e. what `rollout.run_gait` drives. The rule, per driven tendon (lengths in mm, t in ms):

* SLACK: while u >= SLACK_FULL_FRACTION x max_pwm (paying out at nearly full command) the length is
  anchored when watching starts and whenever it moved more than SLACK_MIN_MM from the anchor; once
  t - t_anchor >= SLACK_MS on SLACK_CONFIRM_SAMPLES ticks in a row the tendon is slack-held: u = 0,
  PID reset, and it counts as arrived for STEP_REACHED. A tick below full command resets the watch.
  A held tendon is released (fresh PID and detectors) when its target changes or when its length
  exceeds target + tolerance (winding in is always allowed).
* STALL: while u <= -SLACK_FULL_FRACTION x max_pwm (winding in at nearly full command) and the length
  moved less than SLACK_MIN_MM for stall_ms (600 ms), on 3 ticks in a row, the motor faults
  (MOTOR_STALL on the strut): it stops for good (u = 0) and the tendon stays `faulted`.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class PidConfig:
    """The strut's PID settings (firmware/core/pid.h PidSettings; the robot files hold the strut's
    config_defaults, which tests/python/sim/test_pid_mirror.py checks against `tg-pid-trace --defaults`),
    plus its hard length limits (LEN_MIN / LEN_MAX)."""

    kp_per_mm: float
    ki_per_mm_s: float
    kd_per_mm_per_s: float
    loop_hz: float
    deadband_mm: float
    min_pwm: float
    max_pwm: float
    d_tau_s: float
    len_min_mm: float
    len_max_mm: float
    stall_ms: float

    @staticmethod
    def from_dict(d: dict) -> PidConfig:
        return PidConfig(float(d["kp_per_mm"]), float(d["ki_per_mm_s"]), float(d["kd_per_mm_per_s"]),
                         float(d["loop_hz"]), float(d["deadband_mm"]), float(d["min_pwm"]),
                         float(d["max_pwm"]), float(d["d_tau_s"]), float(d["len_min_mm"]), float(d["len_max_mm"]),
                         float(d["stall_ms"]))


class TendonPid:
    """Six tendon PIDs per robot for a batch; call `update` once per simulator step of dt seconds.

    Ticks every round(1 / (loop_hz dt)) steps (at least every step: at dt = 0.01 s the strut's 200 Hz
    loop runs at 100 Hz here; the gains are per second, so only the sampling differs)."""

    def __init__(self, config: PidConfig, batch: int, dt: float, dtype: torch.dtype = torch.float64,
                 device: str | torch.device = "cpu") -> None:
        self.cfg = config
        self.period_steps = max(1, round(1.0 / (config.loop_hz * dt)))
        self.ts = self.period_steps * dt
        # the derivative filter's coefficient, computed in the tensor's precision as pid.cpp does in float
        ts = torch.tensor(self.ts, dtype=dtype)
        self.alpha = float(ts / (torch.tensor(config.d_tau_s, dtype=dtype) + ts)) if config.d_tau_s > 0 else 1.0
        z = torch.zeros(batch, 6, dtype=dtype, device=device)
        self.integral, self.prev, self.d_filt, self.out = z, z.clone(), z.clone(), z.clone()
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
        # Term by term and in pid.cpp's order, so a float32 batch gives the strut's float outputs.
        e = target_mm - length_mm
        d_meas = (length_mm - self.prev) / self.ts
        self.prev = length_mm
        self.d_filt = self.d_filt + self.alpha * (d_meas - self.d_filt)
        p = c.kp_per_mm * e
        d = -c.kd_per_mm_per_s * self.d_filt
        step_i = c.ki_per_mm_s * e * self.ts
        u_try = p + self.integral + step_i + d
        # conditional integration: not further into saturation; nothing inside the deadband
        outside = e.abs() > c.deadband_mm
        winding_up = ((u_try > c.max_pwm) & (e > 0)) | ((u_try < -c.max_pwm) & (e < 0))
        self.integral = torch.where(outside & ~winding_up,
                                    (self.integral + step_i).clamp(-c.max_pwm, c.max_pwm), self.integral)
        u = (p + self.integral + d).clamp(-c.max_pwm, c.max_pwm)
        if c.min_pwm > 0:
            u = torch.where((u > 0) & (u < c.min_pwm), torch.full_like(u, c.min_pwm), u)
            u = torch.where((u < 0) & (u > -c.min_pwm), torch.full_like(u, -c.min_pwm), u)
        u = torch.where(outside, u, torch.zeros_like(u))
        self.out = u
        return u

    @property
    def next_is_tick(self) -> bool:
        """Whether the next `update` call is a loop tick (computes a new output)."""
        return self.ticks % self.period_steps == 0

    def reset(self, mask: torch.Tensor, length_mm: torch.Tensor) -> None:
        """Bumpless restart of the PIDs where `mask` (B,6) is True: integral 0, derivative 0 at
        `length_mm` (B,6), output 0 until the next tick (the firmware's TendonPid::reset). Any state
        the PID gains (e.g. a derivative filter) must be reset here too: the slack rule relies on it."""
        zero = torch.zeros_like(self.integral)
        self.integral = torch.where(mask, zero, self.integral)
        self.d_filt = torch.where(mask, zero, self.d_filt)
        prev = self.prev if not self.first else length_mm
        self.prev = torch.where(mask, length_mm, prev)
        self.out = torch.where(mask, zero, self.out)


# The slack rule's constants, in one place: the same numbers as the strut firmware's
# (firmware/core/failsafe.h: StillAtFull::kFullFraction, kMinMoveMm, kConfirmSamples and
# SlackDetector::kSlackMs; stall_ms is the CONFIG parameter STALL_MS, default 600 ms in
# firmware/core/config.cpp). Change them there too: tests/python/sim/test_slack_rule.py pipes the same
# traces through this mirror and the firmware's TendonGuard (tg-slack-trace) and compares.
SLACK_FULL_FRACTION = 0.9     # |u| >= this x max_pwm counts as (nearly) full command
SLACK_MIN_MM = 2.0            # a length that moved more than this from the anchor re-anchors the watch
SLACK_MS = 300.0              # paying out this long without moving: slack-held
SLACK_CONFIRM_SAMPLES = 3     # consecutive ticks past the time limit that confirm slack or stall
DEFAULT_STALL_MS = 600.0      # winding in this long without moving: MOTOR_STALL fault

#: Per-tendon states of `SlackRule.step`, as the firmware's host tool tg-slack-trace prints them.
RUN, SLACK, STALL = 0, 1, 2
STATE_NAMES = ("run", "slack", "stall")


class _Watch:
    """One no-motion watch per element (the StallDetector's logic): anchored length and time, and
    the count of consecutive ticks past the limit."""

    def __init__(self, like: torch.Tensor) -> None:
        self.active = torch.zeros_like(like, dtype=torch.bool)
        self.anchor_mm = torch.zeros_like(like)
        self.anchor_ms = torch.zeros_like(like)
        self.over = torch.zeros_like(like, dtype=torch.long)

    def reset(self, mask: torch.Tensor) -> None:
        self.active = self.active & ~mask
        self.over = torch.where(mask, torch.zeros_like(self.over), self.over)

    def update(self, full: torch.Tensor, length_mm: torch.Tensor, t_ms: torch.Tensor,
               limit_ms: float) -> torch.Tensor:
        """One tick; returns where the watch confirms no motion for `limit_ms` (bool, like full)."""
        self.reset(~full)
        moved = (length_mm - self.anchor_mm).abs()
        anchor = full & (~self.active | (moved > SLACK_MIN_MM))
        self.active = self.active | anchor
        self.anchor_mm = torch.where(anchor, length_mm, self.anchor_mm)
        self.anchor_ms = torch.where(anchor, t_ms, self.anchor_ms)
        past = full & ~anchor & (t_ms - self.anchor_ms >= limit_ms)
        counting = full & ~anchor
        self.over = torch.where(counting & past, (self.over + 1).clamp(max=SLACK_CONFIRM_SAMPLES),
                                torch.where(counting, torch.zeros_like(self.over), self.over))
        self.over = torch.where(anchor, torch.zeros_like(self.over), self.over)
        return counting & past & (self.over >= SLACK_CONFIRM_SAMPLES)


class SlackRule:
    """The strut's slack rule and stall fault for a batch of tendons (any shape, e.g. (B,6)).

    Call `step` once per control tick with the PID output u (u > 0 lengthens), the measured length,
    the current target and tolerance (mm) and the tick time (ms); it returns the state per tendon
    (RUN, SLACK, STALL) and the output to drive. `held` and `faulted` persist between ticks.
    """

    def __init__(self, like: torch.Tensor, max_pwm: float, stall_ms: float = DEFAULT_STALL_MS) -> None:
        self.full = SLACK_FULL_FRACTION * float(max_pwm)
        self.stall_ms = float(stall_ms)
        self.held = torch.zeros_like(like, dtype=torch.bool)
        self.held_target = torch.zeros_like(like)
        self.faulted = torch.zeros_like(like, dtype=torch.bool)
        self.slack_watch = _Watch(like)
        self.stall_watch = _Watch(like)
        self.holds = torch.zeros_like(like, dtype=torch.long)   # times each tendon became slack-held

    def releases(self, length_mm: torch.Tensor, target_mm: torch.Tensor, tol_mm: torch.Tensor) -> torch.Tensor:
        """Where a held tendon is released this tick: its target changed, or it is longer than
        target + tolerance."""
        return self.held & ((target_mm != self.held_target) | (length_mm > target_mm + tol_mm))

    def step(self, u: torch.Tensor, length_mm: torch.Tensor, target_mm: torch.Tensor, tol_mm: torch.Tensor,
             t_ms: torch.Tensor | float) -> tuple[torch.Tensor, torch.Tensor]:
        """One tick: (state (long, RUN/SLACK/STALL), output u to drive) per tendon."""
        t = torch.as_tensor(t_ms, dtype=length_mm.dtype, device=length_mm.device).expand_as(length_mm)
        target_mm = target_mm.expand_as(length_mm)
        tol_mm = torch.as_tensor(tol_mm, dtype=length_mm.dtype, device=length_mm.device).expand_as(length_mm)
        released = self.releases(length_mm, target_mm, tol_mm)
        self.held = self.held & ~released
        fresh = released | self.faulted | self.held
        self.slack_watch.reset(fresh)
        self.stall_watch.reset(fresh)
        live = ~self.held & ~self.faulted
        u = torch.where(live, u, torch.zeros_like(u))
        slack = self.slack_watch.update(live & (u >= self.full), length_mm, t, SLACK_MS)
        stall = self.stall_watch.update(live & (u <= -self.full), length_mm, t, self.stall_ms)
        self.held = self.held | slack
        self.held_target = torch.where(slack, target_mm, self.held_target)
        self.holds = self.holds + slack.long()
        self.faulted = self.faulted | stall
        if bool(slack.any()):
            self.slack_watch.reset(slack)
        if bool(stall.any()):
            self.stall_watch.reset(stall)
        state = torch.where(self.faulted, torch.full_like(self.holds, STALL),
                            torch.where(self.held, torch.full_like(self.holds, SLACK), torch.full_like(self.holds, RUN)))
        out = torch.where(state == RUN, u, torch.zeros_like(u))
        return state, out


class FirmwareTendonControl:
    """The strut's tendon control for a batch: `TendonPid` with `SlackRule` in front of the motors.

    `update(target, length, tol)` once per simulator step returns the logical outputs (B,6). At the
    PID's ticks, as in the strut's tick (firmware/core/strut.cpp): the PID updates, the rule judges
    its output on that tick's lengths at the tick's time, and a held or faulted tendon drives 0 and
    its PID is reset after the update (so a released tendon resumes from a fresh PID: integral 0).
    """

    def __init__(self, config: PidConfig, batch: int, dt: float, dtype: torch.dtype = torch.float64,
                 device: str | torch.device = "cpu", slack_rule: bool = True) -> None:
        """slack_rule False: the PID alone, as the firmware ran before the slack rule (for ablations)."""
        self.slack_rule = slack_rule
        self.pid = TendonPid(config, batch, dt, dtype, device)
        self.rule = SlackRule(torch.zeros(batch, 6, dtype=dtype, device=device), config.max_pwm, config.stall_ms)
        self.n_ticks = 0

    @property
    def held(self) -> torch.Tensor:
        """(B,6) bool: slack-held tendons (they count as within tolerance for STEP_REACHED)."""
        return self.rule.held

    @property
    def faulted(self) -> torch.Tensor:
        """(B,6) bool: tendons whose motor faulted on a stall (stopped from then on)."""
        return self.rule.faulted

    def update(self, target_mm: torch.Tensor, length_mm: torch.Tensor, tol_mm: torch.Tensor) -> torch.Tensor:
        """Logical outputs u (B,6) for this simulator step (held between ticks)."""
        c = self.pid.cfg
        if not self.pid.next_is_tick:
            return self.pid.update(target_mm, length_mm)
        target_mm = target_mm.clamp(c.len_min_mm, c.len_max_mm)
        u = self.pid.update(target_mm, length_mm)
        u = torch.where(((u > 0) & (length_mm >= c.len_max_mm)) | ((u < 0) & (length_mm <= c.len_min_mm)),
                        torch.zeros_like(u), u)
        if not self.slack_rule:
            self.pid.out = u
            return u
        t_ms = round(self.n_ticks * self.pid.ts * 1000.0)   # integer milliseconds, as on the strut
        self.n_ticks += 1
        _, out = self.rule.step(u, length_mm, target_mm, tol_mm, float(t_ms))
        stopped = self.rule.held | self.rule.faulted
        if bool(stopped.any()):
            self.pid.reset(stopped, length_mm)
        self.pid.out = out
        return out


def motor_commands(u: torch.Tensor, dir_flip: torch.Tensor) -> torch.Tensor:
    """Motor-driver commands (B,6) from logical outputs: the firmware's DIR_FLIP applied."""
    return u * dir_flip
