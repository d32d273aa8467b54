"""Shared fixtures of the pose tests: a camera like the lab's (robot_3bar.json intrinsics, 2.4 m up)."""
from __future__ import annotations

import numpy as np
import pytest
from tensegrity_base.camera.model import CameraModel, default_overhead_camera


@pytest.fixture(scope="session")
def camera() -> CameraModel:
    # The mounting of robot_3bar.json camera.mounting: overhead, about 2.4 m, looking down.
    return default_overhead_camera((0.0, 0.0), height_m=2.4, tilt_rad=0.1)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
