"""Quaternion helpers on torch tensors (w, x, y, z), batched over any leading dimensions."""
from __future__ import annotations

import torch


def quat_mul(q: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
    """Hamilton product q * r, shapes (..., 4)."""
    w1, x1, y1, z1 = q.unbind(-1)
    w2, x2, y2, z2 = r.unbind(-1)
    return torch.stack((
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ), dim=-1)


def quat_axis_z(q: torch.Tensor) -> torch.Tensor:
    """The body z axis (the rod axis) in the world frame: R(q) e_z, shape (..., 3)."""
    w, x, y, z = q.unbind(-1)
    return torch.stack((2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)), dim=-1)


def quat_from_z_to(a: torch.Tensor) -> torch.Tensor:
    """Shortest-arc quaternion that turns e_z onto the unit vector a (..., 3); a = -e_z is handled."""
    a = a / a.norm(dim=-1, keepdim=True)
    w = 1.0 + a[..., 2]
    q = torch.stack((w, -a[..., 1], a[..., 0], torch.zeros_like(w)), dim=-1)
    flip = (w < 1e-9).unsqueeze(-1)
    q = torch.where(flip, torch.tensor([0.0, 1.0, 0.0, 0.0], dtype=a.dtype, device=a.device), q)
    return q / q.norm(dim=-1, keepdim=True)


def quat_integrate(q: torch.Tensor, omega: torch.Tensor, dt: float) -> torch.Tensor:
    """Rotate q by the world-frame angular velocity omega (..., 3) for dt s (exact exponential map)."""
    angle = omega.norm(dim=-1, keepdim=True) * dt
    half = 0.5 * angle
    # sin(h)/|omega| written with a safe small-angle branch so gradients stay finite at omega = 0.
    small = angle < 1e-8
    safe = torch.where(small, torch.ones_like(angle), angle)
    scale = torch.where(small, 0.5 * dt * torch.ones_like(angle), torch.sin(half) / safe * dt)
    dq = torch.cat((torch.cos(half), omega * scale), dim=-1)
    out = quat_mul(dq, q)
    return out / out.norm(dim=-1, keepdim=True)


def skew(v: torch.Tensor) -> torch.Tensor:
    """Cross-product matrix [v]x, (..., 3) -> (..., 3, 3), with [v]x w = v x w."""
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack((
        torch.stack((o, -z, y), dim=-1),
        torch.stack((z, o, -x), dim=-1),
        torch.stack((-y, x, o), dim=-1),
    ), dim=-2)
