"""`tensegrity-sim sysid` (method robust) recovers hidden friction, restitution and Baumgarte together.

Synthetic runs made with hidden parameters: drops released at rest carry epsilon and beta, throws
released sliding sideways carry mu. The fit starts from the robot file's values (the authors'
identified (1.172, -0.24, 0.336)): a coarse-to-fine grid, all candidates rolled out in one batch,
initialises multi-start Adam on all three parameters and all runs (sysid_fit.py).
"""
import json

import numpy as np
import pytest
import torch
from tensegrity_sim.cli import main
from tensegrity_sim.dataset import load_runs, save_runs
from tensegrity_sim.model import SimParams
from tensegrity_sim.sysid import identification_runs, rollout_loss, throw_runs
from tensegrity_sim.sysid_fit import CONTACT, candidate_losses, identify_robust
from tensegrity_sim.terrain import Flat

DT = 0.01
# (1.0, -0.1, 0.4): a small |epsilon| (10 % is +-0.01), where fitting epsilon and beta from drops
# with mu held at the file's value missed by 11-60 %; (0.35, -0.7, 0.6) is far from the defaults.
HIDDEN = [(0.8, -0.5, 0.25), (1.0, -0.1, 0.4), (0.35, -0.7, 0.6)]


@pytest.mark.slow
@pytest.mark.parametrize("mu,eps,beta", HIDDEN)
def test_sysid_recovers_hidden_contact_parameters(model, params, rest, tmp_path, mu, eps, beta):
    hidden = SimParams.from_robot(model, friction=mu, restitution=eps, baumgarte=beta)
    train, holdout = identification_runs(model, hidden, list(rest.values()), Flat(), DT)
    save_runs(train + holdout, tmp_path / "runs.json")
    runs = load_runs(tmp_path / "runs.json")  # through the file format
    train, holdout = runs[:len(train)], runs[len(train):]
    res = identify_robust(model, params, train, list(CONTACT), Flat(), DT, holdout=holdout)
    for name, truth in zip(CONTACT, (mu, eps, beta), strict=True):
        assert res.final[name] == pytest.approx(truth, rel=0.10), name
    assert res.best_loss <= res.losses[0] / 10
    assert res.holdout_loss_final <= res.holdout_loss_initial / 10


def test_candidate_losses_equal_one_rollout_per_parameter_set(model, params, rest):
    hidden = SimParams.from_robot(model, friction=0.8, restitution=-0.5, baumgarte=0.25)
    rests = list(rest.values())[:1]
    runs = throw_runs(model, hidden, rests, [0.02, 0.01], [(0.0, 0.0), (0.3, 0.1)], Flat(), DT, seconds=0.15)
    sets = [(1.172, -0.24, 0.336), (0.8, -0.5, 0.25), (0.4, 0.1, 0.7)]
    with torch.no_grad():
        batched = candidate_losses(model, params, torch.tensor(sets, dtype=torch.float64), list(CONTACT), runs,
                                   Flat(), DT).tolist()
        one_by_one = [float(rollout_loss(model, SimParams.from_robot(model, friction=m, restitution=e, baumgarte=b),
                                         runs, Flat(), DT, "diff", "frames")) for m, e, b in sets]
    assert batched == pytest.approx(one_by_one, rel=1e-9)
    assert batched[1] < 1e-7 < batched[0]  # the hidden set replays its own runs (frame 1 offset only)


def test_candidate_losses_have_a_gradient_per_candidate(model, params, rest):
    hidden = SimParams.from_robot(model, friction=0.8, restitution=-0.5, baumgarte=0.25)
    runs = throw_runs(model, hidden, list(rest.values())[:1], [0.02], [(0.0, 0.0)], Flat(), DT, seconds=0.1)
    x = torch.tensor([[1.0, -0.3, 0.3], [1.0, -0.7, 0.3]], dtype=torch.float64, requires_grad=True)
    candidate_losses(model, params, x, list(CONTACT), runs, Flat(), DT).sum().backward()
    g = x.grad.numpy()
    assert np.all(np.isfinite(g)) and np.abs(g[:, 1]).min() > 0
    # Restitution too weak (-0.3) and too strong (-0.7) pull opposite ways.
    assert np.sign(g[0, 1]) != np.sign(g[1, 1])


def test_cli_sysid_robust_writes_a_report(tmp_path, capsys):
    runs = tmp_path / "runs.json"
    assert main(["synth-runs", "--out", str(runs), "--heights", "0.03", "--throws", "0.3,0", "--seconds", "0.1",
                 "--param", "restitution=-0.5", "--param", "friction=0.8"]) == 0
    report = tmp_path / "report"
    assert main(["sysid", str(runs), "--report", str(report), "--checkpoints", "frames", "--grid-points", "3",
                 "--zooms", "0", "--starts", "2", "--iters", "2"]) == 0
    doc = json.loads((report / "identified.json").read_text())
    assert doc["method"] == "robust" and set(doc["identified"]) == set(CONTACT)
    assert doc["loss_best_m2"] <= doc["loss_initial_m2"]
    assert (report / "loss_curve.png").stat().st_size > 1000
    assert main(["sysid", str(runs), "--report", str(report), "--zooms", "-1"]) == 2
    assert "--zooms" in capsys.readouterr().err
