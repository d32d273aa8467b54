"""Closed-loop gait execution: tendon PIDs track a primitive's target shapes, step by step, in a batch.

A target shape is held until every actuated tendon is within its tolerance (the firmware's
STEP_REACHED / STEP_ADVANCE cycle), or until `step_timeout_s`; after the last shape the robot
holds it for `settle_s` so the end pose is a rest pose.

The motors are driven as the strut drives them (`controller.FirmwareTendonControl`): the PID with
the slack rule. A slack-held tendon (paid out at full command without getting longer) brakes and
counts as within tolerance until a new shape changes its target or it gets longer than target +
tolerance; a tendon that winds in at full command without moving for stall_ms faults as the strut
would (MOTOR_STALL): its motor stops for the rest of the rollout, which goes on, and the sample is
reported `faulted` (the strut would have aborted the primitive).
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

from tensegrity_sim.controller import FirmwareTendonControl, PidConfig, motor_commands
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.terrain import Terrain


@dataclass
class GaitResult:
    """Outcome per batch element: final state, time the last shape was reached (s, nan if never),
    whether any step timed out, the highest cap-centre height seen (m), and optional cap samples
    (T, B, 6, 3) every `record_every` steps with their times (T,), `step_times_s` (B,S) when each
    shape was reached (s from the start; nan if never). With the firmware's controller also: `faulted` (B,) whether a motor faulted on a stall, `faulted_tendons` (B,6) which, and
    `slack_holds` (B,6) how many times each tendon was slack-held (None from other controllers).
    `length_range_mm` (B,9,2): the shortest and longest length each of the nine sensed tendons had
    (what its strain sensor read; the strut faults SENSOR_RANGE outside its sensor range)."""

    state: State
    done_time_s: torch.Tensor
    timed_out: torch.Tensor
    max_cap_height_m: torch.Tensor
    caps: torch.Tensor | None
    times_s: torch.Tensor | None
    step_times_s: torch.Tensor | None = None
    faulted: torch.Tensor | None = None
    faulted_tendons: torch.Tensor | None = None
    slack_holds: torch.Tensor | None = None
    length_range_mm: torch.Tensor | None = None


def run_gait(model: RobotModel, params: SimParams, state: State, targets_mm: torch.Tensor,
             tol_mm: torch.Tensor, terrain: Terrain, dt: float, settle_s: float = 1.0,
             step_timeout_s: float = 8.0, max_time_s: float = 40.0, record_every: int = 0,
             progress=None, slack_rule: bool = True) -> GaitResult:
    """Run target shapes (B,S,6) mm with tolerances (B,6) or (6,) mm from `state` until all are done.

    Returns a GaitResult; `progress` (optional callable(n_steps)) is called once per sim step.
    slack_rule False drives the PID alone (the firmware before the slack rule; for ablations).
    """
    b, n_shapes = targets_mm.shape[0], targets_mm.shape[1]
    dev, dtype = model.device, model.dtype
    ctrl = FirmwareTendonControl(PidConfig.from_dict(model.desc.pid), b, dt, dtype, dev, slack_rule=slack_rule)
    idx = torch.zeros(b, dtype=torch.long, device=dev)
    since = torch.zeros(b, dtype=dtype, device=dev)
    done_time = torch.full((b,), float("nan"), dtype=dtype, device=dev)
    timed_out = torch.zeros(b, dtype=torch.bool, device=dev)
    step_times = torch.full((b, n_shapes), float("nan"), dtype=dtype, device=dev)
    shape_no = torch.arange(n_shapes, device=dev)
    tol = tol_mm.expand(b, 6)
    ar = torch.arange(b, device=dev)
    caps = end_caps(model, state)
    max_h = caps[..., 2].amax(-1)
    rec, times = [], []
    t, n = 0.0, 0
    lo_mm = hi_mm = None
    while True:
        all_mm = tendon_lengths(model, state) * 1000.0
        lo_mm = all_mm.clone() if lo_mm is None else torch.minimum(lo_mm, all_mm)
        hi_mm = all_mm.clone() if hi_mm is None else torch.maximum(hi_mm, all_mm)
        lengths = all_mm[:, :6]
        target = targets_mm[ar, idx.clamp(max=n_shapes - 1)]
        # A slack-held tendon counts as arrived, on the target it was held at (a new step's target
        # releases it at the next PID tick; the firmware's sequencer skips it on a step's first update).
        held = ctrl.held & (target == ctrl.rule.held_target)
        within = ((target - lengths).abs() <= tol) | held
        running = idx < n_shapes
        reached = running & (within.all(-1) | (since >= step_timeout_s))
        timed_out = timed_out | (reached & ~within.all(-1))
        step_times = torch.where(reached.unsqueeze(-1) & (shape_no == idx.unsqueeze(-1)), t, step_times)
        idx = idx + reached.long()
        since = torch.where(reached, torch.zeros_like(since), since + dt)
        finished_now = reached & (idx == n_shapes)
        done_time = torch.where(finished_now, torch.full_like(done_time, t), done_time)
        target = targets_mm[ar, idx.clamp(max=n_shapes - 1)]
        all_done = bool((idx == n_shapes).all())
        if all_done and float(torch.nan_to_num(done_time, nan=t).amax()) + settle_s <= t + 1e-9:
            break
        if t >= max_time_s:
            break
        u = ctrl.update(target, lengths, tol)
        state = step(model, params, state, motor_commands(u, model.dir_flip), terrain, dt)
        caps = end_caps(model, state)
        max_h = torch.maximum(max_h, caps[..., 2].amax(-1))
        t += dt
        n += 1
        if record_every and n % record_every == 0:
            rec.append(caps.detach().clone())
            times.append(t)
        if progress is not None:
            progress(1)
    timed_out = timed_out | (idx < n_shapes)
    return GaitResult(state, done_time, timed_out, max_h,
                      torch.stack(rec) if rec else None,
                      torch.tensor(times, dtype=dtype) if times else None, step_times,
                      ctrl.faulted.any(-1), ctrl.faulted.clone(), ctrl.rule.holds.clone(),
                      torch.stack([lo_mm, hi_mm], dim=-1))
