"""Quaternion helpers on torch tensors (w, x, y, z), batched over any leading dimensions."""
from __future__ import annotations

import torch

# Hamilton product as index tables over the outer product P[i, j] = q_i r_j (flattened 4 i + j):
# component k = P[a] s1 P[b] s2 P[c] s3 P[d], summed left to right, i.e. exactly the textbook
# expressions term by term (a handful of ops instead of ~35: a step at B = 1 is op-overhead bound).
_MUL_IDX = ((0, 5, 10, 15), (1, 4, 11, 14), (2, 7, 8, 13), (3, 6, 9, 12))
_MUL_SIGN = ((1, -1, -1, -1), (1, 1, 1, -1), (1, -1, 1, 1), (1, 1, -1, 1))
_TABLES: dict = {}


# The rod axis R(q) e_z = (2 (xz + wy), 2 (yz - wx), 1 - 2 (xx + yy)) from the same outer product:
# the products (xz, wy), (yz, wx), (xx, yy), and the signs and offsets that finish each component.
_AXIS_IDX = (7, 2, 11, 1, 5, 10)
_AXIS_SIGN, _AXIS_SCALE, _AXIS_OFFSET = (1.0, -1.0, 1.0), (2.0, 2.0, -2.0), (0.0, 0.0, 1.0)


def _tables(device: torch.device, dtype: torch.dtype) -> tuple[torch.Tensor, ...]:
    key = (device, dtype)
    if key not in _TABLES:
        _TABLES[key] = (torch.tensor(_MUL_IDX, device=device).view(16),
                        torch.tensor(_MUL_SIGN, dtype=dtype, device=device).view(4, 4),
                        torch.tensor(_AXIS_IDX, device=device),
                        *(torch.tensor(v, dtype=dtype, device=device) for v in (_AXIS_SIGN, _AXIS_SCALE, _AXIS_OFFSET)))
    return _TABLES[key]


def quat_mul(q: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
    """Hamilton product q * r, shapes (..., 4)."""
    idx, sign = _tables(q.device, q.dtype)[:2]
    outer = (q.unsqueeze(-1) * r.unsqueeze(-2)).flatten(-2)  # broadcasts q and r
    t = outer.index_select(-1, idx).unflatten(-1, (4, 4)) * sign
    t0, t1, t2, t3 = t.unbind(-1)
    return ((t0 + t1) + t2) + t3


def quat_axis_z(q: torch.Tensor) -> torch.Tensor:
    """The body z axis (the rod axis) in the world frame: R(q) e_z, shape (..., 3).

    (2 (xz + wy), 2 (yz - wx), 1 - 2 (xx + yy)) in 7 ops instead of 19, bit for bit the same numbers:
    the sign and the factor 2 are exact, so a + (-1) b = a - b and 1 + (-2) s = 1 - 2 s."""
    _, _, idx, sign, scale, offset = _tables(q.device, q.dtype)
    first, second = (q.unsqueeze(-1) * q.unsqueeze(-2)).flatten(-2).index_select(-1, idx).unflatten(-1, (3, 2)).unbind(-1)
    return torch.addcmul(offset, torch.addcmul(first, second, sign), scale)


def quat_from_z_to(a: torch.Tensor) -> torch.Tensor:
    """Shortest-arc quaternion that turns e_z onto the unit vector a (..., 3); a = -e_z is handled."""
    a = a / torch.linalg.vector_norm(a, dim=-1, keepdim=True)
    w = 1.0 + a[..., 2]
    q = torch.stack((w, -a[..., 1], a[..., 0], torch.zeros_like(w)), dim=-1)
    flip = (w < 1e-9).unsqueeze(-1)
    q = torch.where(flip, torch.tensor([0.0, 1.0, 0.0, 0.0], dtype=a.dtype, device=a.device), q)
    return q / torch.linalg.vector_norm(q, dim=-1, keepdim=True)


def quat_integrate(q: torch.Tensor, omega: torch.Tensor, dt: float) -> torch.Tensor:
    """Rotate q by the world-frame angular velocity omega (..., 3) for dt s (exact exponential map)."""
    angle = torch.linalg.vector_norm(omega, dim=-1, keepdim=True) * dt
    half = 0.5 * angle
    # sin(h)/|omega| written with a safe small-angle branch so gradients stay finite at omega = 0.
    small = angle < 1e-8
    safe = torch.where(small, 1.0, angle)
    scale = torch.where(small, 0.5 * dt, torch.sin(half) / safe * dt)
    dq = torch.cat((torch.cos(half), omega * scale), dim=-1)
    out = quat_mul(dq, q)
    return out / torch.linalg.vector_norm(out, dim=-1, keepdim=True)


def skew(v: torch.Tensor) -> torch.Tensor:
    """Cross-product matrix [v]x, (..., 3) -> (..., 3, 3), with [v]x w = v x w."""
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack((
        torch.stack((o, -z, y), dim=-1),
        torch.stack((z, o, -x), dim=-1),
        torch.stack((-y, x, o), dim=-1),
    ), dim=-2)


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    """The conjugate (the inverse rotation of a unit quaternion), (..., 4)."""
    return q * q.new_tensor([1.0, -1.0, -1.0, -1.0])


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """R(q) v for unit quaternions q (..., 4) and vectors v (..., 3): v + 2 w (u x v) + 2 u x (u x v)."""
    w, u = q[..., :1], q[..., 1:]
    uv = torch.linalg.cross(u, v)
    return v + 2.0 * (w * uv + torch.linalg.cross(u, uv))


def quat_about_z(angle: torch.Tensor) -> torch.Tensor:
    """Quaternions (..., 4) of turns by `angle` (...) rad about the body z axis."""
    half = 0.5 * angle
    zero = torch.zeros_like(half)
    return torch.stack((torch.cos(half), zero, zero, torch.sin(half)), dim=-1)
