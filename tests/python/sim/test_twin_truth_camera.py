"""The twin's truth camera: the plant's pose plus the noise --truth-noise asks for."""

import math

import pytest
from tensegrity_base.clock import SteppedClock
from tensegrity_base.errors import InputError
from tensegrity_sim.cli_twin import parse_truth_noise
from tensegrity_sim.twin.robot import TwinCamera


class OneSnapshot:
    """The plant's shared truth, standing still at one pose."""

    def __init__(self, pose):
        self.pose = pose

    def snapshot(self):
        return {"seq": 1, "sim_t": 0.0, "pose": self.pose, "face": "0,3,5"}


def readings(pos_sigma_m, ang_sigma_rad, n=200):
    cam = TwinCamera(OneSnapshot((1.0, 0.5, 0.2)), seed=3, clock=SteppedClock(), pos_sigma_m=pos_sigma_m,
                     ang_sigma_rad=ang_sigma_rad)
    return [cam.read(0.0) for _ in range(n)]


def test_zero_noise_reports_the_plants_exact_pose_and_the_default_noise_spreads_it():
    exact = readings(0.0, 0.0)
    assert all(r.valid and r.pose == pytest.approx((1.0, 0.5, 0.2), abs=1e-12) and r.face == "0,3,5" for r in exact)
    noisy = readings(0.003, math.radians(0.3))
    dx = [r.pose[0] - 1.0 for r in noisy]
    sd = math.sqrt(sum(d * d for d in dx) / len(dx))
    assert 0.002 < sd < 0.004


def test_truth_noise_option_parses_mm_and_deg_and_names_itself_when_bad():
    assert parse_truth_noise("3,0.3") == (3.0, 0.3)
    assert parse_truth_noise("0,0") == (0.0, 0.0)
    for bad in ("3", "a,b", "-1,0", "3,0.3,1"):
        with pytest.raises(InputError, match="--truth-noise"):
            parse_truth_noise(bad)
