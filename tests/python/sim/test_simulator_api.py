"""The SIL stepping API: reset on a face or pose, motor commands in, caps and tendon lengths out."""
import math

import numpy as np
import pytest
from tensegrity_base.errors import InputError
from tensegrity_sim.simulator import Simulator


@pytest.fixture(scope="module")
def sim():
    return Simulator("open_source_platform")


def test_reset_puts_the_robot_at_rest_at_the_asked_pose(sim):
    out = sim.reset(face="0,2,5", pose=(1.0, 0.5, 0.3))
    assert out.endcaps_m.shape == (6, 3) and out.tendon_lengths_m.shape == (9,)
    assert out.pose == pytest.approx([1.0, 0.5, 0.3], abs=1e-9)
    assert out.endcaps_m[:, 2].min() == pytest.approx(0.0175, abs=2e-3)  # caps rest on the floor
    # Actuated tendons hold the rest shape: 200 mm (RANGE 100 at position 1), within tolerance.
    assert np.all(np.abs(out.tendon_lengths_m[:6] - 0.200) < 0.015)


def test_motor_command_winds_the_tendon_the_firmware_way(sim):
    sim.reset(face="0,2,5")
    start = sim.step([0.0] * 6).tendon_lengths_m
    flip = sim.model.desc.dir_flip
    cmd = [0.0] * 6
    cmd[2] = -0.7 * flip[2]  # logical "shorten tendon 2", through the motor's direction flip
    for _ in range(100):
        out = sim.step(cmd)
    assert out.time_s == pytest.approx(1.01)
    # 1 s at 70 % PWM winds about 0.7 x 0.0645 m/s = 45 mm of tendon 2.
    assert start[2] - out.tendon_lengths_m[2] == pytest.approx(0.7 * sim.model.winch_speed, rel=0.25)
    assert abs(out.tendon_lengths_m[0] - start[0]) < 0.01


def test_every_face_of_the_roll_cycle_can_be_reset(sim):
    for face in ("0,2,5", "1,2,4", "0,3,4"):
        out = sim.reset(face=face, pose=(0.0, 0.0, 0.0))
        from tensegrity_base.gaits import tables

        assert tables.FACE_MAPPING[out.ground_face] == tables.FACE_MAPPING[face]
        assert math.isfinite(out.pose[2])


def test_bad_input_is_refused(sim):
    sim.reset()
    with pytest.raises(InputError, match="finite"):
        sim.step([float("nan")] * 6)
    with pytest.raises(InputError, match="ground face"):
        sim.reset(face="0,1,2")


def test_read_out_is_the_physics_end_caps_lengths_and_pose(sim):
    """Simulator writes its read-out in plain Python (speed); it must agree with physics.end_caps,
    tendon_lengths and states.se2_pose of its state, mid-gait, when the robot is off its rest pose."""
    import torch
    from tensegrity_sim.physics import end_caps, tendon_lengths
    from tensegrity_sim.states import se2_pose

    sim.reset(face="0,2,5", pose=(0.4, -0.2, 2.0))
    flip = np.asarray(sim.model.desc.dir_flip, dtype=float)
    for _ in range(80):  # wind tendons 1 and 4 in: the robot tips over
        out = sim.step(-0.8 * flip * np.array([0, 1, 0, 0, 1, 0]))
    caps = end_caps(sim.model, sim.state)
    assert np.allclose(out.endcaps_m, caps[0].numpy(), atol=1e-12, rtol=0)
    assert np.allclose(out.tendon_lengths_m, tendon_lengths(sim.model, caps)[0].numpy(), atol=1e-12, rtol=0)
    assert np.allclose(out.pose, se2_pose(caps)[0].numpy(), atol=1e-12, rtol=0)
    lowest = torch.argsort(caps[0, :, 2], stable=True)[:3].sort().values.tolist()
    assert out.ground_face == ",".join(map(str, lowest))
    assert out.tendon_lengths_m[1] < 0.19  # the motors did change the shape


def test_a_substepped_simulator_starts_at_rest_for_its_physics_step():
    """With substeps the physics runs at dt / substeps, so the rest states must be settled at that step:
    settled at the call's 10 ms instead, the robot moved 1.6 mm in its first second at 2.5 ms."""
    sim = Simulator("open_source_platform", dt=0.01, substeps=4)
    start = sim.reset(face="0,2,5").endcaps_m
    for _ in range(100):
        out = sim.step([0.0] * 6)
    assert out.time_s == pytest.approx(1.0)
    assert np.abs(out.endcaps_m - start).max() < 0.8e-3


def test_the_default_simulator_steps_the_physics_at_the_libraries_step():
    """One physics step for the twin, `Simulator` and the libraries (timestep.PHYSICS_DT_S): a call of
    10 ms runs four physics steps of 2.5 ms, one of 5 ms two, one of 3 ms two of 1.5 ms."""
    import json
    from pathlib import Path

    from tensegrity_sim.timestep import PHYSICS_DT_S

    assert Simulator("open_source_platform").physics_dt_s == pytest.approx(PHYSICS_DT_S, abs=1e-15)
    assert Simulator("open_source_platform", dt=0.005).substeps == 2
    assert Simulator("open_source_platform", dt=0.003).physics_dt_s == pytest.approx(0.0015)
    lib = Path(__file__).resolve().parents[3] / "sim" / "libraries" / "open_source_platform_sim_landing.json"
    assert json.loads(lib.read_text())["source"]["params"]["dt_s"] == PHYSICS_DT_S
    with pytest.raises(InputError, match="dt"):
        Simulator("open_source_platform", dt=0.0)
