"""Course files: loading, exact geometry, and one specific error per kind of malformed input."""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from tensegrity_base.course import Box, Circle, load_course, load_course_set, save_course
from tensegrity_base.errors import InputError

DEFAULT = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "default_course.yaml"
GOOD = {
    "version": 1,
    "boundary": {"xmin": 0.0, "xmax": 4.0, "ymin": 0.0, "ymax": 1.6},
    "obstacles": [{"type": "box", "center": [1.2, 0.8], "size": [0.4, 0.27], "yaw": 0.0},
                  {"type": "circle", "center": [2.5, 0.4], "radius": 0.15}],
    "start": [0.3, 0.8, 0.0],
    "goal": {"position": [3.7, 0.8], "tolerance": 0.33},
}


def test_default_course_is_the_papers_workspace_with_four_boxes():
    course = load_course(DEFAULT)
    assert course.boundary.size == (4.0, 1.6)
    assert len(course.obstacles) == 4
    assert all(isinstance(o, Box) and o.size == (0.4, 0.27) for o in course.obstacles)


def test_json_and_yaml_round_trip(tmp_path):
    for suffix in (".json", ".yaml"):
        path = tmp_path / f"c{suffix}"
        path.write_text(json.dumps(GOOD) if suffix == ".json" else yaml.safe_dump(GOOD))
        course = load_course(path)
        assert isinstance(course.obstacles[1], Circle)
        save_course(course, tmp_path / f"again{suffix}")
        assert load_course(tmp_path / f"again{suffix}") == course


def _mutate(path_keys, value):
    data = copy.deepcopy(GOOD)
    target = data
    for k in path_keys[:-1]:
        target = target[k]
    if value is KeyError:
        del target[path_keys[-1]]
    else:
        target[path_keys[-1]] = value
    return data


MALFORMED = [
    ("missing goal", _mutate(["goal"], KeyError), "goal: missing field"),
    ("missing boundary key", _mutate(["boundary", "ymax"], KeyError), "boundary.ymax: missing field"),
    ("missing tolerance", _mutate(["goal", "tolerance"], KeyError), "goal.tolerance: missing field"),
    ("negative box size", _mutate(["obstacles", 0, "size"], [0.4, -0.27]), "obstacles[0].size: sizes must be positive"),
    ("zero radius", _mutate(["obstacles", 1, "radius"], 0.0), "obstacles[1].radius: radius must be positive"),
    ("start outside", _mutate(["start"], [-0.5, 0.8, 0.0]), "start: (-0.5, 0.8) is outside the boundary"),
    ("goal outside", _mutate(["goal", "position"], [4.5, 0.8]), "goal.position: (4.5, 0.8) is outside"),
    ("start in obstacle", _mutate(["start"], [1.2, 0.8, 0.0]), "start: (1.2, 0.8) is inside obstacles[0]"),
    ("goal in obstacle", _mutate(["goal", "position"], [2.5, 0.45]), "goal.position: (2.5, 0.45) is inside obstacles[1]"),
    ("unknown version", _mutate(["version"], 7), "version: unknown course version 7"),
    ("unknown obstacle", _mutate(["obstacles", 0, "type"], "cone"), "obstacles[0].type: unknown obstacle type 'cone'"),
    ("bad number", _mutate(["start"], [0.3, "a", 0.0]), "start[1]: expected a finite number"),
    ("short start", _mutate(["start"], [0.3, 0.8]), "start: expected a list of 3 numbers"),
    ("empty boundary", _mutate(["boundary", "xmax"], 0.0), "boundary: empty boundary"),
    ("bad tolerance", _mutate(["goal", "tolerance"], -0.1), "goal.tolerance: tolerance must be positive"),
]


@pytest.mark.parametrize("label,data,message", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_each_malformed_course_gives_its_specific_error(tmp_path, label, data, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as err:
        load_course(path)
    assert str(path) in str(err.value)
    assert message in str(err.value)


def test_unparsable_and_missing_files(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("version: [1\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_course(bad)
    with pytest.raises(InputError, match="cannot read"):
        load_course(tmp_path / "nope.json")


def test_course_set_names_set_and_index_in_errors(tmp_path):
    path = tmp_path / "set.json"
    path.write_text(json.dumps({"easy": [GOOD, GOOD], "broken": [GOOD, _mutate(["version"], 3)]}))
    with pytest.raises(InputError, match=r"\[broken\]\[1\]: version"):
        load_course_set(path)
    path.write_text(json.dumps({"easy": [GOOD, GOOD]}))
    assert [len(v) for v in load_course_set(path).values()] == [2]


def test_exact_geometry_distances_and_polygon_contact():
    course = load_course(DEFAULT)
    box = Box((0.0, 0.0), (0.4, 0.2), np.pi / 2)  # rotated: 0.2 wide along x, 0.4 along y
    assert box.distance(np.array([[0.2, 0.0]]))[0] == pytest.approx(0.1)
    assert box.distance(np.array([[0.0, 0.3]]))[0] == pytest.approx(0.1)
    assert course.contains_point(1.0, 0.55) and not course.contains_point(0.3, 0.8)
    assert course.contains_point(-0.1, 0.8)  # outside the boundary
    square = np.array([[0.05, -0.05], [0.05, 0.05], [-0.05, 0.05], [-0.05, -0.05]])
    assert course.polygon_collides(square + [1.0, 0.55])  # on a box
    assert not course.polygon_collides(square + [0.3, 0.8])
    assert course.polygon_collides(square + [0.02, 0.8])  # pokes through the wall
