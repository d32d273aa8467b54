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
back to the first pass's sticking impulses, projected onto the cone (sim/README.md, Physics).
"""
from __future__ import annotations

import functools

import torch


@functools.lru_cache(maxsize=32)
def _eye(n: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """Read-only identity (n, n), made once."""
    return torch.eye(n, dtype=dtype, device=device)


#: Regularisation of the pass systems, relative to the mean Delassus diagonal over all contact spheres.
REG = 1e-4

#: Slip reversal (m/s) beyond which a sliding pass's solution is rejected (`solve_impulses`): kinetic
#: friction can at most stop a slip, so a solution whose friction drives a sliding contact backwards
#: faster than this is the ill-posed sliding system (the Painleve case: a steep rod whose friction row
#: cancels its normal row), not physics. Ordinary sliding overshoots by at most about mu g dt (0.1 m/s).
SLIP_REVERSAL_TOL_MPS = 5.0


def compact(active: torch.Tensor) -> tuple[torch.Tensor, int]:
    """Indices (B,K) of every robot's live contacts first (in contact order), K = the most live in any robot."""
    k = int(active.sum(-1).max())
    return torch.argsort(~active, dim=-1, stable=True)[:, :k], k


def solve_impulses(dmat: torch.Tensor, vc: torch.Tensor, gap: torch.Tensor, mu: torch.Tensor,
                   eps: torch.Tensor, beta: torch.Tensor, gam: torch.Tensor, dt: float,
                   passes: int, mean_diag: torch.Tensor) -> torch.Tensor:
    """Contact impulses (B,3K) in the contact frames (n, t1, t2 per contact), N s.

    dmat (B,3K,3K) Delassus matrix (modified in place), vc (B,K,3) contact velocities of the
    contact-free update (m/s), gap (B,K) m (>= 0 for an inactive slot), mu (B,K) or (B,1), eps, beta
    and gam (B,1); mean_diag (B,) the mean Delassus diagonal over every contact sphere of the robot,
    live or not (the regularisation's scale: batch-independent, and the same as in the full solve).
    """
    b, ncon = gap.shape
    dtype, dev = dmat.dtype, dmat.device
    vn, vt = vc[..., 0], vc[..., 1:]
    b_n = -eps * vn + beta * torch.relu(-gap) / dt - vn
    rhs_c = torch.cat((b_n.unsqueeze(-1), -vt), dim=-1).reshape(b, 3 * ncon)

    active = gap < 0
    diag = dmat.diagonal(dim1=1, dim2=2)
    reg = REG * mean_diag
    eye_c = _eye(3 * ncon, dtype, dev)
    # The pass systems are assembled transposed (row-major transpose = column-major system, LAPACK's
    # layout, so lu_factor does not copy) as I + mask * (D_reg - I): one fused op instead of a where.
    # D is symmetric (a Gram matrix minus F^T F; bitwise so from the BLAS here, and to rounding
    # anywhere), so D^T is read as D, in memory order: 2-2.5x faster than reading D transposed.
    diag += (reg - 1.0).view(b, 1)
    d_minus_eye_t = dmat
    slide = torch.zeros_like(active)
    direction = torch.zeros_like(vt)
    ill_posed = torch.zeros(b, dtype=torch.bool, device=dev)
    for it in range(max(passes, 1)):
        stick = active & ~slide
        row_eq = torch.stack((active, stick, stick), dim=-1).reshape(b, 3 * ncon).to(dtype)
        # Equality rows take the (regularised) Delassus row; the others are fixed impulses:
        # identity rows, plus lambda_t - mu_k lambda_n d = 0 on sliding contacts.
        system_t = torch.addcmul(eye_c, row_eq.view(b, 1, 3 * ncon), d_minus_eye_t)
        if bool(slide.any()):
            sliding = slide & active
            idx = torch.arange(ncon, device=dev)
            sv = system_t.view(b, ncon, 3, ncon, 3)  # transposed: [column block, column, row block, row]
            for row in (1, 2):
                sv[:, idx, 0, idx, row] = torch.where(sliding, -mu * gam * direction[..., row - 1],
                                                      sv[:, idx, 0, idx, row])
        system = system_t.mT
        target = (rhs_c * row_eq).unsqueeze(-1)
        lu, piv, _ = torch.linalg.lu_factor_ex(system)
        lam = torch.linalg.lu_solve(lu, piv, target)
        if it == 0:
            lam_stick, active_stick = lam, active
        elif bool(slide.any()):
            ill_posed = ill_posed | _reverses_slip(d_minus_eye_t, reg, lam, vt, slide & active, direction)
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
    residual = torch.baddbmm(target, system, lam, alpha=-1.0) + (reg.view(b, 1) * row_eq).unsqueeze(-1) * lam
    lam = (lam + torch.linalg.lu_solve(lu, piv, residual)).squeeze(-1)
    if bool(ill_posed.any()):
        # Where a sliding system was ill-posed, fall back to the sticking solution of the first pass,
        # projected onto the cone below (bounded: what the contacts needed to stop every slip).
        lam = torch.where(ill_posed.view(b, 1), lam_stick.squeeze(-1), lam)
        active = torch.where(ill_posed.view(b, 1), active_stick, active)
    lam3 = lam.reshape(b, ncon, 3)
    act = active.to(dtype)
    ln = torch.relu(lam3[..., 0]) * act
    lt = lam3[..., 1:] * act.unsqueeze(-1)
    ltn = torch.linalg.vector_norm(lt, dim=-1)
    limit = mu * ln
    scale = torch.where(ltn > limit, limit / (ltn + 1e-30), torch.ones_like(ltn))
    return torch.cat((ln.unsqueeze(-1), lt * scale.unsqueeze(-1)), dim=-1).reshape(b, 3 * ncon)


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
