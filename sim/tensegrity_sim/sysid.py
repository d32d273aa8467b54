"""System identification: whole-trajectory rollouts from the measured start under the recorded
target shapes, loss at the end of each gait cycle, Adam with parameter bounds, batched over runs.

The loss is the mean squared end-cap position error (m^2) at every frame that ends a gait cycle.
Parameters are optimised in box-normalised coordinates z = (x - lo) / (hi - lo), clipped to [0, 1]
after each Adam step (projected Adam), so one learning rate suits all of them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import face_from_cap_heights, gait_targets_mm

from tensegrity_sim.controller import PidConfig, TendonPid, motor_commands
from tensegrity_sim.dataset import Run
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import equilibrium_rest, state_from_caps
from tensegrity_sim.terrain import Terrain

#: Bounds: robot_3bar.json identified_contact_parameters.sysid_ranges, plus tendon ranges of ours.
BOUNDS: dict[str, tuple[float, float]] = {
    "friction": (0.2, 1.3), "restitution": (-1.0, 1.0), "baumgarte": (0.0, 1.0), "friction_damping": (0.5, 1.0),
    "stiffness_actuated": (1e4, 2e5), "stiffness_passive": (100.0, 2000.0),
    "damping_actuated": (10.0, 2000.0), "damping_passive": (10.0, 2000.0),
}


def _schedule(runs: list[Run], dt: float, model: RobotModel, checkpoints: str = "cycle"):
    """Targets per sim step (N, B, 6) mm and checkpoints [(sim step, run, frame)]: the frames that
    end a gait cycle ('cycle', the paper's loss) or every frame ('frames')."""
    horizon = max(float(r.times[-1] - r.times[0]) for r in runs)
    n = int(math.ceil(horizon / dt - 1e-9))
    targets = torch.zeros(n, len(runs), 6, dtype=model.dtype)
    checks = []
    for b, r in enumerate(runs):
        t_rel = r.times - r.times[0]
        idx = np.clip(np.searchsorted(t_rel, np.arange(n) * dt, side="right") - 1, 0, len(t_rel) - 1)
        targets[:, b] = torch.as_tensor(r.targets_mm[idx], dtype=model.dtype)
        for f in (r.cycle_ends() if checkpoints == "cycle" else range(1, len(r.times))):
            k = int(round(t_rel[f] / dt))
            if 0 < k <= n:
                checks.append((k, b, f))
    return targets, sorted(checks)


def start_states(model: RobotModel, params: SimParams, runs: list[Run], start_velocity: str = "diff"):
    """Start states from each run's first frame: velocities by finite difference of the first two
    frames ('diff') or zero ('zero'), actuated rest lengths from the static prestress balance."""
    caps0 = torch.as_tensor(np.stack([r.caps[0] for r in runs]), dtype=model.dtype)
    vel = None
    if start_velocity == "diff":
        dts = torch.as_tensor([r.times[1] - r.times[0] for r in runs], dtype=model.dtype).view(-1, 1, 1)
        vel = (torch.as_tensor(np.stack([r.caps[1] for r in runs]), dtype=model.dtype) - caps0) / dts
    state = state_from_caps(model, caps0, vel_caps=vel)
    return replace(state, rest=equilibrium_rest(model, params, state).detach())


def rollout_loss(model: RobotModel, params: SimParams, runs: list[Run], terrain: Terrain, dt: float,
                 start_velocity: str = "diff", checkpoints: str = "cycle") -> torch.Tensor:
    """Mean squared cap error (m^2) over the checkpoint frames of `runs` (one batch element per run)."""
    targets, checks = _schedule(runs, dt, model, checkpoints)
    if not checks:
        raise InputError("sysid: no gait cycle ends inside the runs (need 'step' to wrap or a last frame)")
    state = start_states(model, params, runs, start_velocity)
    pid = TendonPid(PidConfig.from_dict(model.desc.pid), len(runs), dt, model.dtype)
    recorded = {(b, f): torch.as_tensor(runs[b].caps[f], dtype=model.dtype) for _, b, f in checks}
    errs = []
    ci = 0
    for k in range(1, targets.shape[0] + 1):
        lengths = tendon_lengths(model, state)[:, :6] * 1000.0
        u = pid.update(targets[k - 1], lengths)
        state = step(model, params, state, motor_commands(u, model.dir_flip), terrain, dt)
        while ci < len(checks) and checks[ci][0] == k:
            _, b, f = checks[ci]
            errs.append(((end_caps(model, state)[b] - recorded[(b, f)]) ** 2).mean())
            ci += 1
    return torch.stack(errs).mean()


@dataclass
class SysIdResult:
    names: list[str]
    initial: dict[str, float]
    final: dict[str, float]
    losses: list[float]
    history: list[dict[str, float]]
    best_loss: float = float("nan")
    holdout_loss_initial: float | None = None
    holdout_loss_final: float | None = None
    stages: list[str] | None = None   # per entry of losses: what produced it (robust method)


def identify(model: RobotModel, params: SimParams, runs: list[Run], fit: list[str], terrain: Terrain,
             dt: float, iters: int = 30, lr: float = 0.05, holdout: list[Run] | None = None,
             progress=None, start_velocity: str = "diff", checkpoints: str = "cycle") -> SysIdResult:
    """Projected Adam on `fit` parameters; returns the loss curve and identified values."""
    for name in fit:
        if name not in BOUNDS:
            raise InputError(f"sysid: cannot fit {name!r}; fittable: {', '.join(BOUNDS)}")
    lo = torch.tensor([BOUNDS[n][0] for n in fit], dtype=model.dtype)
    hi = torch.tensor([BOUNDS[n][1] for n in fit], dtype=model.dtype)
    x0 = torch.stack([getattr(params, n).detach().reshape(()) for n in fit])
    z = ((x0 - lo) / (hi - lo)).clamp(0, 1).clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)

    def with_values(x: torch.Tensor) -> SimParams:
        return params.replace(**{n: x[i] for i, n in enumerate(fit)})

    losses, history = [], []
    best = (float("inf"), x0)
    for _ in range(iters):
        opt.zero_grad()
        x = lo + z * (hi - lo)
        loss = rollout_loss(model, with_values(x), runs, terrain, dt, start_velocity, checkpoints)
        loss.backward()
        losses.append(float(loss.detach()))
        history.append({n: float(x[i].detach()) for i, n in enumerate(fit)})
        if float(loss.detach()) < best[0]:
            best = (float(loss.detach()), x.detach().clone())
        opt.step()
        with torch.no_grad():
            z.clamp_(0, 1)
        if progress is not None:
            progress(float(loss.detach()))
    with torch.no_grad():
        x = lo + z * (hi - lo)
        final_loss = float(rollout_loss(model, with_values(x), runs, terrain, dt, start_velocity, checkpoints))
        losses.append(final_loss)
        history.append({n: float(x[i]) for i, n in enumerate(fit)})
        if final_loss > best[0]:  # keep the best iterate (contact losses are not convex)
            final_loss, x = best
        res = SysIdResult(fit, {n: float(x0[i]) for i, n in enumerate(fit)},
                          {n: float(x[i]) for i, n in enumerate(fit)}, losses, history, final_loss)
        if holdout:
            res.holdout_loss_initial = float(rollout_loss(model, params, holdout, terrain, dt, start_velocity, checkpoints))
            res.holdout_loss_final = float(rollout_loss(model, with_values(x), holdout, terrain, dt, start_velocity, checkpoints))
    return res


def synthetic_runs(model: RobotModel, hidden: SimParams, starts, primitives: list[str], terrain: Terrain,
                   dt: float, frame_dt: float = 0.1, name: str = "synthetic") -> list[Run]:
    """Record runs (frames every frame_dt s) of `primitives` from each start state, with `hidden` params.

    starts: a State of B start states; run b executes primitives[b % len(primitives)]. The recorded
    target/step come from the gait sequencer, exactly as a strut would log them.
    """
    runs = []
    with torch.no_grad():
        for b in range(starts.batch):
            s0 = starts.index(slice(b, b + 1))
            prim = primitives[b % len(primitives)]
            face = face_from_cap_heights(end_caps(model, s0)[0, :, 2].tolist())
            tg = torch.tensor([gait_targets_mm(prim, face)], dtype=model.dtype)
            tol = torch.tensor(strut_tolerances_mm(prim, face), dtype=model.dtype)
            every = max(1, round(frame_dt / dt))
            res = run_gait(model, hidden, s0, tg, tol, terrain, dt, settle_s=0.5, record_every=1)
            caps = torch.cat((end_caps(model, s0).unsqueeze(0), res.caps))[:: every, 0]
            times = np.arange(caps.shape[0]) * every * dt
            steps = _replay_steps(model, torch.cat((end_caps(model, s0).unsqueeze(0), res.caps))[:, 0], tg[0], tol)
            steps = steps[:: every]
            targets = tg[0][torch.as_tensor(np.minimum(steps, tg.shape[1] - 1))].numpy()
            steps = np.where(steps >= tg.shape[1], tg.shape[1] - 1, steps)
            runs.append(Run(f"{name}_{b:02d}_{prim}", model.desc.platform, times, caps.numpy(), targets, steps,
                            camera="synthetic (simulator)", terrain=terrain.describe(),
                            notes=f"hidden parameters {hidden.as_dict()}"))
    return runs


def _replay_steps(model, caps_seq, targets, tol) -> np.ndarray:
    """Step index per recorded sample, re-derived from the sampled lengths like the sequencer does."""
    steps, k = [], 0
    for c in caps_seq:
        lengths = tendon_lengths(model, c.unsqueeze(0))[0, :6] * 1000
        if k < targets.shape[0] and bool(((targets[k] - lengths).abs() <= tol).all()):
            k += 1
        steps.append(k)
    return np.asarray(steps)


def drop_runs(model: RobotModel, hidden: SimParams, rests: list, heights_m: list[float], terrain: Terrain,
              dt: float, seconds: float = 0.4) -> list[Run]:
    """Synthetic drop tests: each rest shape lifted by a height, released at rest with the motors
    holding the rest shape, recorded every step. The start is rebuilt from the first frame exactly
    as `rollout_loss` rebuilds it, so the hidden parameters reproduce the runs exactly."""
    runs = []
    rest_mm = np.asarray(gait_targets_mm("roll_100_100")[-1])
    n = int(round(seconds / dt))
    with torch.no_grad():
        for b, h in enumerate(heights_m):
            caps0 = (end_caps(model, rests[b % len(rests)])[0] + torch.tensor([0.0, 0.0, h], dtype=model.dtype))
            seed = Run("seed", model.desc.platform, np.array([0.0, dt]), np.stack([caps0.numpy()] * 2),
                       np.tile(rest_mm, (2, 1)), np.zeros(2, dtype=int))
            state = start_states(model, hidden, [seed], "zero")
            pid = TendonPid(PidConfig.from_dict(model.desc.pid), 1, dt, model.dtype)
            target = torch.as_tensor(rest_mm, dtype=model.dtype).view(1, 6)
            frames = [caps0.numpy()]
            for _ in range(n):
                lengths = tendon_lengths(model, state)[:, :6] * 1000.0
                state = step(model, hidden, state, motor_commands(pid.update(target, lengths), model.dir_flip),
                             terrain, dt)
                frames.append(end_caps(model, state)[0].numpy())
            runs.append(Run(f"drop_{b:02d}_{1000 * h:.0f}mm", model.desc.platform, np.arange(n + 1) * dt,
                            np.stack(frames), np.tile(rest_mm, (n + 1, 1)), np.zeros(n + 1, dtype=int),
                            camera="synthetic (simulator)", terrain=terrain.describe(),
                            notes=f"drop test; hidden parameters {hidden.as_dict()}"))
    return runs


def throw_runs(model: RobotModel, hidden: SimParams, rests: list, heights_m: list[float],
               velocities_mps: list[tuple[float, float]], terrain: Terrain, dt: float,
               seconds: float = 0.4) -> list[Run]:
    """Synthetic throws: each rest shape lifted by a height and released moving horizontally at
    (vx, vy) m/s, motors holding the rest shape, recorded every step. Landing with a horizontal speed
    makes the caps slide, so the runs carry friction (drops alone do not: a robot dropped straight
    down never slides, and mu only enters the loss through contact-set switches).

    Replay them with start_velocity='diff': frame 1 is written as caps0 + v dt (the velocity the
    replay reads off the first two frames), every later frame k is the state after k steps. With the
    hidden parameters the replay then matches every frame after the first exactly; frame 1 is off by
    the first step's free fall, g dt^2 (1 mm at dt = 0.01 s), the same for every parameter value
    while the robot starts in the air. Runs are named throw_..., or drop_... when released at rest.
    """
    if len(velocities_mps) != len(heights_m):
        raise InputError(f"throw_runs: {len(heights_m)} heights but {len(velocities_mps)} velocities")
    runs = []
    rest_mm = np.asarray(gait_targets_mm("roll_100_100")[-1])
    n = int(round(seconds / dt))
    with torch.no_grad():
        for b, (h, (vx, vy)) in enumerate(zip(heights_m, velocities_mps, strict=True)):
            caps0 = end_caps(model, rests[b % len(rests)])[0] + torch.tensor([0.0, 0.0, h], dtype=model.dtype)
            caps1 = caps0 + dt * torch.tensor([vx, vy, 0.0], dtype=model.dtype)
            seed = Run("seed", model.desc.platform, np.array([0.0, dt]), np.stack([caps0.numpy(), caps1.numpy()]),
                       np.tile(rest_mm, (2, 1)), np.zeros(2, dtype=int))
            state = start_states(model, hidden, [seed], "diff")
            pid = TendonPid(PidConfig.from_dict(model.desc.pid), 1, dt, model.dtype)
            target = torch.as_tensor(rest_mm, dtype=model.dtype).view(1, 6)
            frames = [caps0.numpy(), caps1.numpy()]
            for k in range(n):
                lengths = tendon_lengths(model, state)[:, :6] * 1000.0
                state = step(model, hidden, state, motor_commands(pid.update(target, lengths), model.dir_flip),
                             terrain, dt)
                if k >= 1:
                    frames.append(end_caps(model, state)[0].numpy())
            label = f"throw_{b:02d}_{1000 * h:.0f}mm_{vx:+.2f}_{vy:+.2f}mps" if (vx or vy) else f"drop_{b:02d}_{1000 * h:.0f}mm"
            runs.append(Run(label, model.desc.platform,
                            np.arange(n + 1) * dt, np.stack(frames), np.tile(rest_mm, (n + 1, 1)),
                            np.zeros(n + 1, dtype=int), camera="synthetic (simulator)", terrain=terrain.describe(),
                            notes=f"throw test; hidden parameters {hidden.as_dict()}"))
    return runs


#: Horizontal release velocities (m/s) of `identification_runs`' four throws.
IDENTIFICATION_THROWS_MPS = [(0.4, 0.0), (0.0, -0.4), (-0.3, 0.3), (-0.2, -0.35)]


def identification_runs(model: RobotModel, hidden: SimParams, rests: list, terrain: Terrain,
                        dt: float) -> tuple[list[Run], list[Run]]:
    """The synthetic identification set of tests/python/sim/test_sysid_robust.py and
    sim/bench/sysid_hidden_sets.py: drops from 2, 3, 4, 5 cm (epsilon, beta) and throws from 1 cm at
    IDENTIFICATION_THROWS_MPS (mu), recorded with `hidden`. Returns (training runs: three drops and
    three throws, held out: the 5 cm drop and the fourth throw)."""
    drops = throw_runs(model, hidden, rests, [0.02, 0.03, 0.04, 0.05], [(0.0, 0.0)] * 4, terrain, dt)
    throws = throw_runs(model, hidden, rests, [0.01] * 4, IDENTIFICATION_THROWS_MPS, terrain, dt)
    return drops[:3] + throws[:3], [drops[3], throws[3]]


def scan(model: RobotModel, params: SimParams, runs: list[Run], name: str, terrain: Terrain, dt: float,
         n: int = 97, start_velocity: str = "diff", checkpoints: str = "frames") -> tuple[float, np.ndarray, np.ndarray]:
    """Loss of `runs` at n values of parameter `name` spread over its bounds, the others held.

    Returns (best value, values (n,), losses (n,)). For friction the loss is rough (every contact
    that switches between sticking and sliding is a step in it) and its basin around the truth is
    only a few hundredths of mu wide, so gradient descent from a distant start stalls; a scan finds
    the basin, Adam then refines every parameter from there.
    """
    if name not in BOUNDS:
        raise InputError(f"sysid: cannot scan {name!r}; scannable: {', '.join(BOUNDS)}")
    values = np.linspace(*BOUNDS[name], n)
    with torch.no_grad():
        losses = np.array([float(rollout_loss(model, params.replace(**{name: model.tensor(v)}), runs, terrain, dt,
                                              start_velocity, checkpoints)) for v in values])
    return float(values[int(np.argmin(losses))]), values, losses
