"""One semi-implicit step of the batched rigid-rod tensegrity: tendons implicit, contacts as impulses.

Model (all rods at once, a few dozen tensor ops per step, no Python loop over rods or contacts):

* Rods are rigid bodies with generalised velocity (v, omega) each, 18 per robot.
* Tendons are tension-only springs k (l - l0) plus damping c dl/dt between attachment sites on the
  cap spheres (`site_offset` in from each cap centre along the tendon). They enter the velocity
  update implicitly (linearised backward Euler along the tendon), which keeps 1e5 N/m tendons on
  0.24 kg rods stable at the identification step dt = 0.01 s:
      (M + dt sum_t (k dt + c) G_t^T G_t) v+ = M v + dt (f_ext - sum_t G_t^T k (l - l0)),
  with G_t = u_t^T (J_cap_j - J_cap_i) the elongation rate row of tendon t. The turning of the
  tendon direction (prestress or geometric stiffness T/d) stays explicit: made implicit it would
  damp every rigid rotation of the robot (and so its rolling) in proportion to the prestress. The
  explicit part is stable while dt^2 T / (d m_rod / 4) < 1, i.e. prestress below about 100 N at
  dt = 0.01 s; stiffer pretension needs sub-steps. Forces are central, so linear and angular
  momentum are conserved with the ground removed.
* Ground contact is a velocity-level impulse on every contact sphere (caps; plus rod-body spheres on
  non-planar terrain) solved together through the Delassus matrix D = Jc A^-1 Jc^T, so stiff tendons
  and several contacts share load correctly. Per active contact (gap < 0) the targets are
      v_n+ = -epsilon v_n- + beta max(-gap, 0) / dt    (restitution, Baumgarte),
      v_t+ = 0                                          (sticking),
  with lambda_n >= 0 and |lambda_t| <= mu lambda_n (Coulomb cone). A few active-set passes drop
  pulling contacts and switch cone-violating contacts to sliding with kinetic friction
  lambda_t = friction_damping mu lambda_n d (a linear row; d opposes the slip velocity), then a
  final projection enforces the cone. Our reading of the authors' `friction_damping` is this ratio
  of kinetic to static friction: applied to sticking contacts as a velocity fraction it would make
  every loaded contact creep, and a robot at rest would never be at rest. Every branch is a mask, so the step is
  differentiable almost everywhere in mu, epsilon, beta, friction damping, stiffness and damping.
* Positions then move with the new velocities (semi-implicit Euler; quaternions by the exponential map).
"""
from __future__ import annotations

import functools

import torch

from tensegrity_sim.model import GRAVITY, RobotModel, SimParams, State
from tensegrity_sim.quat import quat_axis_z, quat_integrate, skew
from tensegrity_sim.terrain import Flat, Terrain

REG = 1e-4


@functools.lru_cache(maxsize=64)
def _const(kind: str, n: int, dtype: torch.dtype, device: torch.device, value: float = 0.0) -> torch.Tensor:
    """Read-only constants made once instead of every step (at B = 1 a step is op-overhead bound):
    'eye' (n,n), 'arange' (n,) long, 'full' (n,) of `value`, 'flat_frame' (3,3) the contact frame rows (n, t1, t2) that
    `_tangent_frame` gives for the normal +z. Never modify the returned tensors in place."""
    if kind == "eye":
        return torch.eye(n, dtype=dtype, device=device)
    if kind == "arange":
        return torch.arange(n, device=device)
    if kind == "full":
        return torch.full((n,), value, dtype=dtype, device=device)
    if kind == "flat_frame":
        return _tangent_frame(torch.tensor([0.0, 0.0, 1.0], dtype=dtype, device=device))
    raise KeyError(kind)


def cap_geometry(model: RobotModel, state: State) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Rod axes (B,3,3), cap offsets from their rod centre (B,6,3) and cap centres (B,6,3), m."""
    axes = quat_axis_z(state.quat)
    offs = (model.cap_sign * model.half_length).unsqueeze(-1) * axes[:, model.cap_rod]
    return axes, offs, state.pos[:, model.cap_rod] + offs


def end_caps(model: RobotModel, state: State) -> torch.Tensor:
    """End-cap centres (B,6,3) in metres, world frame."""
    return cap_geometry(model, state)[2]


def tendon_lengths(model: RobotModel, caps: torch.Tensor) -> torch.Tensor:
    """Tendon lengths (B,9) in metres between attachment sites: centre distance - 2 site_offset."""
    d = caps[:, model.pair_j] - caps[:, model.pair_i]
    return torch.linalg.vector_norm(d, dim=-1) - 2 * model.site_offset


def _jacobian(offsets: torch.Tensor, select: torch.Tensor) -> torch.Tensor:
    """Point-velocity Jacobian (B,P,3,18) for points at `offsets` (B,P,3) from their rod centres.

    `select` (P,3) is one-hot over rods; generalised velocities are rod-major (v, omega) x 3.
    """
    b, p = offsets.shape[:2]
    eye = torch.eye(3, dtype=offsets.dtype, device=offsets.device).expand(b, p, 3, 3)
    blk = torch.cat((eye, -skew(offsets)), dim=-1)  # v_point = v + omega x r = v - [r]x omega
    return torch.einsum("bpij,pr->bpirj", blk, select).reshape(b, p, 3, 18)


def _rows(dirs: torch.Tensor, offsets: torch.Tensor, rod: torch.Tensor) -> torch.Tensor:
    """Generalised rows (B,P,K,18) of d^T v_point for K directions d (B,P,K,3) at points `offsets`
    (B,P,3) on rods `rod` (P,) long: the rod's block is [d, r x d], zeros elsewhere."""
    b, p, k = dirs.shape[:3]
    blk = torch.cat((dirs, torch.linalg.cross(offsets.unsqueeze(2).expand_as(dirs), dirs)), dim=-1)
    out = dirs.new_zeros(b, p, k, 3, 6)
    out[:, _const("arange", p, torch.long, dirs.device), :, rod] = blk.permute(1, 0, 2, 3)
    return out.reshape(b, p, k, 18)


def _world_inertia(model: RobotModel, axes: torch.Tensor) -> torch.Tensor:
    """World-frame rod inertia (B,3,3,3) kg m^2: I_perp (1 - a a^T) + I_ax a a^T for rod axes a (B,3,3)."""
    eye = torch.eye(3, dtype=axes.dtype, device=axes.device)
    aa = axes.unsqueeze(-1) * axes.unsqueeze(-2)
    return model.inertia_perp * eye + (model.inertia_axial - model.inertia_perp) * aa


def _mass_matrix(model: RobotModel, axes: torch.Tensor) -> torch.Tensor:
    """Block-diagonal generalised mass (B,18,18) and the world inertia (B,3,3,3)."""
    b = axes.shape[0]
    eye = torch.eye(3, dtype=axes.dtype, device=axes.device)
    inertia = _world_inertia(model, axes)
    m = axes.new_zeros(b, 3, 6, 3, 6)
    for r in range(3):
        m[:, r, :3, r, :3] = model.mass * eye
        m[:, r, 3:, r, 3:] = inertia[:, r]
    return m.reshape(b, 18, 18), inertia


def contact_spheres(model: RobotModel, axes: torch.Tensor, pos: torch.Tensor, cap_offs: torch.Tensor,
                    with_body: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Contact-sphere offsets from their rod centre (B,C,3), radii (C,) and rod one-hot (C,3)."""
    eye = torch.eye(3, dtype=pos.dtype, device=pos.device)
    offs = [cap_offs]
    radii = [torch.full((6,), model.cap_radius, dtype=pos.dtype, device=pos.device)]
    select = [eye[model.cap_rod]]
    if with_body and model.body_offsets.numel():
        k = model.body_offsets.numel()
        body = model.body_offsets.view(1, 1, k, 1) * axes.unsqueeze(2)  # (B,3,K,3)
        offs.append(body.reshape(pos.shape[0], 3 * k, 3))
        radii.append(torch.full((3 * k,), model.body_radius, dtype=pos.dtype, device=pos.device))
        select.append(eye.repeat_interleave(k, dim=0))
    return torch.cat(offs, dim=1), torch.cat(radii), torch.cat(select)


def _tangent_frame(n: torch.Tensor) -> torch.Tensor:
    """Rows (n, t1, t2) of an orthonormal contact frame, (..., 3, 3)."""
    helper = torch.zeros_like(n)
    use_x = n[..., 0].abs() < 0.9
    helper[..., 0] = use_x.to(n.dtype)
    helper[..., 1] = (~use_x).to(n.dtype)
    t1 = torch.linalg.cross(n, helper)
    t1 = t1 / torch.linalg.vector_norm(t1, dim=-1, keepdim=True)
    t2 = torch.linalg.cross(n, t1)
    return torch.stack((n, t1, t2), dim=-2)


def step(model: RobotModel, params: SimParams, state: State, motor_cmd: torch.Tensor, terrain: Terrain,
         dt: float, passes: int = 3, gravity: float = GRAVITY, ground: bool = True) -> State:
    """Advance the batch by dt seconds.

    motor_cmd (B,6): signed PWM fraction in [-1, 1] per actuated tendon, as the motor driver sees
    it (the robot's direction flips are applied here: dir_flip * cmd > 0 lengthens the tendon).
    `ground=False` removes the ground (momentum tests); `gravity` in m/s^2.
    """
    b, dtype = state.batch, state.pos.dtype
    # Winches: rest length follows the winding, between 0 and the fully unwound length.
    cmd = motor_cmd.clamp(-1.0, 1.0)
    rest_act = state.rest[:, :6] + cmd * model.dir_flip * (model.winch_speed * dt)
    rest_act = torch.minimum(rest_act.clamp(min=0.0), model.base_rest[:6])
    rest = torch.cat((rest_act, state.rest[:, 6:]), dim=1)

    axes, cap_offs, caps = cap_geometry(model, state)
    d = caps[:, model.pair_j] - caps[:, model.pair_i]
    dist = torch.linalg.vector_norm(d, dim=-1)
    u = d / dist.unsqueeze(-1)
    stretch = dist - 2 * model.site_offset - rest
    k, c = params.tendon_stiffness(), params.tendon_damping()
    taut = (stretch > 0).to(dtype)
    tension = k * stretch * taut                                             # (B,9) N, spring part
    rod_i, rod_j = model.cap_rod[model.pair_i], model.cap_rod[model.pair_j]
    g_rows = (_rows(u.unsqueeze(2), cap_offs[:, model.pair_j], rod_j)
              - _rows(u.unsqueeze(2), cap_offs[:, model.pair_i], rod_i)).squeeze(2)  # (B,9,18)

    inertia = _world_inertia(model, axes)
    w_t = (taut * (k * dt + c)).unsqueeze(-1) * g_rows
    # A = M + dt G^T W G with the block-diagonal M added in place (M is never built: at B = 1,024
    # every (B,18,18) elementwise op costs about as much as a small factorisation).
    a_mat = dt * (g_rows.transpose(1, 2) @ w_t)
    a_mat.diagonal(dim1=1, dim2=2).view(b, 3, 6)[..., :3] += model.mass
    for r in range(3):
        a_mat[:, 6 * r + 3:6 * r + 6, 6 * r + 3:6 * r + 6] += inertia[:, r]
    ang = torch.einsum("brij,brj->bri", inertia, state.omega)
    f_ext = torch.cat((torch.zeros_like(state.vel), -torch.linalg.cross(state.omega, ang)), dim=-1)
    f_ext[:, :, 2] -= model.mass * gravity
    momentum = torch.cat((model.mass * state.vel, ang), dim=-1).reshape(b, 18, 1)   # M v
    rhs = momentum + dt * (f_ext.reshape(b, 18, 1) - g_rows.transpose(1, 2) @ tension.unsqueeze(-1))

    # The _ex variants skip the per-call error check (a host sync); A = M + G^T W G is always SPD.
    chol = torch.linalg.cholesky_ex(a_mat)[0]
    if not ground:
        v_new = torch.cholesky_solve(rhs, chol).squeeze(-1)
    else:
        v_new = _contact_solve(model, params, state, terrain, axes, cap_offs, caps, chol, rhs, dt, passes)

    v_new = v_new.reshape(b, 3, 6)
    vel, omega = v_new[..., :3], v_new[..., 3:]
    return State(state.pos + dt * vel, quat_integrate(state.quat, omega, dt), vel, omega, rest)


def _contact_solve(model: RobotModel, params: SimParams, state: State, terrain: Terrain, axes: torch.Tensor,
                   cap_offs: torch.Tensor, caps: torch.Tensor, chol: torch.Tensor, rhs: torch.Tensor, dt: float,
                   passes: int) -> torch.Tensor:
    """Velocities (B,18) after the unconstrained update and the ground impulses (see module doc)."""
    b, dtype = state.batch, state.pos.dtype
    if terrain.planar:  # caps only: their centres, radii and rods are known without assembling
        offs, centres, rod_of = cap_offs, caps, model.cap_rod
        radii = _const("full", 6, dtype, state.pos.device, model.cap_radius)
    else:
        offs, radii, select = contact_spheres(model, axes, state.pos, cap_offs, True)
        rod_of = select.argmax(-1)
        centres = state.pos[:, rod_of] + offs
    ncon = offs.shape[1]
    # Friction acts through the sphere centre, not the touching point: the caps do not roll on the
    # floor (tendons anchored on the cap surfaces stop a rod spinning about its own axis), and
    # with tendons through the cap centres the axial spin is then never excited.
    if type(terrain) is Flat:  # same numbers as the general path, a dozen fewer ops per step
        gap = (centres[..., 2] - terrain.height) - radii
        mu_scale = 1.0
        frame = _const("flat_frame", 3, dtype, state.pos.device).expand(b, ncon, 3, 3)
    else:
        sdf, normal, mu_scale = terrain.query(centres)
        gap = sdf - radii
        frame = _tangent_frame(normal)                                         # (B,C,3,3)
    jc = _rows(frame, offs, rod_of).reshape(b, 3 * ncon, 18)
    # Right-hand sides built transposed, (B,19,18) row-major, so that their .mT is the column-major
    # layout LAPACK wants and cholesky_solve need not copy them (it is memory-bound at B = 1,024).
    sol = torch.cholesky_solve(torch.cat((rhs.mT, jc), dim=1).mT, chol)
    v_free, y = sol[..., 0], sol[..., 1:]
    dmat = jc @ y                                                              # (B,3C,3C)
    vc = (jc @ v_free.unsqueeze(-1)).reshape(b, ncon, 3)
    vn, vt = vc[..., 0], vc[..., 1:]
    mu = params.friction.reshape(-1, 1) * mu_scale
    eps = params.restitution.reshape(-1, 1)
    beta = params.baumgarte.reshape(-1, 1)
    gam = params.friction_damping.reshape(-1, 1)
    b_n = -eps * vn + beta * torch.relu(-gap) / dt - vn
    rhs_c = torch.cat((b_n.unsqueeze(-1), -vt), dim=-1).reshape(b, 3 * ncon)

    reg = REG * dmat.diagonal(dim1=1, dim2=2).mean(-1)
    eye_c = _const("eye", 3 * ncon, dtype, state.pos.device)
    # The pass systems are assembled transposed (row-major transpose = column-major system, LAPACK's
    # layout, so lu_factor does not copy) as I + mask * (D_reg - I): one fused op instead of a where.
    # D_reg - I = D + (reg - 1) I is formed in place on D's diagonal (two steps, as D + reg I - I).
    diag = dmat.diagonal(dim1=1, dim2=2)
    diag += reg.view(b, 1)
    diag -= 1.0
    d_minus_eye_t = dmat.mT
    idx = _const("arange", ncon, torch.long, state.pos.device)
    active = gap < 0
    slide = torch.zeros_like(active)
    direction = torch.zeros_like(vt)
    lam = torch.zeros_like(rhs_c)
    for it in range(max(passes, 1)):
        stick = active & ~slide
        row_eq = torch.stack((active, stick, stick), dim=-1).reshape(b, 3 * ncon)
        # Equality rows take the (regularised) Delassus row; the others are fixed impulses:
        # identity rows, plus lambda_t - mu_k lambda_n d = 0 on sliding contacts.
        system_t = torch.addcmul(eye_c, row_eq.to(dtype).view(b, 1, 3 * ncon), d_minus_eye_t)
        if bool(slide.any()):
            sliding = slide & active
            sv = system_t.view(b, ncon, 3, ncon, 3)  # transposed: [column block, column, row block, row]
            for row in (1, 2):
                sv[:, idx, 0, idx, row] = torch.where(sliding, -mu * gam * direction[..., row - 1],
                                                      sv[:, idx, 0, idx, row])
        system = system_t.mT
        target = (rhs_c * row_eq.to(dtype)).unsqueeze(-1)
        lu, piv, _ = torch.linalg.lu_factor_ex(system)
        lam = torch.linalg.lu_solve(lu, piv, target)
        if it == passes - 1:
            break
        lam3 = lam.reshape(b, ncon, 3)
        ln, lt = lam3[..., 0], lam3[..., 1:]
        still = active & (ln > 0)
        ltn = torch.linalg.vector_norm(lt, dim=-1)
        new_slide = still & ~slide & (ltn > mu * ln)
        if not bool((still != active).any() or new_slide.any()):
            break  # the active set is settled: another pass would solve the same system
        active = still
        # Kinetic friction opposes the slip velocity (the stick solution's direction can point
        # anywhere when two contacts of one rod share a nearly singular block).
        vtn = torch.linalg.vector_norm(vt, dim=-1, keepdim=True)
        opposing = torch.where(vtn > 1e-9, -vt / (vtn + 1e-30), lt / (ltn.unsqueeze(-1) + 1e-30))
        direction = torch.where(new_slide.unsqueeze(-1), opposing, direction)
        slide = slide | new_slide
    # One refinement against the unregularised rows: the regularisation keeps nearly singular
    # contact sets stable, the refinement removes the creep it would cause.
    residual = target - system @ lam + (reg.view(b, 1) * row_eq.to(dtype)).unsqueeze(-1) * lam
    lam = (lam + torch.linalg.lu_solve(lu, piv, residual)).squeeze(-1)
    lam3 = lam.reshape(b, ncon, 3)
    act = active.to(dtype)
    ln = torch.relu(lam3[..., 0]) * act
    lt = lam3[..., 1:] * act.unsqueeze(-1)
    ltn = torch.linalg.vector_norm(lt, dim=-1)
    limit = mu * ln
    scale = torch.where(ltn > limit, limit / (ltn + 1e-30), torch.ones_like(ltn))
    lam = torch.cat((ln.unsqueeze(-1), lt * scale.unsqueeze(-1)), dim=-1).reshape(b, 3 * ncon, 1)
    return v_free + (y @ lam).squeeze(-1)
