"""Robust identification of contact parameters: whole-trajectory rollouts of every run for many
candidate parameter sets at once, a coarse-to-fine grid to initialise, then multi-start projected
Adam on all parameters jointly.

Why not Adam alone from the robot file's values: with this contact model the loss is terraced in
mu, epsilon and beta alike, nearly flat between jumps (each jump a cap switching between sticking
and sliding, or touching and not), and the true basin is only about +-0.005 in mu and beta and
+-0.01 in epsilon wide. Autograd's gradient is right inside a terrace but blind to the jumps, so
Adam from afar stalls; and fitting epsilon and beta with mu held at a wrong value biases them
(drops splay the caps outward a little, so mu enters every run). So:

1. `candidate_losses` rolls the runs out for K parameter sets in one batch (batch element
   k * R + r is candidate k on run r): a grid of hundreds of candidates costs about one rollout.
2. `grid_search`: a full grid over the fitted parameters' bounds, then `zooms` finer grids (a
   third of the spacing each time) around the `keep` best distinct points so far. It initialises
   and, on terraced losses, does most of the work.
3. `identify_multistart`: projected Adam (box-normalised z = (x - lo) / (hi - lo) clipped to
   [0, 1]) from the best distinct grid points and the robot file's values at once; Adam is
   elementwise, so K starts in one (K, P) tensor are K independent Adam runs sharing each rollout.
   The best iterate over all starts and iterations is the answer (never worse than the grid's best
   or the file's values). The learning rate decays (cosine) from `lr` to lr / 20.

Loss: mean squared end-cap error (m^2) over the checkpoint frames of every run (`sysid._schedule`:
the ends of gait cycles, or every frame), the same number `sysid.rollout_loss` gives for one set.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import torch
from tensegrity_base.errors import InputError

from tensegrity_sim.controller import PidConfig, TendonPid, motor_commands
from tensegrity_sim.dataset import Run
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.sysid import BOUNDS, SysIdResult, _schedule, start_states
from tensegrity_sim.terrain import Terrain

#: Parameters the robust fit handles by default (contact parameters, issue 5).
CONTACT = ("friction", "restitution", "baumgarte")


def candidate_losses(model: RobotModel, params: SimParams, values: torch.Tensor, names: list[str],
                     runs: list[Run], terrain: Terrain, dt: float, start_velocity: str = "diff",
                     checkpoints: str = "frames") -> torch.Tensor:
    """Loss (K,) in m^2 of `runs` for K candidate sets: values (K, P) of parameters `names`.

    The other parameters come from `params` (scalars). Differentiable with respect to `values`.
    """
    for n in names:
        if n not in BOUNDS:
            raise InputError(f"sysid: cannot fit {n!r}; fittable: {', '.join(BOUNDS)}")
    k_count, r_count = values.shape[0], len(runs)
    targets, checks = _schedule(runs, dt, model, checkpoints)
    if not checks:
        raise InputError("sysid: no checkpoint frame inside the runs")
    # Start states do not depend on the contact parameters; equilibrium_rest uses the stiffness.
    base = start_states(model, params, runs, start_velocity)
    state = State.cat([base] * k_count)
    per = {n: values[:, i].repeat_interleave(r_count) for i, n in enumerate(names)}
    p = params.replace(**{n: getattr(params, n).expand(k_count * r_count) for n in SimParams.names()
                          if n not in per}, **per)
    recorded = torch.as_tensor(np.stack([runs[b].caps[f] for _, b, f in checks]), dtype=model.dtype)
    targets = targets.repeat(1, k_count, 1)
    pid = TendonPid(PidConfig.from_dict(model.desc.pid), k_count * r_count, dt, model.dtype)
    total = torch.zeros(k_count, dtype=model.dtype)
    ci = 0
    for k in range(1, targets.shape[0] + 1):
        lengths = tendon_lengths(model, state)[:, :6] * 1000.0
        u = pid.update(targets[k - 1], lengths)
        state = step(model, p, state, motor_commands(u, model.dir_flip), terrain, dt)
        lo = ci
        while ci < len(checks) and checks[ci][0] == k:
            ci += 1
        if ci > lo:
            caps = end_caps(model, state).view(k_count, r_count, 6, 3)
            b_idx = torch.tensor([checks[i][1] for i in range(lo, ci)])
            err = ((caps[:, b_idx] - recorded[lo:ci].unsqueeze(0)) ** 2).mean(dim=(-1, -2))   # (K, n)
            total = total + err.sum(dim=1)
        if ci == len(checks):
            break
    return total / len(checks)


def _bounds(names: list[str], dtype) -> tuple[torch.Tensor, torch.Tensor]:
    lo = torch.tensor([BOUNDS[n][0] for n in names], dtype=dtype)
    hi = torch.tensor([BOUNDS[n][1] for n in names], dtype=dtype)
    return lo, hi


def grid_search(model: RobotModel, params: SimParams, runs: list[Run], names: list[str], terrain: Terrain,
                dt: float, points: int = 7, zooms: int = 3, keep: int = 2, start_velocity: str = "diff",
                checkpoints: str = "frames", chunk: int = 512, max_candidates: int = 1000,
                progress=None) -> tuple[np.ndarray, np.ndarray, list[tuple[np.ndarray, float]]]:
    """Coarse-to-fine grid over the bounds of `names`; returns (values (M, P), losses (M,)) of every
    candidate evaluated, best first, and the best (values (P,), loss) after each level.

    Level 0 is a full grid of `points` values per parameter over the bounds; each of `zooms` further
    levels puts a grid of the same size, spanning one cell either side, around each of the `keep`
    best distinct points so far (spacing / (points - 1) * 2 each level). Keeping more than one
    centre matters: the loss is terraced (contacts switch between sticking and sliding, or between
    touching and not), so the best coarse point can sit on a terrace next to the true one.
    `points` is lowered (to 3 at least) so that one grid has at most `max_candidates` points.
    """
    points = min(points, max(3, int(max_candidates ** (1.0 / len(names)) + 1e-9)))
    lo, hi = _bounds(names, model.dtype)
    width = 1.0
    centres = torch.full((1, len(names)), 0.5, dtype=model.dtype)
    offsets = torch.tensor(list(itertools.product(np.linspace(-0.5, 0.5, points).tolist(), repeat=len(names))),
                           dtype=model.dtype)
    seen_z, seen_loss, levels = [], [], []
    for level in range(zooms + 1):
        z = torch.unique(torch.clamp((centres.unsqueeze(1) + width * offsets.unsqueeze(0)).reshape(-1, len(names)),
                                     0, 1), dim=0)
        with torch.no_grad():
            losses = torch.cat([candidate_losses(model, params, lo + zc * (hi - lo), names, runs, terrain, dt,
                                                 start_velocity, checkpoints) for zc in z.split(chunk)])
        seen_z.append(z)
        seen_loss.append(torch.nan_to_num(losses, nan=float("inf")))
        all_z, all_loss = torch.cat(seen_z), torch.cat(seen_loss)
        order = torch.argsort(all_loss)
        cell = width / (points - 1)
        centres = torch.as_tensor(_distinct_z(all_z[order].numpy(), keep, cell), dtype=model.dtype)
        width = 2 * cell
        levels.append(((lo + all_z[order[0]] * (hi - lo)).numpy(), float(all_loss[order[0]])))
        if progress is not None:
            progress(f"grid level {level}: {len(z)} candidates, best loss {float(all_loss.min()):.3e} m^2")
    return (lo + all_z[order] * (hi - lo)).numpy(), all_loss[order].numpy(), levels


def _distinct_z(z: np.ndarray, count: int, min_sep: float) -> np.ndarray:
    """The first `count` rows of z (best first) at least min_sep apart (max-norm, box units)."""
    picked: list[int] = []
    for i in range(len(z)):
        if all(np.abs(z[i] - z[j]).max() >= min_sep - 1e-12 for j in picked):
            picked.append(i)
        if len(picked) == count:
            break
    return z[picked]


def _distinct(values: np.ndarray, names: list[str], count: int, min_sep: float = 0.02) -> np.ndarray:
    """The first `count` rows of `values` (best first) at least min_sep apart in box units."""
    lo = np.array([BOUNDS[n][0] for n in names])
    hi = np.array([BOUNDS[n][1] for n in names])
    return lo + _distinct_z((values - lo) / (hi - lo), count, min_sep) * (hi - lo)


def identify_multistart(model: RobotModel, params: SimParams, runs: list[Run], names: list[str],
                        terrain: Terrain, dt: float, starts: np.ndarray, iters: int = 40, lr: float = 0.02,
                        start_velocity: str = "diff", checkpoints: str = "frames", progress=None) -> SysIdResult:
    """Projected Adam from each row of `starts` (K, P) at once; the result keeps the best iterate.

    SysIdResult.losses / history follow the start that produced the best iterate; `initial` is the
    robot file's value (what the fit started from before the grid).
    """
    lo, hi = _bounds(names, model.dtype)
    x0 = torch.as_tensor(starts, dtype=model.dtype)
    z = ((x0 - lo) / (hi - lo)).clamp(0, 1).clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, iters), eta_min=lr / 20)
    curves: list[np.ndarray] = []
    xs: list[np.ndarray] = []
    for it in range(iters + 1):
        opt.zero_grad()
        x = lo + z * (hi - lo)
        losses = candidate_losses(model, params, x, names, runs, terrain, dt, start_velocity, checkpoints)
        curves.append(losses.detach().numpy().copy())
        xs.append(x.detach().numpy().copy())
        if progress is not None:
            progress(float(losses.detach().min()))
        if it == iters:
            break
        losses.sum().backward()  # independent candidates: each gets its own gradient
        opt.step()
        sched.step()
        with torch.no_grad():
            z.clamp_(0, 1)
    curve = np.stack(curves)          # (iters + 1, K)
    xs_arr = np.stack(xs)             # (iters + 1, K, P)
    it_best, k_best = np.unravel_index(int(np.nanargmin(curve)), curve.shape)
    best = xs_arr[it_best, k_best]
    initial = {n: float(getattr(params, n).detach()) for n in names}
    return SysIdResult(list(names), initial, {n: float(best[i]) for i, n in enumerate(names)},
                       [float(v) for v in curve[:, k_best]],
                       [{n: float(xs_arr[t, k_best, i]) for i, n in enumerate(names)} for t in range(len(curve))],
                       float(curve[it_best, k_best]))


def identify_robust(model: RobotModel, params: SimParams, runs: list[Run], names: list[str] | None = None,
                    terrain: Terrain | None = None, dt: float = 0.01, points: int = 7, zooms: int = 4,
                    starts: int = 4, iters: int = 15, lr: float = 0.005, holdout: list[Run] | None = None,
                    start_velocity: str = "diff", checkpoints: str = "frames", progress=None) -> SysIdResult:
    """Grid (coarse to fine) to initialise, then multi-start Adam on all `names` and all `runs`.

    `losses` / `history` / `stages` of the result: the robot file's values (`params`), the best
    point after each grid level, then the Adam iterates of the start that found the best iterate;
    losses[0] / best_loss is the cut the identification achieved.
    """
    from tensegrity_sim.terrain import Flat

    terrain = terrain or Flat()
    names = list(names or CONTACT)
    with torch.no_grad():
        x_file = torch.stack([getattr(params, n).detach().reshape(()) for n in names]).unsqueeze(0)
        loss_file = float(candidate_losses(model, params, x_file, names, runs, terrain, dt, start_velocity,
                                           checkpoints)[0])
    values, _, levels = grid_search(model, params, runs, names, terrain, dt, points, zooms, max(2, starts), start_velocity,
                            checkpoints, progress=progress)
    # The robot file's values start one Adam run too, so the answer is never worse than them.
    first = np.vstack([_distinct(values, names, starts), x_file.numpy()])
    res = identify_multistart(model, params, runs, names, terrain, dt, first, iters, lr, start_velocity,
                              checkpoints, progress=None if progress is None else
                              (lambda v: progress(f"adam: best loss {v:.3e} m^2")))
    res.losses = [loss_file] + [loss for _, loss in levels] + res.losses
    res.history = ([res.initial] + [{n: float(v[i]) for i, n in enumerate(names)} for v, _ in levels]
                   + res.history)
    res.stages = ["robot file"] + [f"grid {k}" for k in range(len(levels))] + ["adam"] * (len(res.losses) - 1 - len(levels))
    if holdout:
        with torch.no_grad():
            both = torch.tensor([[res.initial[n] for n in names], [res.final[n] for n in names]], dtype=model.dtype)
            h = candidate_losses(model, params, both, names, holdout, terrain, dt, start_velocity, checkpoints)
        res.holdout_loss_initial, res.holdout_loss_final = float(h[0]), float(h[1])
    if not math.isfinite(res.best_loss):
        raise InputError("sysid: every candidate diverged (non-finite loss); check the runs and --dt")
    return res
