"""The fused step: `physics.step` as one compiled function per robot (kernel.py).

`physics.step` hands a step here when `usable` says the fused kernel computes exactly the batched
step's model: float64 on the CPU, the per-step contact rule (`physics.CONTACT_MODEL`), tendons on
the centre line, `Flat` ground (or none), parameters shared or one per robot, and no gradient to
record. Everything else (body-fixed sites, other terrains, float32, CUDA, autograd, as in sysid, the
compliant contact) takes the batched torch path as before. The SIL twin's `Simulator`, `rollout`, `primitives` and every other caller therefore get it without a change.

It needs numba (a dependency of tensegrity-sim). Without it, or with TENSEGRITY_SIM_FUSED=0 in the
environment (or `ENABLED = False`), every step takes the batched path; `available()` says which
and why. numba compiles the kernel on first use and caches it beside kernel.py (__pycache__), so a
new process only loads it (measured: 13.8 s of CPU time to compile, 0.5 s to load).
"""
from __future__ import annotations

import os
import threading

import numpy as np
import torch

from tensegrity_sim.model import GRAVITY, RobotModel, SimParams, State
from tensegrity_sim.terrain import Flat, Terrain

#: Set False (or TENSEGRITY_SIM_FUSED=0 in the environment) to send every step through the batched path.
ENABLED = os.environ.get("TENSEGRITY_SIM_FUSED", "1") != "0"

_KERNEL = None          # the kernel module once imported; False when numba could not be imported
_WHY_NOT = ""
_KEPT = threading.local()


def _kernel():
    """kernel.py (importing numba on first use: it costs about 0.3 s, which `--help` should not pay)."""
    global _KERNEL, _WHY_NOT
    if _KERNEL is None:
        try:
            from tensegrity_sim.fused import kernel
            _KERNEL = kernel
        except ImportError as exc:  # numba missing or broken: the batched path serves every step
            _KERNEL, _WHY_NOT = False, f"numba could not be imported ({exc})"
    return _KERNEL


def available() -> tuple[bool, str]:
    """(whether the fused step can run here, why not when it cannot)."""
    if not ENABLED:
        return False, "disabled (TENSEGRITY_SIM_FUSED=0 or fused.ENABLED = False)"
    return (True, "") if _kernel() else (False, _WHY_NOT)


def usable(model: RobotModel, params: SimParams, state: State, motor_cmd: torch.Tensor, terrain: Terrain) -> bool:
    """True when the fused kernel computes this step: see the module docstring."""
    pos = state.pos
    if not ENABLED or pos.dtype != torch.float64 or pos.device.type != "cpu":
        return False
    if model.sites is not None or type(terrain) is not Flat:
        return False
    from tensegrity_sim import physics

    if physics.CONTACT_MODEL != "per_step":  # the kernel has the per-step contact rule only
        return False
    from tensegrity_sim import contact

    if contact.FRICTION_PASSES:  # the kernel takes the contact-free slip's direction only
        return False
    if contact.FRICTION_MODEL != "coulomb":  # the kernel has the Coulomb cone only
        return False
    if torch.is_grad_enabled() and (any(t.requires_grad for t in (pos, state.quat, state.vel, state.omega,
                                                                  state.rest, motor_cmd))
                                    or any(getattr(params, f).requires_grad for f in SimParams.names())):
        return False
    b = pos.shape[0]
    if motor_cmd.dim() > 2 or motor_cmd.shape[-1] != 6 or (motor_cmd.dim() == 2 and motor_cmd.shape[0] not in (1, b)):
        return False
    if any(getattr(params, f).dim() > 1 or getattr(params, f).numel() not in (1, b) for f in SimParams.names()):
        return False
    return bool(_kernel())


def _constants(model: RobotModel, params: SimParams, terrain: Flat, dt: float, passes: int, gravity: float,
               ground: bool) -> tuple:
    """The kernel's constant arguments, kept (per thread) while the same model, parameters (unchanged by
    their version counters), dt, terrain and solver settings come back: a step is a few microseconds."""
    from tensegrity_sim import contact, physics

    tensors = [getattr(params, f) for f in SimParams.names()]
    try:
        versions = tuple(t._version for t in tensors)
    except RuntimeError:  # inference tensors keep no version counter
        versions = None
    key = (dt, passes, gravity, ground, terrain.height, versions, contact.REG, contact.SLIP_REVERSAL_TOL_MPS,
           contact.IMPULSE_BOUND, contact.STOP_FLOOR_MPS, contact.PUSH_SEPARATION_TOL_MPS,
           contact.ENERGY_GAIN_TOL_J, contact.FALLBACK, contact.PGS_SWEEPS)
    kept = getattr(_KEPT, "kept", None)
    if versions is not None and kept is not None and kept[0] is model and kept[1] is params and kept[2] == key:
        return kept[3]
    k_ = _kernel()
    dtype, dev = model.dtype, model.device
    with torch.no_grad():
        k, root_w_dt, dt_root_w = physics._tendon_terms(params, dt, torch.float64)
        half, root, _ = physics._scales(model, dtype, dev)
        # the contact spheres' axial moments as physics._contacts writes them (caps only on flat ground)
        along = [-model.half_length, model.half_length]
        n, s2 = len(along), sum(o * o for o in along)
        z_scale = physics._z_scale(half, n, s2)
        trace_pn = 3 * (3 * n / model.mass + 2 * s2 / model.inertia_perp)
        scal = np.zeros(k_.N_SCAL)
        scal[k_.DT] = dt
        scal[k_.WINCH] = model.winch_speed * dt
        scal[k_.HALF_LEN] = model.half_length
        scal[k_.SITE_OFF] = model.site_offset
        scal[k_.HEIGHT] = terrain.height
        scal[k_.CAP_R] = model.cap_radius
        scal[k_.GRAV] = gravity
        # (mu, epsilon, beta, friction damping) per robot, or one row for all
        per = [t.detach().reshape(-1) for t in (params.friction, params.restitution, params.baumgarte,
                                                 params.friction_damping)]
        n_rows = max(t.numel() for t in per)
        robot_scal = torch.stack([t.expand(n_rows) for t in per], dim=-1).to(torch.float64).numpy().copy()
        scal[k_.REG] = contact.REG
        scal[k_.SLIP_TOL] = contact.SLIP_REVERSAL_TOL_MPS
        scal[k_.IMP_BOUND] = contact.IMPULSE_BOUND
        scal[k_.STOP_FLOOR] = contact.STOP_FLOOR_MPS
        scal[k_.PUSH_TOL] = contact.PUSH_SEPARATION_TOL_MPS
        scal[k_.ENERGY_TOL] = contact.ENERGY_GAIN_TOL_J
        scal[k_.TRACE_PN] = trace_pn
        scal[k_.N_SPHERES] = n
        scal[k_.DT_GRAV_ROOT2] = float((dt * gravity) * root[2])
        scal[k_.GYRO_SCALE] = float(dt * half[3])
        scal[k_.I_PERP] = model.inertia_perp
        scal[k_.I_DIFF] = model.inertia_axial - model.inertia_perp
        ints = np.array([passes, int(ground), int(bool(contact.FALLBACK)), contact.PGS_SWEEPS], dtype=np.int64)
        consts = (np.ascontiguousarray(model.pair_i.numpy().astype(np.int64)),
                  np.ascontiguousarray(model.pair_j.numpy().astype(np.int64)),
                  model.dir_flip.numpy().astype(np.float64), model.base_rest.numpy().astype(np.float64),
                  *(t.detach().reshape(-1, 9).numpy().copy() for t in (k, root_w_dt, dt_root_w)),
                  half.numpy().copy(), root.numpy().copy(), z_scale.numpy().copy(), scal, robot_scal, ints)
    _KEPT.kept = (model, params, key, consts)
    return consts


def _np(t: torch.Tensor) -> np.ndarray:
    """A (B, ...) tensor as a C-contiguous float64 numpy array (a view when it is one already)."""
    return np.ascontiguousarray((t.detach() if t.requires_grad else t).numpy())


#: Batches of at least this many robots per worker are split over `physics.set_step_workers`' threads.
MIN_PER_WORKER = 64


def step(model: RobotModel, params: SimParams, state: State, motor_cmd: torch.Tensor, terrain: Flat, dt: float,
         passes: int = 3, gravity: float = GRAVITY, ground: bool = True) -> State:
    """`physics.step` through the fused kernel (call only where `usable` is True). With step workers set
    (`physics.set_step_workers`), a large batch is cut into one slice per worker, stepped side by side
    (the kernel releases the GIL); every robot's numbers are the same either way."""
    from tensegrity_sim import physics

    if not _kernel():
        raise RuntimeError(f"the fused step cannot run here: {_WHY_NOT}")
    consts = _constants(model, params, terrain, float(dt), int(passes), float(gravity), bool(ground))
    b = state.batch
    cmd = motor_cmd if motor_cmd.dtype == torch.float64 else motor_cmd.to(torch.float64)
    if cmd.shape != (b, 6):  # one command row for every robot, broadcast as the batched step does
        cmd = cmd.reshape(-1, 6).expand(b, 6)
    arrays = [_np(t) for t in (state.pos, state.quat, state.vel, state.omega, state.rest, cmd)]
    pool = physics._STEP_POOL
    workers = 1 if pool is None else min(pool._max_workers, b // MIN_PER_WORKER)
    if workers <= 1:
        out = _KERNEL.step(*arrays, *consts)
    else:
        size = -(-b // workers)
        per_robot = [i for i in (4, 5, 6, 11) if consts[i].shape[0] == b and b > 1]

        def piece(lo: int):
            sl = slice(lo, lo + size)
            part = list(consts)
            for i in per_robot:
                part[i] = consts[i][sl]
            return _KERNEL.step(*(a[sl] for a in arrays), *part)

        parts = list(pool.map(piece, range(0, b, size)))
        out = tuple(np.concatenate([p[j] for p in parts]) for j in range(5))
    return State(*(torch.from_numpy(a) for a in out))
