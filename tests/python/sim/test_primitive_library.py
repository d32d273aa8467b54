"""Primitive generation writes the planner's library format; validation against the published library."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from tensegrity_base.planner.library import load_library, save_library
from tensegrity_sim.primitives import Perturbation, build_library, simulate_primitive
from tensegrity_sim.terrain import Flat
from tensegrity_sim.validation import compare, load_published

ROOT = Path(__file__).resolve().parents[3]
COMMITTED = ROOT / "sim" / "libraries" / "open_source_platform_sim.json"


@pytest.mark.slow
def test_generated_library_loads_in_the_planner_and_matches_published_directions(model, params, rest, tmp_path):
    gen = torch.Generator().manual_seed(0)
    names = ["roll_100_100", "roll_140_140", "cw", "ccw"]
    pert = Perturbation(samples=2)
    samples = [simulate_primitive(model, params, rest, n, Flat(), 0.01, pert, gen) for n in names]
    lib = build_library("open_source_platform", samples, params, 0.01, Flat(), pert)
    path = tmp_path / "lib.json"
    save_library(lib, path)
    doc = json.loads(path.read_text())
    assert doc["version"] == 1 and doc["kind"] == "tensegrity-primitive-library"
    assert doc["source"]["kind"] == "simulated" and doc["source"]["params"]["dt_s"] == 0.01
    loaded = load_library(path, platform="open_source_platform")
    assert loaded.names == names
    for p in loaded.primitives:
        assert p.samples == 2 * len(rest)
        assert p.duration_s > 2.0 and p.max_cap_height_m > 0.15
    published = load_published("open_source_platform")
    # What the physics gets right (README): rolls go forward by about the published distance, cw
    # backs off, ccw turns counter-clockwise (medians over faces and samples: single runs of this
    # chaotic tipping can be outliers). cw's clockwise turn is left to the committed library's
    # validation (24 samples): its heading scatters by about 40 deg per run, so the median of these
    # 6 samples has either sign depending on the last bits of the physics.
    by = {s.name: s for s in samples}
    for name in ("roll_100_100", "roll_140_140"):
        ratio = float(np.median(by[name].delta[:, 0])) / published.by_name(name).mean[0]
        assert 0.6 < ratio < 1.5
    assert np.median(by["cw"].delta[:, 0]) < -0.05
    assert np.median(by["ccw"].delta[:, 2]) > 0.05
    rows = {r.name: r for r in compare(loaded, published)}
    assert set(rows) == set(names)


def test_committed_library_is_complete_and_loads():
    lib = load_library(COMMITTED, platform="open_source_platform")
    assert sorted(lib.names) == sorted(load_published("open_source_platform").names)
    for p in lib.primitives:
        assert p.samples >= 3
        cov = p.cov
        assert all(cov[i][i] >= 0 for i in range(3))
        assert all(math.isclose(cov[i][j], cov[j][i], abs_tol=1e-12) for i in range(3) for j in range(3))
    assert lib.source["kind"] == "simulated"


def test_authors_start_is_their_unsettled_pose_with_balanced_prestress(model, params):
    from tensegrity_base.gaits import face_from_cap_heights
    from tensegrity_sim.physics import end_caps, tendon_lengths
    from tensegrity_sim.rest import authors_start

    starts = authors_start(model, params)
    assert list(starts) == ["0,2,5"]  # the authors' re-mapping: lower cap of each rod
    s = starts["0,2,5"]
    caps = end_caps(model, s)[0]
    assert face_from_cap_heights(caps[:, 2].tolist()) == "2,3,5"  # resting on four caps, not settled
    lengths_mm = tendon_lengths(model, caps.unsqueeze(0))[0, :6] * 1000
    # The authors' start shape (shared/reference endcaps file): actuated lengths 212/231/151/171/211/192 mm.
    assert lengths_mm.tolist() == pytest.approx([212, 231, 151, 171, 211, 192], abs=1.0)
    rest_mm = s.rest[0, :6] * 1000
    assert bool((rest_mm <= lengths_mm + 1e-9).all()) and bool((lengths_mm - rest_mm < 1.0).all())


# --- the authors' gait execution (tensegrity_sim.authors_gait) ---------------------------------------

def test_authors_targets_are_their_runners_min_length_plus_range():
    # run_primitive (experiments/simulation_runner.py of nchen9191/tensegrity_diff_physics_public):
    # rolls target 80 mm + pos x RANGE site to site (RANGE A on even tendons), cw 70 mm + pos x 120 mm,
    # ccw 100 mm + pos x 100 mm; done tolerance 0.1 of RANGE.
    from tensegrity_sim.authors_gait import AuthorsGaitConfig, authors_targets

    cfg = AuthorsGaitConfig()
    rows, ranges = authors_targets("roll_140_120", "0,2,5", cfg)
    assert ranges == pytest.approx([140, 120, 140, 120, 140, 120])
    assert rows[0] == pytest.approx([220, 200, 94, 200, 220, 92])  # gait row [1, 1, 0.1, 1, 1, 0.1]
    assert rows[-1] == pytest.approx([220, 200, 220, 200, 220, 200])
    rows, ranges = authors_targets("cw", "0,2,5", cfg)
    assert ranges == pytest.approx([120] * 6) and rows[0] == pytest.approx([70, 70, 70, 190, 70, 190])
    rows, _ = authors_targets("ccw", "0,2,5", cfg)
    from tensegrity_base.gaits import gait_targets_mm

    assert np.allclose(rows, gait_targets_mm("ccw", "0,2,5"))
    # On another face the RANGE travels with its gait column, as the gait tables re-map it.
    rows, ranges = authors_targets("roll_140_120", "1,2,4", cfg)
    assert ranges == pytest.approx([120, 140, 140, 140, 120, 120])  # canonical columns [1, 2, 0, 4, 5, 3]


@pytest.fixture(scope="module")
def authors_model():
    import dataclasses

    from tensegrity_sim.authors_gait import AUTHORS_SITE_OFFSET_M
    from tensegrity_sim.model import RobotModel
    from tensegrity_sim.robot import load_robot

    desc = dataclasses.replace(load_robot("open_source_platform"), site_offset_m=AUTHORS_SITE_OFFSET_M)
    return RobotModel.build(desc, dtype=torch.float64)


@pytest.mark.slow
def test_authors_setting_rolls_a_long_range_roll_without_timing_out(authors_model):
    # The firmware's STEP_REACHED cycle leaves the robot collapsed after a RANGE 140 step (tendons 0 and
    # 3 slack far below their targets, later steps time out); the authors' per-tendon stop and no-payout
    # of slack tendons finish every step. One nominal run from their start (deterministic; a single
    # tip-over is chaotic, so the distance bound is generous: published 0.201 m).
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.rest import authors_start

    params = SimParams.from_robot(authors_model)
    rest = authors_start(authors_model, params)
    pert = Perturbation(samples=1)
    s = simulate_primitive(authors_model, params, rest, "roll_140_100", Flat(), 0.01, pert,
                           torch.Generator().manual_seed(0), controller="authors")
    assert not bool(s.timed_out.any())
    assert 0.05 < float(s.delta[0, 0]) < 0.35
    assert 2.0 < float(s.duration_s[0]) < 20.0


def test_primitives_cli_records_the_authors_setting_and_rejects_a_bad_site_offset(tmp_path, capsys):
    from tensegrity_sim.cli import main

    out = tmp_path / "lib.json"
    assert main(["primitives", "--out", str(out), "--controller", "authors", "--start", "authors",
                 "--only", "roll_100_100", "--samples", "1", "--compare", ""]) == 0
    doc = json.loads(out.read_text())
    assert doc["source"]["params"]["controller"] == "authors"
    assert doc["source"]["params"]["dt_s"] == 0.0025  # the libraries' step (cli_common.PRIMITIVES_DT_S)
    assert doc["source"]["params"]["site_offset_m"] == pytest.approx(0.00775)
    # the versions the numbers came from (a new torch or numpy can move a chaotic rollout's last bits)
    assert doc["source"]["versions"]["torch"] == torch.__version__
    assert doc["source"]["versions"]["numpy"] == np.__version__
    assert load_library(out, platform="open_source_platform").names == ["roll_100_100"]
    capsys.readouterr()
    assert main(["primitives", "--out", str(out), "--site-offset-m", "0.05"]) == 2
    assert "--site-offset-m must be in" in capsys.readouterr().err


def test_authors_controller_ticks_at_their_step_on_a_finer_physics_step(authors_model, monkeypatch):
    """Their PID sums and differences the error per control step (their simulator's 10 ms), so on a
    5 ms physics step it must tick every second step, its command held in between; on a 10 ms step it
    ticks every step."""
    from tensegrity_sim import authors_gait
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.rest import authors_start

    params = SimParams.from_robot(authors_model)
    start = authors_start(authors_model, params)["0,2,5"]
    rows, ranges = authors_gait.authors_targets("roll_100_100", "0,2,5", authors_gait.AuthorsGaitConfig())
    real_control = authors_gait._control
    counts = {"ticks": 0, "steps": 0}
    held = []

    def control(*args, **kwargs):
        counts["ticks"] += 1
        out = real_control(*args, **kwargs)
        held.append(out[1].clone())
        return out

    def progress(n):
        counts["steps"] += n

    monkeypatch.setattr(authors_gait, "_control", control)
    for dt, per_tick in ((0.01, 1), (0.005, 2)):
        counts.update(ticks=0, steps=0)
        held.clear()
        result = authors_gait.run_gait_authors(
            authors_model, params, start, torch.tensor([rows], dtype=torch.float64),
            torch.tensor([ranges], dtype=torch.float64), torch.tensor([80.0], dtype=torch.float64), Flat(), dt,
            settle_s=0.2, max_time_s=3.0, progress=progress)
        assert counts["steps"] == per_tick * counts["ticks"] and counts["ticks"] > 50
        assert any(float(h.abs().max()) > 0.1 for h in held)  # the motors did run
        assert float((result.state.pos - start.pos).abs().max()) > 0.005  # and moved the robot


def test_firmware_mirror_holds_each_tendon_to_its_struts_tolerance(model, params, rest, monkeypatch):
    # A strut gets one tolerance per step for its two tendons (LOAD_PRIMITIVE), so on roll_100_140
    # strut 2 holds tendon 5 (RANGE 140, 49 mm alone) to tendon 0's 15 mm; the mirror must too, or
    # the library predicts a gait the struts do not run.
    import tensegrity_sim.primitives as prim
    from tensegrity_base.dispatch.load import driven_tendons, load_messages

    seen = {}

    class Captured(Exception):
        pass

    def capture(model, params, state, targets, tol, *a, **k):
        seen["tol"] = tol
        raise Captured

    monkeypatch.setattr(prim, "run_gait", capture)
    with pytest.raises(Captured):
        simulate_primitive(model, params, rest, "roll_100_140", Flat(), 0.01, Perturbation(samples=1),
                           torch.Generator().manual_seed(0))
    for row, face in zip(seen["tol"].tolist(), rest, strict=True):
        msgs = load_messages(0, "roll_100_140", face)
        for s, (ta, tb) in driven_tendons().items():
            sent_mm = msgs[s]["steps"][0]["tolerance_dmm"] / 10.0
            assert row[ta] == pytest.approx(sent_mm) and row[tb] == pytest.approx(sent_mm)


def test_authors_gait_config_gravity_reaches_the_physics(authors_model):
    """`AuthorsGaitConfig.gravity_mps2` (the ablation of the authors' engine, whose 9.81 is dm/s^2):
    a robot held 0.1 m above the ground with every tendon already at its target falls 0.5 g t^2."""
    import dataclasses

    from tensegrity_sim.authors_gait import AuthorsGaitConfig, run_gait_authors
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.physics import end_caps, tendon_lengths
    from tensegrity_sim.rest import authors_start

    params = SimParams.from_robot(authors_model)
    start = authors_start(authors_model, params)["0,2,5"]
    start = dataclasses.replace(start, pos=start.pos + torch.tensor([0.0, 0.0, 0.1], dtype=start.pos.dtype))
    here = tendon_lengths(authors_model, end_caps(authors_model, start))[:, :6] * 1000.0
    z0 = float(end_caps(authors_model, start)[0, :, 2].mean())
    for g in (9.81, 0.981):
        res = run_gait_authors(authors_model, params, start, here.view(1, 1, 6), torch.full((1, 6), 100.0,
                               dtype=torch.float64), torch.full((1,), 80.0, dtype=torch.float64), Flat(), 0.0025,
                               AuthorsGaitConfig(gravity_mps2=g), settle_s=0.1)
        t = float(res.done_time_s[0]) + 0.1
        drop = z0 - float(end_caps(authors_model, res.state)[0, :, 2].mean())
        assert drop == pytest.approx(0.5 * g * t * t, rel=0.05), (g, t, drop)
