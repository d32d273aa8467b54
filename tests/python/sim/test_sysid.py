"""System identification recovers hidden contact parameters from synthetic recorded runs."""
import pytest
import torch
from tensegrity_sim.dataset import import_authors, load_runs, save_runs
from tensegrity_sim.model import SimParams
from tensegrity_sim.sysid import drop_runs, identify, rollout_loss
from tensegrity_sim.terrain import Flat

DT = 0.01


@pytest.mark.slow
def test_sysid_recovers_hidden_restitution_and_baumgarte(model, params, rest, tmp_path):
    hidden = SimParams.from_robot(model, restitution=-0.5, baumgarte=0.25, friction=0.8)
    rests = list(rest.values())
    runs = drop_runs(model, hidden, rests, [0.02, 0.03, 0.04, 0.05, 0.035], Flat(), DT)
    save_runs(runs, tmp_path / "runs.json")
    runs = load_runs(tmp_path / "runs.json")  # through the file format
    start = params.replace(friction=hidden.friction)  # friction known here; see README (sysid)
    res = identify(model, start, runs[:4], ["restitution", "baumgarte"], Flat(), DT, iters=25, lr=0.05,
                   holdout=runs[4:], start_velocity="zero", checkpoints="frames")
    assert res.final["restitution"] == pytest.approx(-0.5, rel=0.10)
    assert res.final["baumgarte"] == pytest.approx(0.25, rel=0.10)
    assert res.best_loss <= res.losses[0] / 10
    assert res.holdout_loss_final < res.holdout_loss_initial


def test_hidden_parameters_reproduce_their_own_runs_exactly(model, params, rest):
    hidden = SimParams.from_robot(model, restitution=-0.5, baumgarte=0.25, friction=0.8)
    runs = drop_runs(model, hidden, list(rest.values())[:1], [0.03], Flat(), DT, seconds=0.2)
    with torch.no_grad():
        assert rollout_loss(model, hidden, runs, Flat(), DT, "zero", "frames") < 1e-20
        assert rollout_loss(model, params, runs, Flat(), DT, "zero", "frames") > 1e-8


def test_authors_format_importer_converts_decimetres_and_targets(tmp_path):
    import json

    frames = []
    for i in range(3):
        f = {"time": 0.1 * i, "target_gaits": [1, 1, 0.1, 1, 1, 0.1] if i < 2 else [0, 1, 1, 0, 1, 0.1],
             "controls": [0.0] * 6}
        for r, rod in enumerate(("rod_01", "rod_23", "rod_45")):
            f[f"{rod}_end_pt1"] = [r, 0.0, 0.175]
            f[f"{rod}_end_pt2"] = [r, 2.95, 0.175 + i]
        frames.append(f)
    p = tmp_path / "authors_run.json"
    p.write_text(json.dumps(frames))
    run = import_authors(p)
    assert run.caps.shape == (3, 6, 3)
    assert run.caps[2, 1].tolist() == pytest.approx([0.0, 0.295, 0.2175])  # dm -> m
    assert run.targets_mm[0].tolist() == pytest.approx([200, 200, 110, 200, 200, 110])
    assert run.steps.tolist() == [0, 0, 1]
    bad = tmp_path / "bad.json"
    del frames[1]["rod_23_end_pt2"]
    bad.write_text(json.dumps(frames))
    from tensegrity_base.errors import InputError

    with pytest.raises(InputError, match=r"frames\[1\]\.rod_23_end_pt2"):
        import_authors(bad)
