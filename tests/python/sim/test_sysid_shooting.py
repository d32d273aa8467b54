"""Multiple shooting with free start states (sysid_shooting): the consistent synthetic runs, the windows'
joins and the nodes' gradients. Whether it identifies parameters is measured, not asserted here:
docs/sim_validation.md, "Multiple shooting with free start states" (it does not, yet)."""
import numpy as np
import pytest
import torch
from tensegrity_sim.model import SimParams
from tensegrity_sim.sysid import rollout_loss, synthetic_runs
from tensegrity_sim.sysid_shooting import (
    cap_velocities,
    initial_nodes,
    layout,
    resimulated_runs,
    shooting_loss,
)
from tensegrity_sim.terrain import Flat

from .finite_differences import spread

DT = 0.01
HIDDEN = {"friction": 0.8, "restitution": -0.5, "baumgarte": 0.25}


@pytest.fixture(scope="module")
def consistent(model, rest):
    hidden = SimParams.from_robot(model, **HIDDEN)
    runs = synthetic_runs(model, hidden, next(iter(rest.values())), ["roll_120_120"], Flat(), DT, frame_dt=0.05)
    return hidden, resimulated_runs(model, hidden, runs, Flat(), DT)


def test_the_hidden_parameters_reproduce_the_resimulated_runs_and_the_file_values_do_not(model, params, consistent):
    hidden, runs = consistent
    assert runs[0].times[-1] > 4.0
    with torch.no_grad():
        assert rollout_loss(model, hidden, runs, Flat(), DT, "zero", "frames") < 1e-10
        assert rollout_loss(model, params, runs, Flat(), DT, "zero", "frames") > 1e-6


def test_noise_is_seeded_and_of_the_asked_size(model, consistent):
    hidden, runs = consistent
    a = resimulated_runs(model, hidden, runs, Flat(), DT, noise_m=0.001, seed=3)
    b = resimulated_runs(model, hidden, runs, Flat(), DT, noise_m=0.001, seed=3)
    assert np.array_equal(a[0].caps, b[0].caps)
    assert np.std(a[0].caps - runs[0].caps) == pytest.approx(0.001, rel=0.1)


def test_windows_follow_each_other_within_a_run_and_the_nodes_start_at_the_frames(model, consistent):
    hidden, runs = consistent
    lay = layout(runs, 0.2, DT)
    assert lay.links == [(k, k + 1) for k in range(len(lay.windows) - 1)]
    assert (lay.steps == 20).sum() >= len(lay.windows) - 1
    nodes = initial_nodes(model, hidden, lay)
    from tensegrity_sim.physics import end_caps

    with torch.no_grad():
        caps = end_caps(model, nodes.state())
    frames = torch.as_tensor(np.stack([w.caps[0] for w in lay.windows]))
    assert float((caps - frames).abs().max()) < 1e-9   # the rods rebuilt from the frame's caps are the frame's


def test_cap_velocities_of_a_state_are_the_velocities_it_was_built_from(model, consistent):
    from tensegrity_sim.physics import end_caps
    from tensegrity_sim.states import state_from_caps

    _, runs = consistent
    caps = torch.as_tensor(runs[0].caps[10:11])
    spin = torch.tensor([0.0, 0.0, 0.7], dtype=torch.float64)       # the whole robot turning about z
    centre = caps[0].mean(dim=0)
    vel = torch.linalg.cross(spin.expand(6, 3), caps[0] - centre).unsqueeze(0) + torch.tensor([0.1, -0.2, 0.05])
    s = state_from_caps(model, end_caps(model, state_from_caps(model, caps)), vel_caps=vel)
    assert torch.allclose(cap_velocities(model, s), vel, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name,index", [("vel", (5, 1, 2)), ("vel", (20, 3, 0)), ("d_filt", (9, 1))])
def test_node_gradients_match_central_differences_at_three_steps(model, consistent, name, index):
    # 0.1 s windows: the differences at 0.01, 0.001 and 0.0001 of a node unit (1 cm/s, 1 mm, 10 mm/s) agree with
    # each other, and autograd with them. Not every coordinate is smooth at these steps: a cap on the ground has
    # a kink within 0.1 mm (contact), and window 7's rest length of tendon 2 one within 0.01 mm (differences
    # 1.9e-10 / 1.63e-10 / 1.63e-10); such kinks are what stall the fit (docs/sim_validation.md).
    hidden, runs = consistent
    lay = layout(runs, 0.1, DT)
    nodes = initial_nodes(model, hidden, lay)

    def loss() -> torch.Tensor:
        data, cont = shooting_loss(model, hidden, nodes, lay, Flat(), DT)
        return data + 10.0 * cont

    loss().backward()
    p = nodes.offsets[name]
    g = float(p.grad[index])
    fds = []
    with torch.no_grad():
        for h in (1e-2, 1e-3, 1e-4):
            p[index] += h
            lp = float(loss())
            p[index] -= 2 * h
            lm = float(loss())
            p[index] += h
            fds.append((lp - lm) / (2 * h))
    assert g != 0.0
    assert spread(fds) < 1e-3, fds
    assert all(g == pytest.approx(fd, rel=1e-3) for fd in fds), (g, fds)
