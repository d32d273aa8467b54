"""The last step of every contact solve: impulses projected onto the friction cone.

One function shared by the Coulomb passes (contact.py) and the regularised law
(friction_regularised.py), so both laws hand the integrator impulses bounded the same way.
"""
from __future__ import annotations

import torch


def project_onto_cone(lam: torch.Tensor, active: torch.Tensor, mu: torch.Tensor) -> torch.Tensor:
    """Impulses (B,3K) (n, t1, t2 per contact): lam (B,3K) with inactive contacts zeroed, normal parts
    clamped at 0 (a contact only pushes) and tangential parts scaled into |lambda_t| <= mu lambda_n.
    active (B,K) bool, mu (B,K) or (B,1)."""
    b, ncon = active.shape
    lam3 = lam.reshape(b, ncon, 3)
    act = active.to(lam.dtype)
    ln = torch.relu(lam3[..., 0]) * act
    lt = lam3[..., 1:] * act.unsqueeze(-1)
    ltn = torch.linalg.vector_norm(lt, dim=-1)
    limit = mu * ln
    scale = torch.where(ltn > limit, limit / (ltn + 1e-30), torch.ones_like(ltn))
    return torch.cat((ln.unsqueeze(-1), lt * scale.unsqueeze(-1)), dim=-1).reshape(b, 3 * ncon)
