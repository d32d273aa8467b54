"""Gait execution as the authors' simulator runs a primitive (the one that made the published library).

Restated from `run_primitive` (experiments/simulation_runner.py), `PID.update_control_by_target_gait`
(diff_physics_engine/actuation/pid.py), `run_target_gait` (simulators/tensegrity_simulator.py) and
`DCMotor` (actuation/dc_motor.py) of github.com/nchen9191/tensegrity_diff_physics_public, in our
units and sign convention (u > 0 lengthens). Differences from the firmware's STEP_REACHED cycle
(`rollout.run_gait`), each a parameter of `AuthorsGaitConfig`:

* lengths are site to site (the robot file's `site_offset_m`), targets min_length + pos x RANGE with
  min_length 80 mm for rolls, 70 mm (RANGE 120 mm) for cw, 100 mm for ccw;
* a PID on the normalised error e = (L - target) / RANGE, run every simulator step: u = kp e +
  ki sum(e) + kd (e - e_prev), kp 6, ki 0.01, kd 0.5, clipped to +-1 (full motor speed, not the
  firmware's 0.7);
* a tendon is done, and stops (u = 0) for the rest of the step, once |e| < tol (0.1), or it is
  within 1 mm, or its target is 0 and it is below min_length: done latches per tendon;
* a slack tendon (length below its rest length) is never paid out further;
* a step ends when every command is 0 (done or slack), with no time limit in their code (we stop
  a step after `step_timeout_s` and report it as timed out);
* the motor's speed follows the command with a one-step trapezoid (mean of the previous and the
  new speed), so a command acts half in the step it is given.

The firmware's controller is what the base station drives; this one exists to reproduce the
published library's setting (sim/bench/authors_settings.py, docs/sim_validation.md).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import torch
from tensegrity_base.gaits import gait_targets_mm, primitive_info

from tensegrity_sim.model import GRAVITY, RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.rollout import GaitResult
from tensegrity_sim.terrain import Terrain

#: Mean inset (m) of a tendon attachment site from its cap centre, along the tendon, in the authors'
#: robot config (diff_physics_engine/simulators/configs/3_bar_tensegrity_upscaled_v2.json): its nine
#: tendons are 13-17 mm (mean 15.5 mm) shorter site to site than centre to centre.
AUTHORS_SITE_OFFSET_M = 0.00775

#: The gait tables' zero length (mm): a canonical target is 100 + pos x RANGE.
_TABLE_ZERO_MM = 100.0


@dataclass(frozen=True)
class AuthorsGaitConfig:
    """The authors' gait-execution settings (mm, normalised units, seconds)."""

    kp: float = 6.0
    ki: float = 0.01
    kd: float = 0.5
    max_u: float = 1.0
    tol: float = 0.1
    abs_tol_mm: float = 1.0
    #: min_length (mm) per gait; targets are min_length + pos x RANGE.
    min_length_mm: dict = field(default_factory=lambda: {"roll": 80.0, "cw": 70.0, "ccw": 100.0})
    #: RANGE (mm) the authors use for a gait regardless of the primitive's name (cw: 120), else the name's.
    range_override_mm: dict = field(default_factory=lambda: {"cw": 120.0})
    step_timeout_s: float = 20.0
    trapezoid: bool = True
    no_slack_payout: bool = True
    #: False: a tendon that arrived keeps servoing (not the authors' behaviour; for ablations only).
    latch: bool = True
    #: Their simulator's step (s), at which their PID runs. At a finer physics step the controller
    #: still ticks at this period and its command is held in between (their sums and differences of
    #: the error are per control step, so running it every physics step would change its gains).
    control_dt_s: float = 0.01
    #: Gravity (m/s^2) for ablations of the authors' engine, which works in decimetres and grams and
    #: applies gravity as 9.81 in those units, i.e. 0.981 m/s^2 (docs/sim_validation.md, "Their engine's units").
    #: The default is the real value; the validation uses it.
    gravity_mps2: float = GRAVITY


def authors_targets(name: str, face: str, cfg: AuthorsGaitConfig) -> tuple[list[list[float]], list[float]]:
    """(targets (S,6) mm site to site, RANGE (6,) mm) of primitive `name` started on `face`.

    The normalised positions come from the gait tables (`tensegrity_base.gaits`), re-mapped for the
    face as they are there; only min_length and RANGE are the authors'.
    """
    info = primitive_info(name)
    rows = gait_targets_mm(name, face)
    ranges = [r - _TABLE_ZERO_MM for r in rows[-1]]   # the last shape of every gait is all 1
    if any(r <= 0 for r in ranges):
        raise ValueError(f"{name}: the last gait shape is not the all-ones rest shape: {rows[-1]}")
    new_range = cfg.range_override_mm.get(info.gait)
    new_ranges = [new_range if new_range is not None else r for r in ranges]
    lo = cfg.min_length_mm.get(info.gait, _TABLE_ZERO_MM)
    targets = [[lo + (v - _TABLE_ZERO_MM) / r * nr for v, r, nr in zip(row, ranges, new_ranges, strict=True)]
               for row in rows]
    return targets, new_ranges


def run_gait_authors(model: RobotModel, params: SimParams, state: State, targets_mm: torch.Tensor,
                     ranges_mm: torch.Tensor, min_length_mm: torch.Tensor, terrain: Terrain, dt: float,
                     cfg: AuthorsGaitConfig | None = None, settle_s: float = 1.0, max_time_s: float = 60.0,
                     progress=None) -> GaitResult:
    """Run target shapes (B,S,6) mm with RANGE (B,6) mm and min_length (B,) mm the authors' way.

    After the last shape the motors stop and the robot rests for `settle_s`. Returns a GaitResult
    (done_time_s: when the last shape ended; timed_out: a step hit `cfg.step_timeout_s`).
    """
    cfg = cfg or AuthorsGaitConfig()
    b, n_shapes = targets_mm.shape[0], targets_mm.shape[1]
    dev, dtype = model.device, model.dtype
    rng = ranges_mm.clamp(min=1e-3)
    lo = min_length_mm.reshape(b, 1)
    idx = torch.zeros(b, dtype=torch.long, device=dev)
    since = torch.zeros(b, dtype=dtype, device=dev)
    done_time = torch.full((b,), float("nan"), dtype=dtype, device=dev)
    timed_out = torch.zeros(b, dtype=torch.bool, device=dev)
    done = torch.zeros(b, 6, dtype=torch.bool, device=dev)
    cum = torch.zeros(b, 6, dtype=dtype, device=dev)
    last = torch.zeros(b, 6, dtype=dtype, device=dev)
    fresh = torch.ones(b, dtype=torch.bool, device=dev)      # first tick of a step: no derivative
    u_prev = torch.zeros(b, 6, dtype=dtype, device=dev)
    ar = torch.arange(b, device=dev)
    caps = end_caps(model, state)
    max_h = caps[..., 2].amax(-1)
    t = 0.0
    period = max(1, round(cfg.control_dt_s / dt))  # physics steps per control step
    for n in itertools.count():
        if n % period == 0:  # a control tick
            running = idx < n_shapes
            if not bool(running.any()) and float(torch.nan_to_num(done_time, nan=t).amax()) + settle_s <= t + 1e-9:
                break
            if t >= max_time_s:
                break
            u, cmd, done, cum, last, fresh = _control(cfg, model, state, caps, targets_mm, ar, idx, n_shapes,
                                                      rng, lo, done, cum, last, fresh, u_prev, running)
            u_prev = u
        state = step(model, params, state, cmd * model.dir_flip, terrain, dt, gravity=cfg.gravity_mps2)
        caps = end_caps(model, state)
        max_h = torch.maximum(max_h, caps[..., 2].amax(-1))
        t += dt
        since = since + dt
        if progress is not None:
            progress(1)
        if (n + 1) % period:
            continue  # the command is held until the control step ends
        # The end of a control step: a gait step ends once every command is 0 (the authors'
        # `while (controls != 0).any()`).
        step_over = running & ((u == 0).all(-1) | (since >= cfg.step_timeout_s))
        timed_out = timed_out | (step_over & (since >= cfg.step_timeout_s) & ~(u == 0).all(-1))
        idx = idx + step_over.long()
        since = torch.where(step_over, torch.zeros_like(since), since)
        reset = step_over.unsqueeze(-1)
        done = torch.where(reset, torch.zeros_like(done), done)
        cum = torch.where(reset, torch.zeros_like(cum), cum)
        fresh = fresh | step_over
        done_time = torch.where(step_over & (idx == n_shapes), torch.full_like(done_time, t), done_time)
    timed_out = timed_out | (idx < n_shapes)
    return GaitResult(state, done_time, timed_out, max_h, None, None)


def _control(cfg, model, state, caps, targets_mm, ar, idx, n_shapes, rng, lo, done, cum, last, fresh, u_prev,
             running):
    """One tick of the authors' per-tendon PID; returns (u, the command to hold, done, cum, last, fresh)."""
    lengths = tendon_lengths(model, state)[:, :6] * 1000.0
    target = targets_mm[ar, idx.clamp(max=n_shapes - 1)]
    err = (lengths - target) / rng                      # the authors' sign: > 0 means too long
    gait_zero = (target - lo).abs() < 1e-9
    low = (done | (err.abs() < cfg.tol) | ((lengths - target).abs() < cfg.abs_tol_mm)
           | (gait_zero & (lengths < lo)))
    done = low if cfg.latch else torch.zeros_like(low)
    cum = cum + err
    d_err = torch.where(fresh.unsqueeze(-1), torch.zeros_like(err), err - last)
    last, fresh = err, torch.zeros_like(fresh)
    u = torch.where(low, torch.zeros_like(err), cfg.kp * err + cfg.ki * cum + cfg.kd * d_err)
    u = -u.clamp(-cfg.max_u, cfg.max_u)                 # ours: u > 0 lengthens
    if cfg.no_slack_payout:
        u = torch.where((lengths < state.rest[:, :6] * 1000.0) & (u > 0), torch.zeros_like(u), u)
    u = torch.where(running.unsqueeze(-1), u, torch.zeros_like(u))
    cmd = 0.5 * (u_prev + u) if cfg.trapezoid else u
    return u, cmd, done, cum, last, fresh
