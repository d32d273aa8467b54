"""Physical sanity of the step: free fall, rest, momentum, friction, inclines and drops."""
import math

import pytest
import torch
from tensegrity_sim.model import GRAVITY, SimParams
from tensegrity_sim.physics import _mass_matrix, end_caps, step
from tensegrity_sim.quat import quat_axis_z
from tensegrity_sim.rest import settle, start_state
from tensegrity_sim.states import state_from_caps
from tensegrity_sim.terrain import Flat, Incline, Step

DT = 0.01


def _hold(model, n):
    return torch.zeros(n, 6, dtype=model.dtype)


def test_free_fall_matches_the_analytic_answer(model, params):
    s = start_state(model)
    s = state_from_caps(model, end_caps(model, s) + torch.tensor([0.0, 0.0, 2.0], dtype=model.dtype))
    z0 = s.pos[..., 2].mean()
    n = 50
    with torch.no_grad():
        for _ in range(n):
            s = step(model, params, s, _hold(model, 1), Flat(), DT)
    t = n * DT
    drop = float(z0 - s.pos[..., 2].mean())
    # Semi-implicit Euler falls g dt^2 n (n + 1) / 2: within dt of the continuous g t^2 / 2.
    assert drop == pytest.approx(GRAVITY * DT * DT * n * (n + 1) / 2, rel=1e-6)
    assert drop == pytest.approx(0.5 * GRAVITY * t * t, rel=0.03)
    assert s.vel[..., 2].mean().item() == pytest.approx(-GRAVITY * t, rel=1e-6)


def test_robot_at_rest_drifts_less_than_a_millimetre_in_ten_seconds(model, params, rest):
    # At rest = settled under the rest shape, then motors stopped (commands 0) for 10 s.
    s0 = settle(model, params, next(iter(rest.values())), Flat(), DT, seconds=2.0)
    s = s0
    with torch.no_grad():
        for _ in range(1000):
            s = step(model, params, s, _hold(model, 1), Flat(), DT)
    drift = (end_caps(model, s) - end_caps(model, s0)).norm(dim=-1).max().item()
    assert drift < 1e-3
    assert (end_caps(model, s)[..., 2].min() > 0.0)  # still standing on its caps


def _momenta(model, s):
    _, inertia = _mass_matrix(model, quat_axis_z(s.quat))
    lin = (model.mass * s.vel).sum(1)
    ang = (model.mass * torch.linalg.cross(s.pos, s.vel)).sum(1) + torch.einsum("brij,brj->bi", inertia, s.omega)
    return lin, ang


def test_momentum_is_conserved_with_the_ground_removed(model, params):
    g = torch.Generator().manual_seed(3)
    s = start_state(model)
    s = type(s)(s.pos, s.quat, torch.randn(1, 3, 3, generator=g, dtype=model.dtype) * 0.3,
                torch.randn(1, 3, 3, generator=g, dtype=model.dtype) * 2.0, s.rest)
    lin0, ang0 = _momenta(model, s)
    history = []
    with torch.no_grad():
        for _ in range(400):
            s = step(model, params, s, torch.full((1, 6), 0.5, dtype=model.dtype), Flat(), DT,
                     gravity=0.0, ground=False)
            history.append(_momenta(model, s))
    # Linear momentum is exact (internal forces cancel); angular momentum is kept to about 1 %
    # (first-order update of the rotating inertia), with no secular drift over 4 s.
    for lin, ang in history:
        assert torch.allclose(lin, lin0, atol=1e-10)
        assert (ang - ang0).norm() < 0.02 * ang0.norm()
    assert (history[-1][1] - history[len(history) // 2][1]).norm() < 0.02 * ang0.norm()
    assert s.vel.norm() > 0.05  # something really moved


def _rod_on_incline(model, angle_deg, along_slope):
    """Three separate rods (tendons off) resting on a plane; axis across or along the slope."""
    terr = Incline(angle_deg, 0.0)
    n = terr.normal(torch.zeros(3, dtype=model.dtype))
    a = math.radians(angle_deg)
    up = torch.tensor([math.cos(a), 0.0, math.sin(a)], dtype=model.dtype)
    axis = up if along_slope else torch.tensor([0.0, 1.0, 0.0], dtype=model.dtype)
    caps = []
    for r in range(3):
        c = up * (0.5 * r) + n * model.cap_radius
        caps += [c - model.half_length * axis, c + model.half_length * axis]
    return terr, up, state_from_caps(model, torch.stack(caps).unsqueeze(0))


@pytest.mark.parametrize("along_slope", [False, True])
def test_nothing_slides_when_tangential_force_is_under_mu_times_normal(model, along_slope):
    # tan(30 deg) = 0.577: mu = 0.7 holds, mu = 0.5 slides at g (sin - mu_k cos).
    loose = {"stiffness_actuated": 0.0, "stiffness_passive": 0.0, "damping_actuated": 0.0, "damping_passive": 0.0}
    for mu, slides in ((0.7, False), (0.5, True)):
        p = SimParams.from_robot(model, friction=mu, friction_damping=1.0, **loose)
        terr, up, s = _rod_on_incline(model, 30.0, along_slope)
        with torch.no_grad():
            for _ in range(20):  # land: the soft impact (epsilon < 0) takes a few steps
                s = step(model, p, s, _hold(model, 1), terr, DT)
            x0, v0 = s.pos.clone(), (s.vel * up).sum(-1)
            for _ in range(100):
                s = step(model, p, s, _hold(model, 1), terr, DT)
        moved = ((s.pos - x0) * up).sum(-1)
        if slides:
            acc = -GRAVITY * (math.sin(math.radians(30)) - mu * math.cos(math.radians(30)))
            assert ((s.vel * up).sum(-1) - v0).mean().item() == pytest.approx(acc * 1.0, rel=0.03)
            assert moved.mean().item() < -0.1
        else:
            assert moved.abs().max().item() < 1e-4


def test_robot_stands_on_the_papers_eight_degree_ramp(model, params, rest):
    s = next(iter(rest.values()))
    terr = Incline(8.0, 30.0)
    # Put the settled robot on the ramp: lift each cap to the plane (a rigid tilt is not needed
    # for this check; settling finds the contact), then settle and watch it hold still.
    s = settle(model, params, s, terr, DT, seconds=2.0)
    s1 = settle(model, params, s, terr, DT, seconds=3.0)
    assert (end_caps(model, s1) - end_caps(model, s)).norm(dim=-1).max().item() < 2e-3


def test_robot_falls_off_a_drop_and_lands_on_the_lower_floor(model, params, rest):
    s = next(iter(rest.values()))
    caps = end_caps(model, s)
    # Rest near the edge on the upper floor: the caps stay up there (edge contact is a corner).
    edge = float(caps[0, :, 0].max()) + 0.01
    terr = Step(edge, 0.37)
    s1 = settle(model, params, s, terr, DT, seconds=1.0)
    assert end_caps(model, s1)[..., 2].min().item() > 0.0
    # Moved wholly past the edge it drops 0.37 m and lands on the lower floor, not through it.
    shift = torch.tensor([edge - float(caps[0, :, 0].min()) + 0.05, 0.0, 0.0], dtype=model.dtype)
    s2 = state_from_caps(model, caps + shift, rest=s.rest)
    lowest = []
    with torch.no_grad():
        for _ in range(150):
            s2 = step(model, params, s2, _hold(model, 1), terr, DT)
            lowest.append(end_caps(model, s2)[..., 2].min().item())
    assert min(lowest) > -0.37 + model.cap_radius - 0.01
    assert lowest[-1] == pytest.approx(-0.37 + model.cap_radius, abs=0.003)
