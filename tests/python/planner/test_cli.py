"""`tensegrity-base plan` and `tensegrity-base bench-plan` from the command line's point of view."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from tensegrity_base.cli import build_parser, main
from tensegrity_base.planner.random_courses import rect_set, square_set

DEFAULT = Path(__file__).resolve().parents[3] / "base_station" / "tensegrity_base" / "data" / "default_course.yaml"


def test_plan_json_on_the_default_course(capsys, tmp_path, reference_dir):
    png = tmp_path / "plan.png"
    rc = main(["plan", str(DEFAULT), "--library", str(reference_dir / "primitive_tables.json"),
               "--platform", "open_source_platform", "--json", "--plot", str(png)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("success", "primitives", "poses", "states_expanded", "time_s", "reason"):
        assert key in out
    assert out["success"] and len(out["poses"]) == len(out["primitives"]) + 1
    assert png.stat().st_size > 5000


def test_plan_failure_and_bad_input_exit_codes(capsys, tmp_path):
    blocked = tmp_path / "blocked.json"
    blocked.write_text(json.dumps({
        "version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 1.6},
        "obstacles": [{"type": "box", "center": [2, 0.8], "size": [0.2, 1.6], "yaw": 0}],
        "start": [0.3, 0.8, 0], "goal": {"position": [3.7, 0.8], "tolerance": 0.1}}))
    assert main(["plan", str(blocked)]) == 1
    assert "goal_unreachable" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 1.6},
                               "start": [0.3, 0.8, 0], "goal": {"position": [3.7, 0.8]}}))
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "goal.tolerance" in err
    assert main(["plan", str(DEFAULT), "--primitives", "0,99"]) == 2
    assert "--primitives" in capsys.readouterr().err


def test_every_option_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name in ("plan", "bench-plan"):
        for action in sub.choices[name]._actions:
            assert action.help, f"{name} {action.option_strings or action.dest} has no --help text"


def test_bench_plan_smoke_counts_every_course(tmp_path):
    rect, _ = rect_set(2, 3, seed=5)
    square, _ = square_set(4.0, 2, seed=6)
    course_set = tmp_path / "set.json"
    course_set.write_text(json.dumps({"rect": [c.to_dict() for c in rect], "square": [c.to_dict() for c in square]}))
    out = tmp_path / "out.json"
    assert main(["bench-plan", str(course_set), "--out", str(out), "--quiet", "--primitives", "0,1,4,5,8,9,10"]) == 0
    doc = json.loads(out.read_text())
    assert doc["primitives"] == ["roll_100_100", "roll_100_120", "roll_120_120", "roll_120_140", "roll_140_140",
                                 "cw", "ccw"]
    for name, n in (("rect", 3), ("square", 2)):
        s = doc["sets"][name]
        assert s["courses"] == n and len(s["rows"]) == n
        for key in ("success_rate", "mean_primitives", "mean_states_expanded", "median_time_s", "p95_time_s",
                    "max_time_s"):
            assert key in s
        assert s["success_rate"] == pytest.approx(sum(r["success"] for r in s["rows"]) / n)
        assert s["max_time_s"] >= s["p95_time_s"] >= s["median_time_s"] > 0
    assert main(["bench-plan", str(course_set), "--out", str(out), "--sets", "nope"]) == 2
