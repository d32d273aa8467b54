"""A regularised, velocity-continuous friction law solved implicitly (contact.FRICTION_MODEL "regularised").

The default law (contact.FRICTION_MODEL "coulomb") decides stick or slip once per step and caps the
tangential impulse at mu lambda_n: how far a lightly loaded cap slides then depends on the step (issue
17, docs/sim_validation.md "Convergence in the physics step"). This law replaces the cone by
    f_t = -mu f_n v_t+ / sqrt(|v_t+|^2 + v_eps^2),
a force (so lambda_t = dt f_t, lambda_n = dt f_n) that is continuous in the post-step slip v_t+, with
v_eps (m/s, contact.FRICTION_VEPS_MPS) a physical velocity: nothing in it depends on dt. The price is
creep: a contact held by a tangential load f_t < mu f_n slides at v_eps r / sqrt(1 - r^2), r = f_t / (mu f_n)
(sim/bench/friction_creep.py measures it on the robot at rest).

Per contact the law is a tangential damping lambda_t = -c v_t+ with c = mu lambda_n / sqrt(|v_t+|^2 + v_eps^2)
(kg). With c fixed the step is linear: every live contact's tangential rows become c (D lambda + v_t)_t +
lambda_t = 0, which is (D + diag(1/c)) lambda = -v on them (symmetric positive definite for c > 0, and the
identity row lambda_t = 0 at c = 0, a contact carrying no load). The normal rows are those of
contact.solve_impulses (the per-step target or, with physics.CONTACT_MODEL "spring", the compliant
spring-damper), with its active set: contacts that pull are dropped.

The solve, in two stages:
* a fixed point on c, FRICTION_ITERATIONS times (contact.FRICTION_ITERATIONS): after a solve, each
  contact's slip without its own friction, v* = v_t+ - D_tt lambda_t, and its tangential effective
  compliance along v*, d = v*^T D_tt v* / |v*|^2, give the slip s = |v_t+| of that contact alone as the
  root of the monotone (increasing, concave) equation s + d mu lambda_n s / sqrt(s^2 + v_eps^2) = |v*| on
  [0, |v*|] (bisection, BISECTIONS halvings, then two Newton steps that carry its gradient); then
  c = mu lambda_n / sqrt(s^2 + v_eps^2) and the step is solved again. This is block Jacobi on the contacts:
  a good start, but on strongly coupled contacts (three caps on one body) it stalls with some contacts
  far off the law (up to 25 times the cone in a random test);
* then NEWTON_ITERATIONS Newton steps on the whole law G(lambda) = 0 (live normal rows (D lambda)_n - b_n,
  live tangential rows lambda_t + mu lambda_n v_t+ / sqrt(|v_t+|^2 + v_eps^2)), with its exact Jacobian,
  each step halved until |G| falls (LINE_SEARCH times at most); contacts that pull are dropped. On 64
  random cases of three coupled contacts the law then holds to a median 5e-7 and at most 0.7 % of
  mu lambda_n (tests/python/sim/test_friction_regularised.py). All of it is differentiable (the line
  search's choice of step is not, as the active set is not).

Hand-written: no batched, differentiable solver of this friction law exists for torch. The regularisation
REG (relative to the mean Delassus diagonal) is added to every diagonal entry, as in the pass systems of
contact.solve_impulses, to keep two caps of one rod (a nearly singular D) well-posed; there is no
refinement against it here (the tangential compliance 1/c is the model's own and much larger).
"""
from __future__ import annotations

import torch

from tensegrity_sim.cone import project_onto_cone

#: Halvings of [0, |v*|] per contact and fixed-point iteration: |v*| / 2^30 (under 1 nm/s at 1 m/s).
BISECTIONS = 30

#: Re-solves per fixed-point iteration that drop contacts whose normal impulse pulls.
ACTIVE_SET_PASSES = 4

#: Newton steps on the whole contact set after the fixed point (`_newton`), and halvings per step.
NEWTON_ITERATIONS = 8
LINE_SEARCH = 6


def _slip_alone(vstar: torch.Tensor, a: torch.Tensor, v_eps: float) -> torch.Tensor:
    """Root s in [0, vstar] of s + a s / sqrt(s^2 + v_eps^2) = vstar (all (B,K), a >= 0, vstar >= 0)."""
    with torch.no_grad():
        lo = torch.zeros_like(vstar)
        hi = vstar.clone()
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            over = mid + a * mid / torch.sqrt(mid * mid + v_eps * v_eps) > vstar
            hi = torch.where(over, mid, hi)
            lo = torch.where(over, lo, mid)
        s = 0.5 * (lo + hi)
    for _ in range(2):  # Newton from the bracketed root: the same value to rounding, and its gradient
        root = torch.sqrt(s * s + v_eps * v_eps)
        g = s + a * s / root - vstar
        dg = 1.0 + a * (v_eps * v_eps) / (root * root * root)
        s = s - g / dg
    return s.clamp(min=0.0)


def regularised_impulses(dmat: torch.Tensor, vc: torch.Tensor, gap: torch.Tensor, mu: torch.Tensor,
                         b_n: torch.Tensor, comp_n: torch.Tensor, reg: torch.Tensor, v_eps: float,
                         iterations: int) -> torch.Tensor:
    """Contact impulses (B,3K) (n, t1, t2 per contact, N s) under the regularised law (module doc).

    dmat (B,3K,3K) the Delassus matrix (not modified), vc (B,K,3) the contact-free contact velocities
    (m/s), gap (B,K) m, mu (B,K) or (B,1), b_n (B,K) the normal rows' targets minus the contact-free
    normal velocity (as contact.solve_impulses forms them), comp_n (B,K) the normal compliance added to
    each normal diagonal entry (0 for the per-step rule), reg (B,) the diagonal regularisation,
    v_eps > 0 (m/s), iterations >= 1 fixed-point updates of the tangential damping."""
    if not v_eps > 0:
        raise ValueError(f"contact.FRICTION_VEPS_MPS must be a velocity > 0 m/s, got {v_eps!r}")
    b, ncon = gap.shape
    dtype, dev = dmat.dtype, dmat.device
    nc = 3 * ncon
    vt = vc[..., 1:]
    mu = mu.expand(b, ncon)
    d_reg = (dmat + reg.view(b, 1, 1) * torch.eye(nc, dtype=dtype, device=dev)
             + torch.diag_embed(_normal_only(comp_n).reshape(b, nc)))
    rhs = torch.cat((b_n.unsqueeze(-1), -vt), dim=-1).reshape(b, nc, 1)
    eye = torch.eye(nc, dtype=dtype, device=dev).expand(b, nc, nc)
    d_tt = torch.stack([dmat[:, 3 * k + 1:3 * k + 3, 3 * k + 1:3 * k + 3] for k in range(ncon)], dim=1)  # (B,K,2,2)
    active = gap < 0
    c = torch.zeros(b, ncon, dtype=dtype, device=dev)  # no friction in the first solve
    lam = None
    for it in range(iterations + 1):
        lam = _solve(d_reg, rhs, eye, active, c)
        for _ in range(ACTIVE_SET_PASSES):  # drop pulling contacts, as contact.solve_impulses' passes do
            pulling = active & (lam.view(b, ncon, 3)[..., 0] <= 0)
            if not bool(pulling.any()):
                break
            active = active & ~pulling
            lam = _solve(d_reg, rhs, eye, active, c)
        if it == iterations:
            break
        lam3 = lam.view(b, ncon, 3)
        ln = torch.relu(lam3[..., 0]) * active.to(dtype)
        lt = lam3[..., 1:]
        vt_after = vt + torch.bmm(dmat, lam).view(b, ncon, 3)[..., 1:]
        vstar = vt_after - (d_tt @ lt.unsqueeze(-1)).squeeze(-1)                 # slip without own friction
        vs = torch.linalg.vector_norm(vstar, dim=-1)
        # d along v*: where v* vanishes, any direction gives s = 0; the mean of D_tt's diagonal stands in.
        quad = (vstar.unsqueeze(-2) @ d_tt @ vstar.unsqueeze(-1)).view(b, ncon)
        d_along = torch.where(vs > 1e-12, quad / (vs * vs + 1e-300), 0.5 * d_tt.diagonal(dim1=-2, dim2=-1).sum(-1))
        s = _slip_alone(vs, d_along * mu * ln, v_eps)
        c = mu * ln / torch.sqrt(s * s + v_eps * v_eps)
    lam, active = _newton(d_reg, vc, rhs, eye, active, mu, v_eps, NEWTON_ITERATIONS, lam)
    # The law keeps |lambda_t| < mu lambda_n at its fixed point; the projection only guards the
    # iterate the loop ends on.
    return project_onto_cone(lam, active, mu)


def _law_residual(d_reg: torch.Tensor, vc: torch.Tensor, rhs: torch.Tensor, active: torch.Tensor,
                  w: torch.Tensor, v_eps: float, lam: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(G (B,K,3), post-step tangential slip (B,K,2), rho (B,K,1)) of the law with the friction bound
    w = mu lambda_n (B,K) held: live normal rows (D lambda)_n - b_n, live tangential rows
    lambda_t + w v_t+ / sqrt(|v_t+|^2 + v_eps^2), inactive contacts lambda."""
    b, ncon = active.shape
    dv = torch.bmm(d_reg, lam).view(b, ncon, 3)
    lam3 = lam.view(b, ncon, 3)
    vt = vc[..., 1:] + dv[..., 1:]
    rho = torch.sqrt((vt * vt).sum(-1, keepdim=True) + v_eps * v_eps)
    g_n = dv[..., 0] - rhs.view(b, ncon, 3)[..., 0]
    g_t = lam3[..., 1:] + w.unsqueeze(-1) * vt / rho
    g = torch.cat((g_n.unsqueeze(-1), g_t), dim=-1)
    return torch.where(active.unsqueeze(-1), g, lam3), vt, rho


def _newton(d_reg: torch.Tensor, vc: torch.Tensor, rhs: torch.Tensor, eye: torch.Tensor, active: torch.Tensor,
            mu: torch.Tensor, v_eps: float, iterations: int, lam: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Newton on the whole contact set from lam (B,3K,1), the friction bound mu lambda_n taken from each
    iterate (its own derivative left out), each step halved up to LINE_SEARCH times until |G| falls;
    contacts whose normal impulse pulls are dropped after each step. Returns (lambda, active)."""
    b, ncon = active.shape
    nc = 3 * ncon
    dtype = d_reg.dtype
    eye3 = torch.eye(3, dtype=dtype, device=d_reg.device)
    for _ in range(iterations):
        act = active.to(dtype)
        w = mu * torch.relu(lam.view(b, ncon, 3)[..., 0]) * act
        g, vt, rho = _law_residual(d_reg, vc, rhs, active, w, v_eps, lam)
        # Row blocks of the Jacobian per contact: S_k D_reg's rows + (I - S_k's selector), with
        # S_k = diag(1, w H) on a live contact (H = I / rho - v v^T / rho^3, the law's slope) and 0 off.
        h = eye3[1:, 1:] / rho.unsqueeze(-1) - vt.unsqueeze(-1) * vt.unsqueeze(-2) / rho.unsqueeze(-1) ** 3
        sblk = torch.zeros(b, ncon, 3, 3, dtype=dtype, device=d_reg.device)
        sblk[..., 0, 0] = 1.0
        sblk[..., 1:, 1:] = w.view(b, ncon, 1, 1) * h
        sblk = sblk * act.view(b, ncon, 1, 1)
        keep = torch.stack((1.0 - act, torch.ones_like(act), torch.ones_like(act)), -1).reshape(b, nc, 1)
        jac = (sblk @ d_reg.view(b, ncon, 3, nc)).reshape(b, nc, nc) + keep * eye
        # The bound's own slope: d(w v_t / rho) / d lambda_n = mu v_t / rho on a pushing live contact.
        pushing = (act * (lam.view(b, ncon, 3)[..., 0] > 0).to(dtype)).unsqueeze(-1)
        own = (mu.unsqueeze(-1) * vt / rho * pushing)                                # (B,K,2)
        jac = jac + _own_columns(own, ncon)
        step = torch.linalg.solve(jac, -g.reshape(b, nc, 1))
        norm0 = torch.linalg.vector_norm(g.reshape(b, nc), dim=-1)
        alpha = torch.ones(b, 1, 1, dtype=dtype, device=d_reg.device)
        done = torch.zeros(b, dtype=torch.bool, device=d_reg.device)
        for _ in range(LINE_SEARCH):
            trial = lam + alpha * step
            w_t = mu * torch.relu(trial.view(b, ncon, 3)[..., 0]) * act
            g_t = _law_residual(d_reg, vc, rhs, active, w_t, v_eps, trial)[0]
            better = torch.linalg.vector_norm(g_t.reshape(b, nc), dim=-1) < norm0
            done = done | better
            if bool(done.all()):
                break
            alpha = torch.where(done.view(b, 1, 1), alpha, 0.5 * alpha)
        lam = lam + alpha * step
        active = active & (lam.view(b, ncon, 3)[..., 0] > 0)
    return lam, active


def _own_columns(own: torch.Tensor, ncon: int) -> torch.Tensor:
    """(B,3K,3K) with own[k] (B,K,2) at rows 3k+1..3k+2 of column 3k, zeros elsewhere."""
    b = own.shape[0]
    blk = torch.zeros(b, ncon, 3, ncon, 3, dtype=own.dtype, device=own.device)
    idx = torch.arange(ncon, device=own.device)
    blk[:, idx, 1:, idx, 0] = own.permute(1, 0, 2)   # advanced indices first: (K, B, 2)
    return blk.reshape(b, 3 * ncon, 3 * ncon)


def _solve(d_reg: torch.Tensor, rhs: torch.Tensor, eye: torch.Tensor, active: torch.Tensor,
           c: torch.Tensor) -> torch.Tensor:
    """lambda (B,3K,1) with the tangential damping c (B,K) fixed: live contacts' normal rows take D's row,
    their tangential rows c times D's row plus the identity (c (D lambda + v)_t + lambda_t = 0, i.e.
    lambda_t = -c v_t+), inactive contacts the identity (lambda = 0)."""
    b, ncon = active.shape
    act = active.to(d_reg.dtype)
    ones = torch.ones_like(act)
    scale = torch.stack((act, act * c, act * c), dim=-1).reshape(b, 3 * ncon, 1)
    keep = torch.stack((1.0 - act, ones, ones), dim=-1).reshape(b, 3 * ncon, 1)
    return torch.linalg.solve(scale * d_reg + keep * eye, scale * rhs)


def _normal_only(comp_n: torch.Tensor) -> torch.Tensor:
    """(B,K,3): comp_n on each contact's normal entry, 0 on its tangential ones."""
    zero = torch.zeros_like(comp_n)
    return torch.stack((comp_n, zero, zero), dim=-1)
