"""System identification recovers hidden friction, restitution and Baumgarte together.

Drops (released at rest) carry restitution and Baumgarte; throws (released moving sideways) make
the caps slide and so carry friction. Procedure (sysid.py): Adam on epsilon and beta from the drops,
then a scan of mu over its bounds on the throws (the loss in mu is rough, see `scan`).
"""
import pytest
import torch
from tensegrity_sim.dataset import load_runs, save_runs
from tensegrity_sim.model import SimParams
from tensegrity_sim.sysid import identify, rollout_loss, scan, throw_runs
from tensegrity_sim.terrain import Flat

DT = 0.01
THROWS = [(0.4, 0.0), (0.0, -0.4), (-0.3, 0.3), (-0.2, -0.35)]


@pytest.mark.slow
def test_sysid_recovers_hidden_friction_restitution_and_baumgarte(model, params, rest, tmp_path):
    hidden = SimParams.from_robot(model, restitution=-0.5, baumgarte=0.25, friction=0.8)
    rests = list(rest.values())
    drops = throw_runs(model, hidden, rests, [0.02, 0.03, 0.04, 0.05], [(0.0, 0.0)] * 4, Flat(), DT)
    throws = throw_runs(model, hidden, rests, [0.01] * 4, THROWS, Flat(), DT)
    save_runs(drops + throws, tmp_path / "runs.json")
    runs = load_runs(tmp_path / "runs.json")  # through the file format
    drops, throws = runs[:4], runs[4:]
    train, holdout = drops[:3] + throws[:3], [drops[3], throws[3]]

    first = identify(model, params, drops[:3], ["restitution", "baumgarte"], Flat(), DT, iters=40, lr=0.05,
                     start_velocity="diff", checkpoints="frames")
    fitted = params.replace(**{k: model.tensor(v) for k, v in first.final.items()})
    mu, _, _ = scan(model, fitted, throws[:3], "friction", Flat(), DT)
    fitted = fitted.replace(friction=model.tensor(mu))

    assert mu == pytest.approx(0.8, rel=0.10)
    assert first.final["restitution"] == pytest.approx(-0.5, rel=0.10)
    assert first.final["baumgarte"] == pytest.approx(0.25, rel=0.10)
    with torch.no_grad():
        def loss(p, rs):
            return float(rollout_loss(model, p, rs, Flat(), DT, "diff", "frames"))

        assert loss(fitted, train) <= loss(params, train) / 10
        assert loss(fitted, holdout) <= loss(params, holdout) / 10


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
