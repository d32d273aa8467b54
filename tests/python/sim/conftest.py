"""Shared fixtures for the simulator tests (float64, one CPU thread, the open-source platform).

Every test here needs torch and the offline sim tool. A machine set up with
`scripts/setup.sh --no-torch` has neither: there each test module of this folder is reported as
skipped, with the reason, instead of failing to import (`pytest_pycollect_makemodule` below).
"""
import importlib.util
import os
from pathlib import Path

import pytest

REF = (Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "reference").resolve()

#: Why this folder cannot run here, or None when torch and tensegrity_sim are both installed.
MISSING = next((f"{name} is not installed (scripts/setup.sh --no-torch leaves out the offline sim tool; "
                f"run scripts/setup.sh without it to run these tests)"
                for name in ("torch", "tensegrity_sim") if importlib.util.find_spec(name) is None), None)


class _SkippedModule(pytest.Module):
    """A test module that is not imported (it would import torch) and reports itself skipped."""

    def collect(self):
        pytest.skip(MISSING)


def pytest_pycollect_makemodule(module_path, parent):
    if MISSING is not None:
        return _SkippedModule.from_parent(parent, path=module_path)
    return None


#: torch's intra-op threads for these tests: 1, or $TG_TORCH_THREADS (the suite must give the same
#: answers with 1 and 2; e.g. `TG_TORCH_THREADS=2 OMP_NUM_THREADS=2 pytest tests/python/sim`).
THREADS = int(os.environ.get("TG_TORCH_THREADS", "1"))


@pytest.fixture(scope="session", autouse=True)
def _one_thread():
    import torch

    torch.set_num_threads(THREADS)


@pytest.fixture(scope="session")
def model():
    import torch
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
    import torch
    from tensegrity_sim.model import RobotModel
    from tensegrity_sim.robot import load_robot, with_attachment

    return RobotModel.build(with_attachment(load_robot("open_source_platform"), "sites"), dtype=torch.float64)


@pytest.fixture(scope="session")
def sites_rest(sites_model):
    """{face: settled state} of `sites_model` on flat ground at dt = 0.01 s."""
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.rest import rest_states

    return rest_states(sites_model, SimParams.from_robot(sites_model), 0.01)
