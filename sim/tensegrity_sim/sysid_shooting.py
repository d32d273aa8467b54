"""Multiple-shooting sysID: every window starts from a free state, and windows must join up.

Over a whole gait the rollout loss is rough in the contact parameters (docs/sim_validation.md,
"Gradients"); over 0.1-0.2 s it is smooth. `sysid_windows.shooting_windows` already cuts runs into
such windows, but restarting each from its recorded frame fixes the window's start at the frame's
noise, at a velocity differenced over a frame interval and at rest lengths from a static balance,
so even the true parameters leave an error at every window start, and the fit fits that error.

Here each window's start is a decision variable (a shooting node), optimised together with the
parameters: the six caps' positions (m) and velocities (m/s), the six actuated rest lengths (m) and
the tendon PIDs' integral and derivative-filter states. All windows of all runs roll out side by side
in one batch. The loss is

    data + rho * continuity

data: mean squared cap error (m^2) at every recorded frame of every window, its first included (the
node's own caps against the frame); continuity: between each window's end state and the next window's
node, the mean of the squared cap gaps (m^2), velocity gaps times `velocity_scale_s` (m^2), rest-length
gaps (m^2) and PID-state gaps (integral x PID_INTEGRAL_M, filter x PID_FILTER_M_PER_MM_S). With the
gaps at zero the windows are one continuous trajectory, so the fit is the whole-run fit, reached
through losses that stay smooth.

The nodes start at what `sysid_windows` restarts from (the frame, its two-frame velocity, the static
balance, PIDs at zero). Every variable is scaled to a unit of about its expected error (NODE_SCALES),
so one Adam learning rate serves all; parameters are box-normalised and clipped to their bounds
(projected Adam) as in `sysid.identify`. A node's rod rebuilt from its caps has no spin about its own
axis (centre-line tendons do not see it; on body-fixed sites it is fitted, `states.state_from_caps`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensegrity_base.errors import InputError

from tensegrity_sim.controller import PidConfig, TendonPid, motor_commands
from tensegrity_sim.dataset import Run
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.sysid import BOUNDS, SysIdResult, start_states
from tensegrity_sim.sysid_windows import shooting_windows
from tensegrity_sim.terrain import Terrain

#: Size of one unit of each node variable (its expected error): caps 1 mm, velocities 1 cm/s, rest
#: lengths 1 mm, PID integral 0.01 of full PWM, derivative filter 10 mm/s.
NODE_SCALES = {"caps": 1e-3, "vel": 1e-2, "rest": 1e-3, "integral": 1e-2, "d_filt": 10.0}
#: Continuity weights that turn the PID states' gaps into metres: 0.01 PWM ~ 1 mm, 10 mm/s ~ 1 mm.
PID_INTEGRAL_M = 0.1
PID_FILTER_M_PER_MM_S = 1e-4


@dataclass(frozen=True)
class ShootingLayout:
    """The windows of a set of runs and which window follows which.

    windows: every window as a Run (see `sysid_windows.shooting_windows`); links: (w, w + 1) pairs of
    consecutive windows of one run; steps: physics steps of each window (W,), at dt.
    """

    windows: list[Run]
    links: list[tuple[int, int]]
    steps: np.ndarray


def layout(runs: list[Run], window_s: float, dt: float) -> ShootingLayout:
    windows: list[Run] = []
    links: list[tuple[int, int]] = []
    for run in runs:
        own = shooting_windows([run], window_s)
        first = len(windows)
        windows += own
        links += [(first + k, first + k + 1) for k in range(len(own) - 1)]
    steps = np.array([int(round((w.times[-1] - w.times[0]) / dt)) for w in windows])
    if (steps < 1).any():
        raise InputError(f"multiple shooting: a window shorter than one step of {dt} s")
    return ShootingLayout(windows, links, steps)


def cap_velocities(model: RobotModel, state: State) -> torch.Tensor:
    """Velocities (B,6,3) m/s of the end-cap centres: rod velocity + omega x (cap - rod centre)."""
    caps = end_caps(model, state)
    rod = model.cap_rod
    return state.vel[:, rod] + torch.linalg.cross(state.omega[:, rod], caps - state.pos[:, rod])


class ShootingNodes(torch.nn.Module):
    """The free start state of every window, in scaled units (see NODE_SCALES), around `base`."""

    def __init__(self, model: RobotModel, base_caps: torch.Tensor, base_vel: torch.Tensor,
                 base_rest: torch.Tensor) -> None:
        super().__init__()
        self.model = model
        self.base = {"caps": base_caps, "vel": base_vel, "rest": base_rest}
        w = base_caps.shape[0]
        z = {"caps": (w, 6, 3), "vel": (w, 6, 3), "rest": (w, 6), "integral": (w, 6), "d_filt": (w, 6)}
        self.offsets = torch.nn.ParameterDict({k: torch.nn.Parameter(torch.zeros(s, dtype=model.dtype))
                                               for k, s in z.items()})

    def value(self, name: str) -> torch.Tensor:
        v = self.offsets[name] * NODE_SCALES[name]
        return self.base[name] + v if name in self.base else v

    def state(self) -> State:
        from tensegrity_sim.states import state_from_caps

        m = self.model
        w = self.base["caps"].shape[0]
        rest = torch.cat((self.value("rest").clamp(min=0), m.base_rest[6:].expand(w, 3)), dim=1)
        return state_from_caps(m, self.value("caps"), rest=rest, vel_caps=self.value("vel"))


def initial_nodes(model: RobotModel, params: SimParams, lay: ShootingLayout) -> ShootingNodes:
    """Nodes at what a restart from the recorded frames uses (sysid.start_states)."""
    with torch.no_grad():
        s = start_states(model, params, lay.windows, "diff")
        dts = torch.as_tensor([w.times[1] - w.times[0] for w in lay.windows], dtype=model.dtype).view(-1, 1, 1)
        caps0 = torch.as_tensor(np.stack([w.caps[0] for w in lay.windows]), dtype=model.dtype)
        vel0 = (torch.as_tensor(np.stack([w.caps[1] for w in lay.windows]), dtype=model.dtype) - caps0) / dts
    return ShootingNodes(model, caps0, vel0, s.rest[:, :6].clone())


def shooting_loss(model: RobotModel, params: SimParams, nodes: ShootingNodes, lay: ShootingLayout,
                  terrain: Terrain, dt: float, velocity_scale_s: float = 0.05, parts: dict | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """(data, continuity) in m^2: see the module docstring. Differentiable in params and nodes."""
    w_count = len(lay.windows)
    state = nodes.state()
    pid = TendonPid(PidConfig.from_dict(model.desc.pid), w_count, dt, model.dtype)
    pid.integral, pid.d_filt = nodes.value("integral"), nodes.value("d_filt")
    n = int(lay.steps.max())
    targets = torch.zeros(n, w_count, 6, dtype=model.dtype)
    checks: dict[int, list[tuple[int, int]]] = {}
    for b, win in enumerate(lay.windows):
        t_rel = win.times - win.times[0]
        idx = np.clip(np.searchsorted(t_rel, np.arange(n) * dt, side="right") - 1, 0, len(t_rel) - 1)
        targets[:, b] = torch.as_tensor(win.targets_mm[idx], dtype=model.dtype)
        for f in range(1, len(t_rel)):
            checks.setdefault(int(round(t_rel[f] / dt)), []).append((b, f))
    recorded0 = torch.as_tensor(np.stack([w.caps[0] for w in lay.windows]), dtype=model.dtype)
    errs = [((end_caps(model, state) - recorded0) ** 2).mean(dim=(-1, -2))]
    ends: dict[str, list] = {"caps": [None] * w_count, "vel": [None] * w_count, "rest": [None] * w_count,
                             "integral": [None] * w_count, "d_filt": [None] * w_count}
    last = {int(k): [] for k in set(lay.steps.tolist())}
    for b, k in enumerate(lay.steps):
        last[int(k)].append(b)
    for k in range(1, n + 1):
        lengths = tendon_lengths(model, state)[:, :6] * 1000.0
        u = pid.update(targets[k - 1], lengths)
        state = step(model, params, state, motor_commands(u, model.dir_flip), terrain, dt)
        if k in checks:
            caps = end_caps(model, state)
            bs = [b for b, _ in checks[k]]
            rec = torch.as_tensor(np.stack([lay.windows[b].caps[f] for b, f in checks[k]]), dtype=model.dtype)
            errs.append(((caps[bs] - rec) ** 2).mean(dim=(-1, -2)))
        for b in last.get(k, []):
            ends["caps"][b] = end_caps(model, state)[b]
            ends["vel"][b] = cap_velocities(model, state)[b]
            ends["rest"][b] = state.rest[b, :6]
            ends["integral"][b] = pid.integral[b]
            ends["d_filt"][b] = pid.d_filt[b]
    data = torch.cat(errs).mean()
    if not lay.links:
        return data, data.new_zeros(())
    a = [i for i, _ in lay.links]
    nxt = torch.tensor([j for _, j in lay.links])
    node_state = nodes.state()
    node = {"caps": end_caps(model, node_state)[nxt], "vel": cap_velocities(model, node_state)[nxt],
            "rest": node_state.rest[nxt, :6], "integral": nodes.value("integral")[nxt],
            "d_filt": nodes.value("d_filt")[nxt]}
    weight = {"caps": 1.0, "vel": velocity_scale_s, "rest": 1.0, "integral": PID_INTEGRAL_M,
              "d_filt": PID_FILTER_M_PER_MM_S}
    gaps = torch.stack([((torch.stack([ends[name][i] for i in a]) - node[name]) * weight[name]).pow(2).mean()
                        for name in ends])
    if parts is not None:
        parts.update({name: float(g.detach()) for name, g in zip(ends, gaps, strict=True)})
    return data, gaps.mean()


def identify_shooting(model: RobotModel, params: SimParams, runs: list[Run], names: list[str], terrain: Terrain,
                      dt: float, window_s: float = 0.2, iters: int = 60, lr: float = 0.01, node_lr: float = 0.2,
                      rho: float = 10.0, node_iters: int = 20, start: dict[str, float] | None = None,
                      progress=None) -> SysIdResult:
    """Projected Adam on parameters `names` and every window's node jointly.

    The parameters start at `start` (e.g. a grid's best point) or `params`. The first `node_iters`
    iterations move only the nodes (the parameters held), so the parameters are first judged from
    nodes that fit the data. The answer is the iterate with the least total loss after those.
    SysIdResult.losses are the total losses per iteration (the last: of the answer's parameters and
    nodes, data and continuity in `stages`).
    """
    for name in names:
        if name not in BOUNDS:
            raise InputError(f"sysid: cannot fit {name!r}; fittable: {', '.join(BOUNDS)}")
    lay = layout(runs, window_s, dt)
    lo = torch.tensor([BOUNDS[n][0] for n in names], dtype=model.dtype)
    hi = torch.tensor([BOUNDS[n][1] for n in names], dtype=model.dtype)
    x0 = torch.tensor([(start or {}).get(n, float(getattr(params, n).detach())) for n in names], dtype=model.dtype)
    z = ((x0 - lo) / (hi - lo)).clamp(0, 1).clone().requires_grad_(True)
    nodes = initial_nodes(model, params.replace(**{n: x0[i] for i, n in enumerate(names)}), lay)
    opt = torch.optim.Adam([{"params": [z], "lr": lr}, {"params": list(nodes.parameters()), "lr": node_lr}])
    losses, history, stages = [], [], []
    best = (float("inf"), x0.clone(), "")
    for it in range(iters + 1):
        opt.zero_grad()
        x = lo + z * (hi - lo)
        data, cont = shooting_loss(model, params.replace(**{n: x[i] for i, n in enumerate(names)}), nodes, lay,
                                   terrain, dt)
        total = data + rho * cont
        value = float(total.detach())
        losses.append(value)
        history.append({n: float(x[i].detach()) for i, n in enumerate(names)})
        stages.append(f"{'nodes' if it < node_iters else 'joint'}: data {float(data.detach()):.3e}, continuity {float(cont.detach()):.3e}")
        if it >= node_iters and value < best[0]:
            best = (value, x.detach().clone(), stages[-1])
        if progress is not None:
            progress(stages[-1])
        if it == iters:
            break
        total.backward()
        if it < node_iters:
            z.grad = None
        opt.step()
        with torch.no_grad():
            z.clamp_(0, 1)
    if not np.isfinite(best[0]):
        raise InputError("sysid: multiple shooting diverged (non-finite loss); check the runs and --dt")
    res = SysIdResult(list(names), {n: float(x0[i]) for i, n in enumerate(names)},
                      {n: float(best[1][i]) for i, n in enumerate(names)}, losses, history, best[0])
    res.stages = stages
    return res


def resimulated_runs(model: RobotModel, hidden: SimParams, runs: list[Run], terrain: Terrain, dt: float,
                     noise_m: float = 0.0, seed: int = 0) -> list[Run]:
    """`runs` made again by exactly the model sysID fits: from rest at each run's first frame, the
    tendon PIDs alone under the recorded targets (as `sysid.rollout_loss` rolls out), with `hidden`;
    caps recorded at the runs' frame times, plus Gaussian noise of `noise_m` m (seeded) on every cap.

    `sysid.synthetic_runs` records the firmware's controller (slack rule, step tolerances), which no
    sysID rollout reproduces; these runs are what an identifiability study needs: the hidden
    parameters and the true states reproduce them to the noise.
    """
    from dataclasses import replace

    from tensegrity_sim.sysid import _schedule

    rng = np.random.default_rng(seed)
    out = []
    with torch.no_grad():
        for run in runs:
            targets, _ = _schedule([run], dt, model, "frames")
            state = start_states(model, hidden, [run], "zero")
            pid = TendonPid(PidConfig.from_dict(model.desc.pid), 1, dt, model.dtype)
            frames = {0: end_caps(model, state)[0].numpy()}
            wanted = {int(round((t - run.times[0]) / dt)): f for f, t in enumerate(run.times)}
            for k in range(1, targets.shape[0] + 1):
                lengths = tendon_lengths(model, state)[:, :6] * 1000.0
                u = pid.update(targets[k - 1], lengths)
                state = step(model, hidden, state, motor_commands(u, model.dir_flip), terrain, dt)
                if k in wanted:
                    frames[wanted[k]] = end_caps(model, state)[0].numpy()
            caps = np.stack([frames[f] for f in range(len(run.times))])
            caps = caps + rng.normal(0.0, noise_m, caps.shape) if noise_m > 0 else caps
            out.append(replace(run, caps=caps, lengths=None,
                               notes=f"re-simulated with the sysID rollout, hidden {hidden.as_dict()}, "
                                     f"noise {noise_m} m (seed {seed})"))
    return out
