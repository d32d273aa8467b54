"""Shared fixtures for the simulator tests (float64, one CPU thread, the open-source platform)."""
from pathlib import Path

import pytest
import torch

REF = (Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "reference").resolve()


@pytest.fixture(scope="session", autouse=True)
def _one_thread():
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def model():
    from tensegrity_sim.model import RobotModel
    from tensegrity_sim.robot import load_robot

    return RobotModel.build(load_robot("open_source_platform"), dtype=torch.float64)


@pytest.fixture(scope="session")
def params(model):
    from tensegrity_sim.model import SimParams

    return SimParams.from_robot(model)


@pytest.fixture(scope="session")
def rest(model, params):
    """{face: settled state} on flat ground at dt = 0.01 s."""
    from tensegrity_sim.rest import rest_states

    return rest_states(model, params, 0.01)


@pytest.fixture(scope="session")
def sites_model():
    """The open-source platform with its tendons on the robot file's body-fixed sites (`tendons.sites`)."""
    from tensegrity_sim.model import RobotModel
    from tensegrity_sim.robot import load_robot, with_attachment

    return RobotModel.build(with_attachment(load_robot("open_source_platform"), "sites"), dtype=torch.float64)


@pytest.fixture(scope="session")
def sites_rest(sites_model):
    """{face: settled state} of `sites_model` on flat ground at dt = 0.01 s."""
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.rest import rest_states

    return rest_states(sites_model, SimParams.from_robot(sites_model), 0.01)
