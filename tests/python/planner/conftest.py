"""Shared fixtures of the planner tests: the reference folder and the imported open-source library."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tensegrity_base.course import Course
from tensegrity_base.planner.footprint import Footprint
from tensegrity_base.planner.library import PrimitiveLibrary, load_library
from tensegrity_base.planner.motion import compose
from tensegrity_base.planner.result import PlanResult

REPO_ROOT = Path(__file__).resolve().parents[3]
REFERENCE = (REPO_ROOT / "base_station" / "tensegrity_base" / "data" / "reference").resolve()


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    return REFERENCE


@pytest.fixture(scope="session")
def library():
    """open_source_platform library imported from shared/reference/primitive_tables.json."""
    return load_library(REFERENCE / "primitive_tables.json")


@pytest.fixture(scope="session")
def plan_is_valid():
    """The dense exact re-check of a plan (see :func:`assert_plan_valid`)."""
    return assert_plan_valid


def assert_plan_valid(course: Course, library: PrimitiveLibrary, result: PlanResult, footprint: Footprint,
                      tolerance: float, step_m: float = 0.01) -> None:
    """The poses chain through the primitives' means, the last is in the goal region, and the
    footprint never touches an obstacle or the boundary at poses ``step_m`` apart along every
    primitive's motion (straight in the start frame, heading linear: the planner's motion model),
    by exact geometry."""
    assert result.success
    assert len(result.poses) == len(result.primitives) + 1
    for i, name in enumerate(result.primitives):
        start = np.asarray(result.poses[i])
        mean = np.asarray(library.by_name(name).mean)
        np.testing.assert_allclose(compose(start, mean)[:2], result.poses[i + 1][:2], atol=1e-9)
        sweep = np.hypot(mean[0], mean[1]) + footprint.circumscribed_radius * abs(mean[2])
        for f in np.linspace(0.0, 1.0, max(2, int(np.ceil(sweep / step_m)) + 1)):
            pose = compose(start, f * mean)
            assert not course.contains_collision(pose, footprint), f"primitive {i} ({name}) collides at {f:.2f}"
    end = result.poses[-1]
    assert np.hypot(end[0] - course.goal[0], end[1] - course.goal[1]) <= tolerance + 1e-9
