"""Every numeric field of a robot file, walked (generated from the file, not listed by hand), against the
reader and every sub-command: a NaN, an inf or a non-physical value is refused naming the field, exit 2.

test_bad_values.py holds the hand-picked cases with their messages; this walks all of them, so a field
added to the robot file later is covered without anyone remembering to list it."""
import copy
import json
import re
from pathlib import Path

import pytest
from tensegrity_base.errors import InputError
from tensegrity_sim.cli import COMMANDS, main
from tensegrity_sim.robot import load_robot, robot_path

from .test_bad_values import _dataset

REPO = Path(__file__).resolve().parents[3]
NAN, INF = float("nan"), float("inf")
#: Field names (last key) that hold a physical amount that cannot be negative (issue 17: mass,
#: stiffness, damping, rest length, friction), matched as words of the name.
NON_NEGATIVE = re.compile(r"(^|_)(mass|stiffness|damping|rest_length|friction)(_|$)")


def _doc() -> dict:
    return json.loads(robot_path("open_source_platform").read_text())


def numeric_fields(obj, path: str = ""):
    """(dotted path with [i] indices, value) of every number in a JSON document, booleans excepted."""
    if isinstance(obj, bool):
        return
    if isinstance(obj, int | float):
        yield path, obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from numeric_fields(v, f"{path}.{k}" if path else k)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from numeric_fields(v, f"{path}[{i}]")


def _set(doc: dict, path: str, value) -> dict:
    out = copy.deepcopy(doc)
    keys = [int(p[1:-1]) if p.startswith("[") else p for p in re.findall(r"[^.\[\]]+|\[\d+\]", path)]
    obj = out
    for k in keys[:-1]:
        obj = obj[k]
    obj[keys[-1]] = value
    return out


FIELDS = [path for path, _ in numeric_fields(_doc())]


def _last_name(path: str) -> str:
    return re.sub(r"\[\d+\]", "", path).split(".")[-1]


def _refused(tmp_path, doc: dict, field: str) -> None:
    path = tmp_path / "robot.json"
    path.write_text(json.dumps(doc))  # json writes NaN / Infinity, which Python's reader accepts
    with pytest.raises(InputError) as err:
        load_robot(path)
    assert "robot.json" in str(err.value) and f"'{field}'" in str(err.value), str(err.value)


def test_the_walk_finds_the_robot_files_numbers():
    assert len(FIELDS) > 150                         # 218 in open_source_platform v2
    for field in ("contact.friction", "tendons.rest_length_m[8]", "rod.mass_parts[0].mass_kg",
                  "start_endcaps_m[5][2]", "pid.kp_per_mm"):
        assert field in FIELDS


def test_a_nan_or_an_inf_in_any_numeric_field_is_refused_naming_it(tmp_path):
    doc = _doc()
    for field in FIELDS:
        for bad in (NAN, INF, -INF):
            _refused(tmp_path, _set(doc, field, bad), field)


def test_a_negative_mass_stiffness_damping_rest_length_or_friction_is_refused_naming_it(tmp_path):
    doc = _doc()
    physical = [(f, v) for f, v in numeric_fields(doc) if NON_NEGATIVE.search(_last_name(f))]
    assert {_last_name(f) for f, _ in physical} >= {"mass_kg", "stiffness_N_per_m", "damping_N_s_per_m",
                                                    "rest_length_m", "friction"}
    for field, value in physical:
        _refused(tmp_path, _set(doc, field, -abs(value) - 0.1), field)


def test_a_restitution_outside_its_range_is_refused_naming_it(tmp_path):
    doc = _doc()
    fields = [f for f, _ in numeric_fields(doc) if _last_name(f) == "restitution"]
    assert fields
    for field in fields:
        for bad in (1.01, -1.01, 3.0):
            _refused(tmp_path, _set(doc, field, bad), field)


def _argv(command: str, robot: str, tmp_path) -> list[str]:
    """A command line of `command` that is valid but for the robot file."""
    out = str(tmp_path / "out.json")
    course = REPO / "sim" / "tensegrity_sim" / "twin" / "courses" / "ci_flat.yaml"
    return {
        "rollout": ["rollout", "roll_100_100", "--robot", robot, "--json"],
        "primitives": ["primitives", "--out", out, "--robot", robot],
        "sysid": ["sysid", str(_dataset(tmp_path)), "--report", str(tmp_path / "rep"), "--robot", robot],
        "synth-runs": ["synth-runs", "--out", out, "--robot", robot],
        "import-runs": ["import-runs", str(tmp_path / "authors.json"), "--out", out, "--robot", robot],
        "bench": ["bench", "--json", "--robot", robot],
        "twin": ["twin", "--course", str(course), "--log", str(tmp_path / "log"), "--robot-file", robot],
    }[command]


#: Every sub-command the tool registers but validate, which reads a library (walked below); a new
#: sub-command without a line in _argv fails here until it gets one.
ROBOT_COMMANDS = [c for c in COMMANDS if c != "validate"]


@pytest.mark.slow
@pytest.mark.parametrize("command", ROBOT_COMMANDS)
def test_every_subcommand_exits_2_naming_each_bad_field_of_a_robot_file(tmp_path, capsys, command):
    doc = _doc()
    robot = tmp_path / "bad_robot.json"
    for field in FIELDS:
        robot.write_text(json.dumps(_set(doc, field, NAN)))
        assert main(_argv(command, str(robot), tmp_path)) == 2, field
        err = capsys.readouterr().err
        assert "bad_robot.json" in err and f"'{field}'" in err, (field, err)


def test_validate_exits_2_naming_each_bad_number_of_a_library(tmp_path, capsys):
    lib_path = REPO / "sim" / "libraries" / "open_source_platform_sim_landing.json"
    lib = json.loads(lib_path.read_text())
    fields = [f for f, _ in numeric_fields(lib) if f.startswith("primitives[")]
    assert len(fields) > 100
    bad = tmp_path / "bad_library.json"
    for field in fields:
        bad.write_text(json.dumps(_set(lib, field, NAN)))
        assert main(["validate", str(bad)]) == 2, field
        err = capsys.readouterr().err
        where = field.split("[")[0] + "[" + field.split("[")[1].split("]")[0] + "]"   # primitives[i]
        assert "bad_library.json" in err and where in err, (field, err)
