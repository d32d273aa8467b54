"""Our SE(2) read-out of a robot pose agrees with the authors' published library.

The authors' own simulated start and end caps per primitive
(shared/reference/open_source_platform_primitive_endcaps.json, decimetres) read through
`states.se2_pose` / `se2_delta` must give the published table entry (primitive_tables.json) once
the planner's importer has rotated it into our frame. If this holds, the validation misses of the
simulated library are physics or gait differences, not frame, sign or heading-axis conventions.
"""
import json
import math

import pytest
import torch
from tensegrity_base.planner.library import import_published
from tensegrity_sim.states import se2_delta, se2_pose

from .conftest import REF


@pytest.fixture(scope="module")
def authors_caps():
    return json.loads((REF / "open_source_platform_primitive_endcaps.json").read_text())


@pytest.fixture(scope="module")
def published():
    tables = json.loads((REF / "primitive_tables.json").read_text())
    return import_published(tables, "open_source_platform", str(REF / "primitive_tables.json"))


def test_authors_end_caps_reproduce_every_published_primitive(authors_caps, published):
    assert len(authors_caps) == 11
    for name, rec in authors_caps.items():
        start = torch.tensor(rec["start_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10
        end = torch.tensor(rec["end_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10
        dx, dy, dth = se2_delta(se2_pose(start), se2_pose(end))[0].tolist()
        ref = published.by_name(name).mean
        assert dx == pytest.approx(ref[0], abs=1e-3), name
        assert dy == pytest.approx(ref[1], abs=1e-3), name
        assert math.degrees(dth) == pytest.approx(math.degrees(ref[2]), abs=0.1), name


def test_a_mirror_image_robot_would_read_as_rolling_backwards(authors_caps, published):
    """Handedness matters: mirrored (y -> -y), the same caps read as a backward roll with dy kept and
    dtheta flipped, because the heading is the principal axis turned +90 degrees. Our simulated rolls
    move forward, so the simulator's robot has the authors' chirality."""
    rec = authors_caps["roll_140_100"]
    flip = torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64)
    start = torch.tensor(rec["start_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10 * flip
    end = torch.tensor(rec["end_endcaps_dm"], dtype=torch.float64).unsqueeze(0) / 10 * flip
    dx, dy, dth = se2_delta(se2_pose(start), se2_pose(end))[0].tolist()
    ref = published.by_name("roll_140_100").mean
    assert dx == pytest.approx(-ref[0], abs=1e-3)
    assert dy == pytest.approx(ref[1], abs=1e-3) and dth == pytest.approx(-ref[2], abs=2e-3)
