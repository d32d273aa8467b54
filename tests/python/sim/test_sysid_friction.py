"""Throw runs: released sliding sideways, they carry friction (drops released at rest hardly do).

The identification of mu, epsilon and beta together from drops and throws is tested in
test_sysid_robust.py; here the throws themselves.
"""
import pytest
import torch
from tensegrity_sim.model import SimParams
from tensegrity_sim.sysid import rollout_loss, throw_runs
from tensegrity_sim.terrain import Flat

DT = 0.01
THROWS = [(0.4, 0.0), (0.0, -0.4), (-0.3, 0.3), (-0.2, -0.35)]


def test_throw_runs_slide_and_replay_with_their_hidden_parameters(model, params, rest):
    hidden = SimParams.from_robot(model, friction=0.8)
    runs = throw_runs(model, hidden, list(rest.values())[:1], [0.01], [(0.4, 0.0)], Flat(), DT, seconds=0.3)
    moved = runs[0].caps[-1, :, :2].mean(0) - runs[0].caps[0, :, :2].mean(0)
    assert moved[0] > 0.01 and abs(moved[1]) < 0.005  # slid forward along the throw
    with torch.no_grad():
        own = float(rollout_loss(model, hidden, runs, Flat(), DT, "diff", "frames"))
        other = float(rollout_loss(model, params, runs, Flat(), DT, "diff", "frames"))
    assert own < 5e-8  # only frame 1's free-fall offset, g dt^2 = 1 mm on every cap
    assert other > 20 * own
    with pytest.raises(ValueError, match="velocities"):
        throw_runs(model, hidden, list(rest.values()), [0.01, 0.02], [(0.4, 0.0)], Flat(), DT)
