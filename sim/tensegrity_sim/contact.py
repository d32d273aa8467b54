"""Ground-contact impulses of one step: the active-set solve on the Delassus matrix of the live contacts.

The contact model is the one `physics.py` states: per active contact (gap < 0)
    v_n+ = -epsilon v_n- + beta max(-gap, 0) / dt,   v_t+ = 0 (sticking),
with lambda_n >= 0 and |lambda_t| <= mu lambda_n; a few active-set passes drop pulling contacts and
switch cone-violating ones to kinetic friction lambda_t = friction_damping mu lambda_n d (d opposes
the slip), then a final projection enforces the cone.

Only the K contacts that touch in some robot of the batch enter the solve (`compact`): at rest on a
face that is 3 of the 6 caps, so the pass systems are 9 x 9 instead of 18 x 18 (the Delassus matrix,
the LU factorisations and their solves shrink about 4x, 8x and 4x), and on non-planar terrain 3-4 of
the 21 cap and body spheres. Robots with fewer live contacts than K carry inactive slots, which get
identity rows (lambda = 0), exactly as inactive contacts did in the full system.

A sliding pass whose kinetic friction would drive a sliding contact along the friction direction (i.e.
reverse its slip) faster than SLIP_REVERSAL_TOL_MPS is ill-posed (the Painleve case): that robot falls
back to the first pass's sticking impulses, projected onto the cone (docs/sim_validation.md, Physics).

Then every robot's final impulses are checked (`implausible`: total impulse against what stopping each
contact alone needs, complementarity of the pushing contacts, work done beyond the targets' push-out).
Where the passes met a singular system (spheres of one rod on the step's edge: zero Delassus
eigenvalues, inconsistent Baumgarte targets, 1/pivot-sized impulses) or an unsettled active set whose
final projection unbalanced them, the check fails and that robot's impulses are re-solved by projected
Gauss-Seidel on its own live contacts (`pgs_impulses`: every iterate inside the cone, bounded on a
singular D). Robots that pass keep their impulses bit for bit; the fallback fires on 1-2.5 % of the
contact solves of thrown robots on `step:0.05:0.2` and on under 0.03 % on flat or inclined ground.
"""
from __future__ import annotations

import functools

import torch

from tensegrity_sim.cone import project_onto_cone
from tensegrity_sim.friction_regularised import regularised_impulses


@functools.lru_cache(maxsize=32)
def _eye(n: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """Read-only identity (n, n), made once."""
    return torch.eye(n, dtype=dtype, device=device)


@functools.lru_cache(maxsize=32)
def _tangent_on_normal(ncon: int, device: torch.device) -> torch.Tensor:
    """Flat positions (2K,) in a transposed (3K x 3K) pass system of the entries (row 3k+1 and 3k+2, column 3k):
    contact k's tangent rows in its own normal column, i.e. [3k, 3k + 1..2] of the transpose. Made once."""
    k = torch.arange(ncon, device=device).view(ncon, 1)
    return (3 * k * (3 * ncon) + 3 * k + torch.tensor([1, 2], device=device)).view(-1)


#: Regularisation of the pass systems, relative to the mean Delassus diagonal over all contact spheres.
REG = 1e-4

#: Slip reversal (m/s) beyond which a sliding pass's solution is rejected (`solve_impulses`): kinetic
#: friction can at most stop a slip, so a solution whose friction drives a sliding contact backwards
#: faster than this is the ill-posed sliding system (the Painleve case: a steep rod whose friction row
#: cancels its normal row), not physics. Ordinary sliding overshoots by at most about mu g dt (0.1 m/s).
SLIP_REVERSAL_TOL_MPS = 5.0

#: Check every robot's final impulses (`implausible`) and re-solve the implausible ones by projected
#: Gauss-Seidel (`pgs_impulses`). False gives the solver as it was before the check (for comparisons).
FALLBACK = True

#: Per-robot bound on the final impulses (`implausible`): their total magnitude may be at most this many
#: times the impulse that would stop each live contact on its own. Contacts share loads, so a physical
#: solve can exceed 1: at most 5.5 in 38,400 solves of 64 thrown robots under random motor commands on
#: flat and inclined ground over 300 steps each (docs/sim_validation.md, Physics). The singular solves on the
#: step's edge gave 100 to 10^6 (impulses of 20-1,100 N s on a 0.72 kg robot).
IMPULSE_BOUND = 20.0

#: Velocity (m/s) added to each live contact's need in that bound, so that a contact resting with
#: nothing to stop (a need of ~g dt) may still carry the robot's weight and its tendons' pull.
STOP_FLOOR_MPS = 0.1

#: How far (m/s) a pushing contact's normal velocity may end from its target (`implausible`). By
#: complementarity it ends exactly there; the active-set passes miss by at most 0.58 m/s in those flat and
#: inclined runs, and by 4-48,000 m/s where their sliding systems were ill-posed on the step's edge.
PUSH_SEPARATION_TOL_MPS = 1.0

#: Work (J) the impulses may do beyond what the normal targets put in (`implausible`). A solution of the
#: contact model does none (its friction and impacts dissipate). The active-set passes did more in 2 of
#: 76,800 solves of flat and inclined throws (0.59 and 1.13 J: a 0.24 kg rod from rest to 2-3 m/s, so those
#: get the fallback too), and 0.9-10^9 J where they kicked or threw robots on the step's edge.
ENERGY_GAIN_TOL_J = 0.5

#: Sweeps of the projected Gauss-Seidel fallback (`pgs_impulses`).
PGS_SWEEPS = 30

#: Extra passes that turn each sliding contact's kinetic friction against the slip its impulses leave
#: (`solve_impulses`); 0: the contact-free slip's direction, as before issue 17's friction study.
FRICTION_PASSES = 0

#: Those passes stop when no friction direction moves by more than this (per component) and no contact
#: goes back to sticking.
FRICTION_TOL = 1e-6

#: The friction law (issue 17): "coulomb" (default), the cone mu lambda_n with stick or slip decided per
#: step by the passes above; "regularised", f_t = -mu f_n v_t / sqrt(|v_t|^2 + v_eps^2) solved implicitly
#: for the post-step slip (friction_regularised.py), the same law at every step. Only the torch step has
#: it (the fused kernel refuses it).
FRICTION_MODEL = "coulomb"

#: v_eps (m/s) of the regularised law: a contact held below the cone creeps at up to about this speed.
FRICTION_VEPS_MPS = 0.005

#: Fixed-point updates of the regularised law's tangential damping per step.
FRICTION_ITERATIONS = 6


def compact(active: torch.Tensor) -> tuple[torch.Tensor, int]:
    """Indices (B,K) of every robot's live contacts first (in contact order), K = the most live in any robot."""
    if active.shape[0] == 1:  # one robot (the SIL twin's case): its live contacts in order, in one op
        sel = active[0].nonzero().view(1, -1)
        return sel, sel.shape[1]
    k = int(active.sum(-1).max())
    return torch.argsort(~active, dim=-1, stable=True)[:, :k], k


def _normal_targets(vn: torch.Tensor, gap: torch.Tensor, eps: torch.Tensor, beta: torch.Tensor, dt: float,
                    spring: tuple | None) -> tuple:
    """The normal rows' targets minus the contact-free normal velocity vn (B,K), and the spring's rate
    k dt + c (None for the per-step restitution / Baumgarte rule). Compliant rows (module doc): the
    implicit spring-damper lambda_n = dt (k pen+ - c v_n+) with k = omega^2 / D_nn and
    c = 2 zeta omega / D_nn per unit effective mass 1 / D_nn."""
    if spring is None:
        return -eps * vn + beta * torch.relu(-gap) / dt - vn, None
    k2, c2 = spring
    rate = k2 * dt + c2
    return k2 * torch.relu(-gap) / rate - vn, rate


def _solve_pass(eye_c: torch.Tensor, d_minus_eye_t: torch.Tensor, rhs_c: torch.Tensor, active: torch.Tensor,
                slide: torch.Tensor | None, direction: torch.Tensor | None, mu: torch.Tensor,
                gam: torch.Tensor) -> tuple:
    """One pass of `solve_impulses`: assemble the pass system for this active set and solve it.

    Returns (row_eq, system, target, lu, piv, lam); the caller keeps them for the refinement.
    """
    b, ncon = active.shape
    stick = active if slide is None else active & ~slide
    row_eq = torch.stack((active, stick, stick), dim=-1).reshape(b, 3 * ncon).to(d_minus_eye_t.dtype)
    # Equality rows take the (regularised) Delassus row; the others are fixed impulses:
    # identity rows, plus lambda_t - mu_k lambda_n d = 0 on sliding contacts.
    system_t = torch.addcmul(eye_c, row_eq.view(b, 1, 3 * ncon), d_minus_eye_t)
    if slide is not None:
        # Sliding contact k: its tangent rows' entries in its own normal column become -mu_k d; in
        # the transposed system those are the flat positions `_tangent_on_normal` (K,2).
        at = _tangent_on_normal(ncon, d_minus_eye_t.device)
        flat = system_t.view(b, -1)
        now = flat.index_select(1, at).view(b, ncon, 2)
        kinetic = torch.where((slide & active).unsqueeze(-1), (-mu * gam).unsqueeze(-1) * direction, now)
        flat.index_copy_(1, at, kinetic.view(b, 2 * ncon))
    system = system_t.mT
    target = (rhs_c * row_eq).unsqueeze(-1)
    lu, piv, _ = torch.linalg.lu_factor_ex(system)
    lam = torch.linalg.lu_solve(lu, piv, target)
    return row_eq, system, target, lu, piv, lam


def solve_impulses(dmat: torch.Tensor, vc: torch.Tensor, gap: torch.Tensor, mu: torch.Tensor,
                   eps: torch.Tensor, beta: torch.Tensor, gam: torch.Tensor, dt: float,
                   passes: int, mean_diag: torch.Tensor, spring: tuple | None = None) -> torch.Tensor:
    """Contact impulses (B,3K) in the contact frames (n, t1, t2 per contact), N s.

    dmat (B,3K,3K) Delassus matrix (modified in place), vc (B,K,3) contact velocities of the
    contact-free update (m/s), gap (B,K) m (>= 0 for an inactive slot), mu (B,K) or (B,1), eps, beta
    and gam (B,1); mean_diag (B,) the mean Delassus diagonal over every contact sphere of the robot,
    live or not (the regularisation's scale: batch-independent, and the same as in the full solve).
    spring (omega^2, 2 zeta omega) (B,1) each (physics.CONTACT_MODEL "spring", contact_rates.py) replaces
    the restitution / Baumgarte target by the implicit spring-damper lambda_n = dt (k pen+ - c v_n+),
    k = omega^2 / D_nn, c = 2 zeta omega / D_nn: normal target omega^2 pen / (omega^2 dt + 2 zeta omega)
    and the compliance 1 / (dt (omega^2 dt + 2 zeta omega)) times D_nn added to each normal diagonal entry
    (kept by the refinement, the checks and the fallback: it is the model, not a regularisation).
    """
    b, ncon = gap.shape
    dtype, dev = dmat.dtype, dmat.device
    vn, vt = vc[..., 0], vc[..., 1:]
    if FRICTION_MODEL != "coulomb":
        return _regularised(dmat, vc, gap, mu, eps, beta, dt, mean_diag, spring)
    b_n, rate = _normal_targets(vn, gap, eps, beta, dt, spring)
    diag = dmat.diagonal(dim1=1, dim2=2)
    if rate is not None:
        diag[:, 0::3] *= 1.0 + 1.0 / (dt * rate)
    rhs_c = torch.cat((b_n.unsqueeze(-1), -vt), dim=-1).reshape(b, 3 * ncon)

    active = gap < 0
    reg = REG * mean_diag
    eye_c = _eye(3 * ncon, dtype, dev)
    # The pass systems are assembled transposed (row-major transpose = column-major system, LAPACK's
    # layout, so lu_factor does not copy) as I + mask * (D_reg - I): one fused op instead of a where.
    # D is symmetric (a Gram matrix minus F^T F; bitwise so from the BLAS here, and to rounding
    # anywhere), so D^T is read as D, in memory order: 2-2.5x faster than reading D transposed.
    diag += (reg - 1.0).view(b, 1)
    d_minus_eye_t = dmat
    # Contacts switched to kinetic friction, their friction directions, and robots whose sliding system
    # was ill-posed: None until the first one in any robot (Python flags instead of an all-False mask and
    # a sync on it every pass; the same arithmetic where they are set).
    slide = direction = ill_posed = None
    for it in range(max(passes, 1)):
        row_eq, system, target, lu, piv, lam = _solve_pass(eye_c, d_minus_eye_t, rhs_c, active, slide, direction,
                                                           mu, gam)
        if it == 0:
            lam_stick, active_stick = lam, active
        elif slide is not None:
            reverses = _reverses_slip(d_minus_eye_t, reg, lam, vt, slide & active, direction)
            ill_posed = reverses if ill_posed is None else ill_posed | reverses
        if it == passes - 1:
            break
        lam3 = lam.reshape(b, ncon, 3)
        ln, lt = lam3[..., 0], lam3[..., 1:]
        still = active & (ln > 0)
        ltn = torch.linalg.vector_norm(lt, dim=-1)
        new_slide = still & (ltn > mu * ln) if slide is None else still & ~slide & (ltn > mu * ln)
        if not bool(((still != active) | new_slide).any()):
            break  # the active set is settled: another pass would solve the same system
        active = still
        if bool(new_slide.any()):
            # Kinetic friction opposes the slip velocity (the stick solution's direction can point
            # anywhere when two contacts of one rod share a nearly singular block).
            vtn = torch.linalg.vector_norm(vt, dim=-1, keepdim=True)
            opposing = torch.where(vtn > 1e-9, -vt / (vtn + 1e-30), lt / (ltn.unsqueeze(-1) + 1e-30))
            direction = torch.where(new_slide.unsqueeze(-1), opposing, 0.0 if direction is None else direction)
            slide = new_slide if slide is None else slide | new_slide
    if FRICTION_PASSES and slide is not None:
        # Kinetic friction along the slip the impulses leave (maximal dissipation), solved to a fixed
        # point: the first passes take the direction of the contact-free slip, which the other
        # contacts' impulses (two caps on one rod) can turn or reverse. Per pass, each sliding
        # contact's friction direction becomes the one opposing its slip after the impulses; a contact
        # whose friction drove its slip past zero sticks again.
        for _ in range(FRICTION_PASSES):
            sl = slide & active
            dv = torch.bmm(d_minus_eye_t, lam) + (1.0 - reg).view(b, 1, 1) * lam
            vt_after = vt + dv.view(b, ncon, 3)[..., 1:]
            back = sl & ((vt_after * direction).sum(-1) > 0)
            vtn = torch.linalg.vector_norm(vt_after, dim=-1, keepdim=True)
            turned = torch.where((sl & ~back & (vtn[..., 0] > 1e-9)).unsqueeze(-1), -vt_after / (vtn + 1e-30),
                                 direction)
            moved = (turned - direction).abs().amax(-1) > FRICTION_TOL
            if not bool((back | moved).any()):
                break
            slide, direction = slide & ~back, turned
            row_eq, system, target, lu, piv, lam = _solve_pass(eye_c, d_minus_eye_t, rhs_c, active, slide,
                                                               direction, mu, gam)
    # One refinement against the unregularised rows: the regularisation keeps nearly singular
    # contact sets stable, the refinement removes the creep it would cause.
    residual = torch.baddbmm(target, system, lam, alpha=-1.0) + (reg.view(b, 1) * row_eq).unsqueeze(-1) * lam
    lam = (lam + torch.linalg.lu_solve(lu, piv, residual)).squeeze(-1)
    if ill_posed is not None and bool(ill_posed.any()):
        # Where a sliding system was ill-posed, fall back to the sticking solution of the first pass,
        # projected onto the cone below (bounded: what the contacts needed to stop every slip).
        lam = torch.where(ill_posed.view(b, 1), lam_stick.squeeze(-1), lam)
        active = torch.where(ill_posed.view(b, 1), active_stick, active)
    out = project_onto_cone(lam, active, mu)
    if not FALLBACK:
        return out
    live = gap < 0
    bad = implausible(out, rhs_c, vc, d_minus_eye_t, reg, live)
    if bool(bad.any()):
        # The active-set passes gave impulses no physical contact set needs (module doc): those robots
        # get the projected Gauss-Seidel solution instead; every other robot keeps its impulses bitwise.
        idx = bad.nonzero().squeeze(-1)
        # Only their own live contacts enter the sweeps (an inactive slot's impulse stays 0 anyway).
        sel, k2 = compact(live.index_select(0, idx))
        if k2 == 0:  # non-finite robots without a live contact: nothing to solve
            return out
        rows = (3 * sel.unsqueeze(-1) + torch.arange(3, device=dev)).reshape(-1, 3 * k2)  # (F,3K')
        dsub = d_minus_eye_t.index_select(0, idx).gather(1, rows.unsqueeze(-1).expand(-1, -1, 3 * ncon))
        dsub = dsub.gather(2, rows.unsqueeze(1).expand(-1, 3 * k2, -1))
        dsub = dsub + (1.0 - reg.index_select(0, idx)).view(-1, 1, 1) * _eye(3 * k2, dtype, dev)
        sub = pgs_impulses(dsub, rhs_c.index_select(0, idx).gather(1, rows),
                           live.index_select(0, idx).gather(1, sel),
                           mu.expand(b, ncon).index_select(0, idx).gather(1, sel), gam.expand(b, 1).index_select(0, idx))
        pgs = torch.zeros(idx.shape[0], 3 * ncon, dtype=dtype, device=dev).scatter(1, rows, sub)
        out = out.index_put((idx,), pgs)
    return out


def _regularised(dmat: torch.Tensor, vc: torch.Tensor, gap: torch.Tensor, mu: torch.Tensor, eps: torch.Tensor,
                 beta: torch.Tensor, dt: float, mean_diag: torch.Tensor, spring: tuple | None) -> torch.Tensor:
    """`solve_impulses` under FRICTION_MODEL "regularised" (friction_regularised.py): the same normal rows."""
    if FRICTION_MODEL != "regularised":
        raise ValueError(f"contact.FRICTION_MODEL must be 'coulomb' or 'regularised', got {FRICTION_MODEL!r}")
    b_n, rate = _normal_targets(vc[..., 0], gap, eps, beta, dt, spring)
    d_nn = dmat.diagonal(dim1=1, dim2=2)[:, 0::3]
    comp_n = torch.zeros_like(d_nn) if rate is None else d_nn / (dt * rate)
    return regularised_impulses(dmat, vc, gap, mu, b_n, comp_n, REG * mean_diag, FRICTION_VEPS_MPS,
                                FRICTION_ITERATIONS)


def _reverses_slip(d_minus_eye_t: torch.Tensor, reg: torch.Tensor, lam: torch.Tensor, vt: torch.Tensor,
                   sliding: torch.Tensor, direction: torch.Tensor) -> torch.Tensor:
    """(B,) bool: robots where the impulses lam (B,3K,1) drive a sliding contact (mask (B,K)) along its
    friction direction (B,K,2), i.e. back against its slip velocity vt (B,K,2) m/s, faster than
    SLIP_REVERSAL_TOL_MPS. `d_minus_eye_t` is D - (1 - reg) I as `solve_impulses` keeps it (D symmetric)."""
    b, ncon = sliding.shape
    dv = torch.bmm(d_minus_eye_t, lam) + (1.0 - reg).view(b, 1, 1) * lam            # D lam, (B,3K,1)
    vt_after = vt + dv.view(b, ncon, 3)[..., 1:]
    reversal = (vt_after * direction).sum(-1)                                          # m/s along friction
    return (sliding & (reversal > SLIP_REVERSAL_TOL_MPS)).any(-1)


def implausible(lam: torch.Tensor, rhs: torch.Tensor, vc: torch.Tensor, d_minus_eye_t: torch.Tensor,
                reg: torch.Tensor, live: torch.Tensor) -> torch.Tensor:
    """(B,) bool: robots whose final impulses lam (B,3K) no physical contact set would give, or not finite.

    rhs (B,3K) is the velocity change (m/s) the sticking targets ask of each contact (n, t1, t2): its
    approach and slip, the restitution and Baumgarte terms, and gravity through the contact-free
    velocity vc (B,K,3); live (B,K) marks the touching contacts; `d_minus_eye_t` is D - (1 - reg) I as
    `solve_impulses` keeps it. Three checks, each with a wide margin over ordinary solves (module doc):
    * the impulses add up to more than IMPULSE_BOUND times the impulse that would stop each live
      contact on its own, sum_k (|rhs_k| + STOP_FLOOR_MPS) / D_kk (1 / D_kk: the effective mass at
      the contact along its normal, kg);
    * a pushing contact (lambda_n > 0) ends more than PUSH_SEPARATION_TOL_MPS from its normal target
      (by complementarity it moves at exactly its target);
    * the impulses do more work, lambda . (vc + vc+) / 2 (J: the change of the step's kinetic energy
      form 1/2 v^T A v that they cause), than ENERGY_GAIN_TOL_J beyond what the normal targets put in,
      sum_k lambda_n,k max(target_n,k, 0): sticking, kinetic friction and inelastic impacts dissipate.
    A mask only: no gradient flows through it."""
    if torch.is_grad_enabled():  # entering no_grad costs as much as two of the ops below
        with torch.no_grad():
            return implausible(lam, rhs, vc, d_minus_eye_t, reg, live)
    b, ncon = live.shape
    lam3, rhs3 = lam.view(b, ncon, 3), rhs.view(b, ncon, 3)
    keep = (1.0 - reg).view(b, 1)
    dv = torch.baddbmm((keep * lam).unsqueeze(-1), d_minus_eye_t, lam.unsqueeze(-1))      # D lam (B,3K,1)
    d_nn = d_minus_eye_t.diagonal(dim1=1, dim2=2)[:, 0::3] + keep                        # 1/kg
    # sum_k |lambda_k| - IMPULSE_BOUND sum_k (|rhs_k| + floor) / D_kk over the live contacts (N s).
    stop = ((torch.linalg.vector_norm(rhs3, dim=-1) + STOP_FLOOR_MPS) * live / d_nn).sum(-1)
    over = torch.linalg.vector_norm(lam3, dim=-1).sum(-1) - IMPULSE_BOUND * stop
    # The final impulses push only on active (live) contacts, so lambda_n > 0 marks the pushing ones.
    ln = lam3[..., 0]
    dv_n = dv.view(b, ncon, 3)[..., 0]
    miss = ((dv_n - rhs3[..., 0]).abs() * (ln > 0)).amax(-1)                              # m/s
    # Work lambda . (vc + vc+) / 2 minus what the normal targets (rhs_n + vc_n) put in (J).
    work = torch.bmm(lam.unsqueeze(1), torch.add(vc.reshape(b, 3 * ncon, 1), dv, alpha=0.5)).view(b)
    gain = work - (ln * torch.relu(rhs3[..., 0] + vc[..., 0])).sum(-1)
    # x <= tol exactly when x - tol <= 0 (a difference is 0 only between equal numbers), and NaN
    # compares false: a non-finite solve is implausible.
    bounds = _bounds(PUSH_SEPARATION_TOL_MPS, ENERGY_GAIN_TOL_J, lam.dtype, lam.device)
    return ~(torch.stack((over, miss, gain), -1) <= bounds).all(-1)


@functools.lru_cache(maxsize=8)
def _bounds(push_tol: float, energy_tol: float, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """`implausible`'s bounds (0, push_tol, energy_tol) on (over, miss, gain), made once."""
    return torch.tensor([0.0, push_tol, energy_tol], dtype=dtype, device=device)


def pgs_impulses(dmat: torch.Tensor, rhs: torch.Tensor, live: torch.Tensor, mu: torch.Tensor,
                 gam: torch.Tensor, sweeps: int | None = None) -> torch.Tensor:
    """Contact impulses (F,3K) by projected Gauss-Seidel on the Delassus system: the robust fallback.

    dmat (F,3K,3K) the (unregularised) Delassus matrix, rhs (F,3K) the velocity changes the targets ask
    (as in `implausible`), live (F,K) bool, mu (F,K), gam (F,1) the kinetic/static friction ratio.
    Contact by contact, `sweeps` times (default PGS_SWEEPS): the normal impulse that meets the normal
    target given the others' impulses, clamped at 0 (a contact only pushes); then the tangential
    impulse that stops the slip, and if that leaves the cone mu lambda_n, kinetic friction
    gam mu lambda_n along it. Every iterate lies in the cone, so no final projection can unbalance it
    (what broke the active-set solve), and a singular D (two contacts on one rod, inconsistent
    Baumgarte targets on the step's edge) only slows convergence instead of giving huge impulses.
    Hand-written: no batched, differentiable cone-LCP solver is available for torch."""
    f, ncon = live.shape
    sweeps = PGS_SWEEPS if sweeps is None else sweeps
    act = live.to(dmat.dtype)
    cols = [dmat[:, :, 3 * k:3 * k + 3] for k in range(ncon)]                 # (F,3K,3) each
    d_n = [dmat[:, 3 * k, 3 * k] for k in range(ncon)]                        # (F,)
    d_tt = [dmat[:, 3 * k + 1:3 * k + 3, 3 * k + 1:3 * k + 3] for k in range(ncon)]
    d_tn = [dmat[:, 3 * k + 1:3 * k + 3, 3 * k] for k in range(ncon)]       # (F,2)
    t_inv = [torch.linalg.inv(m) for m in d_tt]                               # well-conditioned 2 x 2
    lam = [dmat.new_zeros(f, 3) for _ in range(ncon)]
    w = dmat.new_zeros(f, 3 * ncon)                                           # D lam: velocity changes
    for _ in range(sweeps):
        for k in range(ncon):
            old = lam[k]
            wk = w[:, 3 * k:3 * k + 3]
            ln = torch.relu(old[:, 0] + (rhs[:, 3 * k] - wk[:, 0]) / d_n[k]) * act[:, k]
            # Tangential rows with the new normal impulse in place of the old one.
            r_t = rhs[:, 3 * k + 1:3 * k + 3] - wk[:, 1:] - d_tn[k] * (ln - old[:, 0]).unsqueeze(-1)
            lt = old[:, 1:] + (t_inv[k] @ r_t.unsqueeze(-1)).squeeze(-1)
            ltn = torch.linalg.vector_norm(lt, dim=-1)
            limit = mu[:, k] * ln
            lt = torch.where((ltn > limit).unsqueeze(-1), lt * (gam[:, 0] * limit / (ltn + 1e-30)).unsqueeze(-1), lt)
            new = torch.cat((ln.unsqueeze(-1), lt * act[:, k:k + 1]), dim=-1)
            w = w + (cols[k] @ (new - old).unsqueeze(-1)).squeeze(-1)
            lam[k] = new
    return torch.stack(lam, dim=1).reshape(f, 3 * ncon)
