"""Body-fixed tendon attachment sites on the end-cap spheres (robot file `tendons.sites`).

With `tendons.attachment` "sites", each tendon end is a point fixed on its rod: the robot file gives
where it is on its cap at one reference pose (cap centres and site offsets from them, world frame),
and `SiteGeometry.build` turns that into offsets from the rod centre in the rod's body frame. Tendons
then pull with those points' moment arms, so they also turn a rod about its own axis (and resist that
spin); lengths are site to site. With "centre_line" (the other setting) a tendon runs between its
two cap centres, less `site_offset_m` at each end, and no tendon can turn a rod about its axis.

End-cap positions alone do not say how far a rod is turned about its own axis. `fit_spin` picks that
turn for cap positions from a camera or a recorded run: the one that puts each site, as seen from
its cap, at the same bearing about the rod axis relative to its tendon's direction as at the
reference pose (a circular mean over the rod's six sites; exact at the reference pose).

End order, as in the physics step: 0..8 the pair[1] end of tendons 0..8, 9..17 their pair[0] ends.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

from tensegrity_sim.quat import quat_about_z, quat_conj, quat_from_z_to, quat_mul, quat_rotate


@dataclass(frozen=True)
class SiteGeometry:
    """Constant tensors of the sites: per end (18) its body offset (18,3) m from its rod centre,
    its rod, its own cap and the cap at the other end of its tendon, and the bearing (rad) about the
    rod axis, in the reference pose's body frame, of the direction to that other cap."""

    body: torch.Tensor
    rod: torch.Tensor
    cap: torch.Tensor
    partner: torch.Tensor
    bearing: torch.Tensor

    @staticmethod
    def build(pairs, reference_caps_m, offsets_m, half_length: float, dtype: torch.dtype,
              device: torch.device) -> SiteGeometry:
        """From the robot file's reference cap centres (6,3) and per-tendon site offsets (9,2,3)."""
        kw = {"dtype": dtype, "device": device}
        caps = torch.tensor(reference_caps_m, **kw)
        offs = torch.tensor(offsets_m, **kw)                                   # (9, 2, 3)
        cap = torch.tensor([p[1] for p in pairs] + [p[0] for p in pairs], device=device)
        partner = torch.tensor([p[0] for p in pairs] + [p[1] for p in pairs], device=device)
        world = torch.cat((offs[:, 1], offs[:, 0]))                            # (18, 3)
        rod = cap // 2
        # the reference rods rebuilt at the model's length about their midpoints, as states are built
        _, _, quat, rebuilt = rods_from_caps(caps.unsqueeze(0), half_length)
        caps, q_ref = rebuilt[0], quat[0, rod]                                 # (6, 3), (18, 4)
        sign = torch.where(cap % 2 == 1, 1.0, -1.0).to(dtype)
        axial = torch.zeros(18, 3, **kw)
        axial[:, 2] = sign * half_length
        body = axial + quat_rotate(quat_conj(q_ref), world)
        return SiteGeometry(body, rod, cap, partner, _bearings(caps.unsqueeze(0), q_ref.unsqueeze(0), cap,
                                                                 partner)[0])


def rods_from_caps(caps: torch.Tensor, half_length: float, sites: SiteGeometry | None = None
                   ) -> tuple[torch.Tensor, ...]:
    """Rods through end caps (B,6,3): centres (B,3,3), unit axes (B,3,3), orientations (B,3,4) and the
    caps rebuilt at `half_length` from each centre (B,6,3). Without `sites` the orientations are the
    shortest arcs from the body z axis; with them each rod is turned about its axis to fit them."""
    lo, hi = caps[:, 0::2], caps[:, 1::2]
    pos = 0.5 * (lo + hi)
    axis = hi - lo
    axis = axis / axis.norm(dim=-1, keepdim=True)
    quat = quat_from_z_to(axis)
    half = half_length * axis
    rebuilt = torch.stack((pos - half, pos + half), dim=2).view(-1, 6, 3)   # caps 2r, 2r+1 at -h, +h
    if sites is not None:
        quat = fit_spin(sites, rebuilt, quat)
    return pos, axis, quat, rebuilt


def _bearings(caps: torch.Tensor, q_end: torch.Tensor, cap: torch.Tensor, partner: torch.Tensor) -> torch.Tensor:
    """Bearing (B,18) about the rod axis, in the body frames q_end (B,18,4), of each end's partner cap."""
    d = caps.index_select(1, partner) - caps.index_select(1, cap)
    body = quat_rotate(quat_conj(q_end), d)
    return torch.atan2(body[..., 1], body[..., 0])


def fit_spin(sites: SiteGeometry, caps: torch.Tensor, axis_quat: torch.Tensor) -> torch.Tensor:
    """Rod orientations (B,3,4): `axis_quat` (any quaternions with the right rod axes) turned about
    each rod's axis so its sites sit where the reference pose puts them relative to their tendons."""
    here = _bearings(caps, axis_quat.index_select(1, sites.rod), sites.cap, sites.partner)
    turn = here - sites.bearing                                                # (B,18)
    b = caps.shape[0]
    sin = caps.new_zeros(b, 3).index_add_(1, sites.rod, torch.sin(turn))
    cos = caps.new_zeros(b, 3).index_add_(1, sites.rod, torch.cos(turn))
    return quat_mul(axis_quat, quat_about_z(torch.atan2(sin, cos)))


def site_offsets(sites: SiteGeometry, quat: torch.Tensor) -> torch.Tensor:
    """World-frame offsets (B,18,3) of the sites from their rod centres for rod orientations (B,3,4)."""
    return quat_rotate(quat.index_select(1, sites.rod), sites.body.expand(quat.shape[0], 18, 3))
