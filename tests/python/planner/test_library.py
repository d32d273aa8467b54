"""Primitive library: importer against the published tables, our format's round trip and errors."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.planner.library import (
    PUBLISHED_ORDER,
    library_to_dict,
    load_library,
    save_library,
)


@pytest.mark.parametrize("platform", ["open_source_platform", "original_platform", "reproduced_platform"])
def test_importer_matches_published_table_rotated_into_planner_frame(reference_dir, platform):
    # shared/reference/README.md: published body +y is the rolling direction, +x the principal axis;
    # the planner's x is the rolling direction, so ours (dx, dy) = (t_y, -t_x), dtheta unchanged.
    table = json.loads((reference_dir / "primitive_tables.json").read_text())[platform]
    lib = load_library(reference_dir / "primitive_tables.json", platform)
    assert lib.platform == platform
    assert lib.names == list(PUBLISHED_ORDER)
    for prim in lib.primitives:
        row = table[prim.name]
        assert prim.mean[0] == pytest.approx(row["t_m"][1], abs=1e-9)
        assert prim.mean[1] == pytest.approx(-row["t_m"][0], abs=1e-9)
        assert prim.mean[2] == pytest.approx(row["dtheta_rad_atan2_R10_R00"], abs=1e-5)
        assert prim.max_cap_height_m == pytest.approx(row["max_cap_height_m"])


def test_imported_rolls_go_forward_and_turns_turn(library):
    # In the planner frame every roll moves mostly along +x; cw turns clockwise, ccw counter-clockwise.
    for prim in library.primitives:
        if prim.gait == "roll":
            assert prim.mean[0] > 0.15 and abs(prim.mean[1]) < 0.05
    assert library.by_name("cw").mean[2] < -0.3
    assert library.by_name("ccw").mean[2] > 0.3
    assert library.by_name("roll_120_140").ranges_mm == (120, 140)
    # turning in place costs time: four target shapes against the roll's three
    assert library.by_name("cw").duration_s > library.by_name("roll_100_100").duration_s


def test_round_trip_of_our_format(tmp_path, library):
    path = tmp_path / "lib.json"
    save_library(library, path)
    data = json.loads(path.read_text())
    assert data["version"] == 1 and data["kind"] == "tensegrity-primitive-library"
    assert data["source"]["kind"] == "imported"
    again = load_library(path)
    assert again.names == library.names
    np.testing.assert_allclose(again.means(), library.means())
    assert load_library(path, "open_source_platform").platform == "open_source_platform"


def test_reader_rejects_unknown_version_and_bad_fields(tmp_path, library):
    good = library_to_dict(library)
    cases = {
        "version": ({**good, "version": 2}, "version"),
        "gait": ({**good, "primitives": [{**good["primitives"][0], "gait": "hop"}]}, "gait"),
        "mean": ({**good, "primitives": [{**good["primitives"][0], "mean": [1, 2]}]}, "mean"),
        "duration": ({**good, "primitives": [{**good["primitives"][0], "duration_s": -1}]}, "duration_s"),
        "missing": ({**good, "primitives": [{"name": "x", "gait": "roll"}]}, "mean"),
    }
    for label, (data, field) in cases.items():
        path = tmp_path / f"{label}.json"
        path.write_text(json.dumps(data))
        with pytest.raises(InputError) as err:
            load_library(path)
        assert str(path) in str(err.value) and field in str(err.value), label


def test_platform_mismatch_and_unknown_platform(tmp_path, reference_dir, library):
    path = tmp_path / "lib.json"
    save_library(library, path)
    with pytest.raises(InputError, match="platform"):
        load_library(path, "original_platform")
    with pytest.raises(InputError, match="no_such_build"):
        load_library(reference_dir / "primitive_tables.json", "no_such_build")


def test_subset_by_paper_index_and_name(library):
    sub = library.subset([0, 9, 10])
    assert sub.names == ["roll_100_100", "cw", "ccw"]
    assert library.subset(["ccw"]).names == ["ccw"]
    with pytest.raises(InputError, match="nope"):
        library.subset(["nope"])
    assert math.isfinite(sub.durations().sum())
