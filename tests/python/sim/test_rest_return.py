"""Chained primitives in the physics, at the libraries' 2.5 ms step (nominal parameters, landing faces):

- a primitive that returns to the 200 mm rest shape at its end (gaits.execution_targets_mm) leaves the
  next one the start the library predicts from; without the return, a roll_140_140 left every tendon
  at 240 mm and the roll_120_120 after it went 6 cm and 7 deg elsewhere;
- the library generator's chain rule (primitives.chain_share, `tensegrity-sim primitives --chainable`)
  tells the primitives that keep the robot on the library's faces from those that do not.
"""
from __future__ import annotations

import math

import pytest
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.gaits import execution_targets_mm, gait_targets_mm
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, tendon_lengths
from tensegrity_sim.primitives import Perturbation, chain_share, simulate_primitive
from tensegrity_sim.rest import LANDING_FACES, face_of, rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import se2_delta, se2_pose
from tensegrity_sim.terrain import Flat

DT = 0.0025
START = "0,3,5"


@pytest.fixture(scope="module")
def physics():
    torch.set_num_threads(1)
    model = RobotModel.build(load_robot("open_source_platform"), dtype=torch.float64)
    params = SimParams.from_robot(model)
    return model, params, rest_states(model, params, DT, faces="landing")


def _run(model, params, name, face, start: State, targets_of):
    kw = {"dtype": model.dtype}
    targets = torch.tensor([targets_of(name, face)], **kw)
    tol = torch.tensor([strut_tolerances_mm(name, face)], **kw)
    res = run_gait(model, params, start, targets, tol, Flat(), DT, settle_s=1.0)
    d = se2_delta(se2_pose(end_caps(model, start)), se2_pose(end_caps(model, res.state)))[0]
    return d, face_of(model, res.state)[0], res.state


def _error(a, b) -> tuple[float, float]:
    e = (a - b).tolist()
    return math.hypot(e[0], e[1]), abs(math.degrees(math.atan2(math.sin(e[2]), math.cos(e[2]))))


@pytest.mark.parametrize("targets_of,returns", [(execution_targets_mm, True), (gait_targets_mm, False)])
def test_a_primitive_after_a_range_140_roll_starts_where_the_library_does(physics, targets_of, returns):
    model, params, rest = physics
    _, face, after = _run(model, params, "roll_140_140", START, rest[START], targets_of)
    assert face in LANDING_FACES
    lengths = tendon_lengths(model, after)[0, :6] * 1000.0
    chained, _, _ = _run(model, params, "roll_120_120", face, after, targets_of)
    from_rest, _, _ = _run(model, params, "roll_120_120", START, rest[START], targets_of)
    t, h = _error(chained, from_rest)
    if returns:
        assert (lengths - 200.0).abs().max() < 5.0, f"tendons after the return: {lengths.tolist()}"
        assert t < 0.03 and h < 6.0, f"roll_120_120 after roll_140_140: {t:.3f} m, {h:.1f} deg from its prediction"
    else:  # the cause, pinned: the gait alone leaves the robot at 240 mm and the next roll goes elsewhere
        assert (lengths - 240.0).abs().min() < 5.0
        assert t > 0.04, f"without the return roll_120_120 was expected off its prediction, got {t:.3f} m"


def test_chain_rule_keeps_the_primitives_that_land_on_the_library_faces(physics):
    model, params, rest = physics
    gen = torch.Generator().manual_seed(0)
    one = Perturbation(samples=1)
    orbit = set(rest)
    keeps = simulate_primitive(model, params, rest, "roll_100_100", Flat(), DT, one, gen)
    leaves = simulate_primitive(model, params, rest, "roll_140_100", Flat(), DT, one, gen)
    assert chain_share(keeps, orbit) == 1.0
    # roll_140_100 from a landing face rolls back and lands on a roll-cycle face or between faces
    assert chain_share(leaves, orbit) == 0.0, leaves.end_faces


def test_a_sample_whose_sensor_leaves_its_range_counts_as_faulted(physics, monkeypatch):
    """The generator mirrors the strut's SENSOR_RANGE: a sample in which a sensed tendon length leaves
    the sensor range is one the strut would abort, so it is counted faulted and kept out of the mean.
    roll_140_140 pays its tendons out to 240 mm: inside the strut's 60-360 mm, outside a 230 mm ceiling."""
    import tensegrity_sim.primitives as prim

    model, params, rest = physics
    gen = torch.Generator().manual_seed(0)
    one = Perturbation(samples=1)
    inside = simulate_primitive(model, params, rest, "roll_140_140", Flat(), DT, one, gen)
    assert not inside.sensor_range.any() and not inside.faulted.any()
    monkeypatch.setattr(prim, "SENSOR_RANGE_MM", (60.0, 230.0))
    outside = simulate_primitive(model, params, rest, "roll_140_140", Flat(), DT, one, gen)
    assert outside.sensor_range.all() and outside.faulted.all()
    assert chain_share(outside, set(rest)) == 0.0


def test_chainable_share_out_of_range_is_refused(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "tensegrity_sim.cli", "primitives", "--chainable", "1.5",
                        "--out", str(tmp_path / "lib.json")], capture_output=True, text=True)
    assert p.returncode == 2
    assert "--chainable" in p.stderr and "between 0 and 1" in p.stderr
    assert not (tmp_path / "lib.json").exists()
