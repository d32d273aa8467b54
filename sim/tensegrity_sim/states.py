"""Building states: from end-cap positions, rigid SE(2) moves, and the SE(2) pose of a robot."""
from __future__ import annotations

import math

import torch

from tensegrity_sim.model import RobotModel, State
from tensegrity_sim.physics import _jacobian, site_points, tendon_lengths
from tensegrity_sim.quat import quat_mul
from tensegrity_sim.sites import rods_from_caps


def state_from_caps(model: RobotModel, caps: torch.Tensor, rest: torch.Tensor | None = None,
                    vel_caps: torch.Tensor | None = None) -> State:
    """State (B) from end caps (B,6,3) m; rods are rebuilt at the model's length about each midpoint.

    rest (B,9): tendon rest lengths; by default actuated tendons start just taut (rest = length)
    and passive ones at their rest length. vel_caps (B,6,3): optional cap velocities (m/s), from
    which rod linear and angular velocities are taken (the axial spin is unobservable, set to 0).
    On body-fixed tendon sites each rod's turn about its own axis is fitted to them (sites.fit_spin).
    """
    caps = torch.as_tensor(caps, dtype=model.dtype, device=model.device)
    b = caps.shape[0]
    lo, hi = caps[:, 0::2], caps[:, 1::2]
    pos, axis, quat, rebuilt = rods_from_caps(caps, model.half_length, model.sites)
    vel = torch.zeros_like(pos)
    omega = torch.zeros_like(pos)
    if vel_caps is not None:
        vel_caps = torch.as_tensor(vel_caps, dtype=model.dtype, device=model.device)
        vlo, vhi = vel_caps[:, 0::2], vel_caps[:, 1::2]
        vel = 0.5 * (vlo + vhi)
        length = (hi - lo).norm(dim=-1, keepdim=True)
        omega = torch.linalg.cross(axis, (vhi - vlo) / length)
    if rest is None:
        lengths = tendon_lengths(model, rebuilt if model.sites is None
                                 else State(pos, quat, vel, omega, pos.new_zeros(b, 9)))
        rest = torch.cat((torch.minimum(lengths[:, :6], model.base_rest[:6]),
                          model.base_rest[6:].expand(b, 3)), dim=1)
    return State(pos, quat, vel, omega, rest)


def se2_pose(caps: torch.Tensor) -> torch.Tensor:
    """Planner pose (B,3) = (x, y, heading) from end caps (B,6,3).

    (x, y) is the centroid of the six caps; heading is the principal axis (centroid of caps 1, 3, 5
    to centroid of caps 0, 2, 4) turned +90 degrees: the direction of a forward roll (docs/file_formats.md).
    """
    centre = caps[..., :2].mean(dim=-2)
    axis = caps[..., 0::2, :2].mean(dim=-2) - caps[..., 1::2, :2].mean(dim=-2)
    heading = torch.atan2(axis[..., 1], axis[..., 0]) + math.pi / 2
    heading = torch.atan2(torch.sin(heading), torch.cos(heading))
    return torch.cat((centre, heading.unsqueeze(-1)), dim=-1)


def se2_delta(start: torch.Tensor, end: torch.Tensor) -> torch.Tensor:
    """(dx, dy, dtheta) (B,3) of pose `end` in the body frame of pose `start` (both (B,3))."""
    c, s = torch.cos(start[..., 2]), torch.sin(start[..., 2])
    dxw, dyw = end[..., 0] - start[..., 0], end[..., 1] - start[..., 1]
    dth = end[..., 2] - start[..., 2]
    dth = torch.atan2(torch.sin(dth), torch.cos(dth))
    return torch.stack((c * dxw + s * dyw, -s * dxw + c * dyw, dth), dim=-1)


def move_se2(state: State, dx: torch.Tensor, dy: torch.Tensor, dyaw: torch.Tensor,
             about: torch.Tensor | None = None) -> State:
    """Rigidly rotate the whole robot by dyaw (B,) about the vertical through `about` (B,2), then shift."""
    b = state.batch
    if about is None:
        about = state.pos[..., :2].mean(dim=1)
    c, s = torch.cos(dyaw).view(b, 1), torch.sin(dyaw).view(b, 1)
    rel = state.pos[..., :2] - about.unsqueeze(1)
    x = about[:, :1] + c * rel[..., 0] - s * rel[..., 1] + dx.view(b, 1)
    y = about[:, 1:] + s * rel[..., 0] + c * rel[..., 1] + dy.view(b, 1)
    pos = torch.stack((x, y, state.pos[..., 2]), dim=-1)
    half = 0.5 * dyaw.view(b, 1)
    qz = torch.cat((torch.cos(half), torch.zeros_like(half), torch.zeros_like(half), torch.sin(half)), dim=-1)
    quat = quat_mul(qz.unsqueeze(1).expand(b, 3, 4), state.quat)

    def rot(v: torch.Tensor) -> torch.Tensor:
        return torch.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1], v[..., 2]), dim=-1)

    return State(pos, quat, rot(state.vel), rot(state.omega), state.rest)


def equilibrium_rest(model: RobotModel, params, state: State) -> torch.Tensor:
    """Actuated rest lengths (B,9 with passive ones kept) that put the tendon network in static balance.

    Passive tensions follow from their fixed rest lengths; the six actuated tensions are the
    non-negative least-squares balance of the rods' generalised forces (gravity ignored), and
    rest = length - tension / stiffness. A run's first frame gives lengths, not rest lengths; this
    is the prestress a robot standing in that shape must carry.
    """
    b = state.batch
    # tendon ends (sites.py order: pair[1] ends, then pair[0] ends), their offsets and rods
    ends = site_points(model, state.pos, state.quat)
    rod = torch.cat((model.cap_rod[model.pair_j], model.cap_rod[model.pair_i]))
    eye = torch.eye(3, dtype=model.dtype, device=model.device)
    j = _jacobian(ends - state.pos.index_select(1, rod), eye[rod])
    d = ends[:, :9] - ends[:, 9:]
    dist = d.norm(dim=-1)
    u = d / dist.unsqueeze(-1)
    g = torch.einsum("bti,btia->bta", u, j[:, :9] - j[:, 9:])                       # (B,9,18)
    k = params.tendon_stiffness().expand(b, 9)
    length = dist - 2 * model.site_offset
    t_pass = (k[:, 6:] * (length[:, 6:] - state.rest[:, 6:])).clamp(min=0)
    a = g[:, :6].transpose(1, 2)                                                   # (B,18,6)
    rhs = -(g[:, 6:].transpose(1, 2) @ t_pass.unsqueeze(-1))
    t_act = torch.linalg.lstsq(a, rhs).solution.squeeze(-1).clamp(min=0)
    rest_act = torch.minimum((length[:, :6] - t_act / k[:, :6]).clamp(min=0), model.base_rest[:6])
    return torch.cat((rest_act, state.rest[:, 6:]), dim=1)
