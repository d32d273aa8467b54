"""The ill-posed sliding contact solve that threw a roll_140_140 sample 2.4 m (docs/sim_validation.md, Physics).

(Thrown robots on stepped ground, the other blow-up, and the fallback that catches both: test_contact_step_terrain.py.)

The state is a real one (tests/python/sim/data/blowup_roll_140_140_state.json): rod 0 steep on two
sliding caps, where the kinetic-friction rows nearly cancel the normal rows (the Painleve case). One
deterministic float64 step from it; no rollouts.
"""
import json
import math
from pathlib import Path

import pytest
import tensegrity_sim.contact as contact
import torch
from tensegrity_sim.model import SimParams, State
from tensegrity_sim.physics import step
from tensegrity_sim.terrain import Flat

DATA = Path(__file__).resolve().parent / "data" / "blowup_roll_140_140_state.json"


def _case(model):
    doc = json.loads(DATA.read_text())
    assert doc["version"] == 1
    t = {k: torch.tensor([v], dtype=torch.float64) for k, v in doc["state"].items()}
    state = State(t["pos"], t["quat"], t["vel"], t["omega"], t["rest"])
    params = SimParams(**{k: torch.tensor([v], dtype=torch.float64) for k, v in doc["params"].items()})
    cmd = torch.tensor([doc["motor_cmd"]], dtype=torch.float64)
    return state, params, cmd, doc["dt_s"]


def _kinetic_energy(model, s: State) -> float:
    lin = 0.5 * model.mass * float((s.vel ** 2).sum())
    return lin + 0.5 * model.inertia_perp * float((s.omega ** 2).sum())  # no axial spin in this state


def test_ill_posed_sliding_solve_no_longer_throws_the_robot(model):
    state, params, cmd, dt = _case(model)
    before = _kinetic_energy(model, state)
    after = step(model, params, state, cmd, Flat(), dt)
    speed = float(torch.linalg.vector_norm(after.vel, dim=-1).max())
    # Before the step the fastest rod moves at 0.33 m/s (KE 0.03 J); the unguarded solve gave 64 m/s.
    assert speed < 1.0
    assert _kinetic_energy(model, after) < before + 0.05
    assert all(math.isfinite(v) for v in after.pos.flatten().tolist())


def test_without_the_guard_the_same_step_blows_up(model, monkeypatch):
    # Shows what the guard catches (and that the test above can fail): with the slip-reversal check
    # and the implausible-impulse fallback disabled, the ill-posed sliding system's impulses (about
    # 13 N s on a 0.24 kg rod) are applied.
    monkeypatch.setattr(contact, "SLIP_REVERSAL_TOL_MPS", math.inf)
    monkeypatch.setattr(contact, "FALLBACK", False)
    state, params, cmd, dt = _case(model)
    after = step(model, params, state, cmd, Flat(), dt)
    assert float(torch.linalg.vector_norm(after.vel, dim=-1).max()) > 10.0


def test_the_impulse_check_alone_also_catches_it(model, monkeypatch):
    # Without the slip-reversal guard, the per-robot check of the final impulses (contact.implausible)
    # sees 13 N s where stopping the contacts needs a fraction of that, and the projected Gauss-Seidel
    # fallback gives physical impulses.
    monkeypatch.setattr(contact, "SLIP_REVERSAL_TOL_MPS", math.inf)
    state, params, cmd, dt = _case(model)
    before = _kinetic_energy(model, state)
    after = step(model, params, state, cmd, Flat(), dt)
    assert float(torch.linalg.vector_norm(after.vel, dim=-1).max()) < 1.0
    assert _kinetic_energy(model, after) < before + 0.05


@pytest.mark.parametrize("tol", [5.0, 50.0])
def test_guard_is_per_robot_and_leaves_the_others_bitwise_alone(model, rest, params, tol, monkeypatch):
    # A batch of the blow-up state and a settled robot: the guard changes only the robot it fires on.
    monkeypatch.setattr(contact, "SLIP_REVERSAL_TOL_MPS", tol)
    state, bad_params, cmd, dt = _case(model)
    calm = rest[next(iter(rest))]
    both = State.cat([state, calm])
    p2 = SimParams(**{k: torch.cat([getattr(bad_params, k), getattr(params, k).reshape(1)])
                      for k in SimParams.names()})
    cmd2 = torch.cat([cmd, torch.zeros(1, 6, dtype=torch.float64)])
    out = step(model, p2, both, cmd2, Flat(), dt)
    alone = step(model, params, calm, torch.zeros(1, 6, dtype=torch.float64), Flat(), dt)
    assert float(torch.linalg.vector_norm(out.vel[0], dim=-1).max()) < 1.0
    assert torch.allclose(out.pos[1], alone.pos[0], atol=1e-12, rtol=0)
