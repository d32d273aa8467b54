"""`tensegrity-sim` command line: every option has help, bad input exits 2 with a plain message."""
import json
import math
import subprocess
import sys

import pytest
from tensegrity_sim.cli import build_parser, main

COMMANDS = ("primitives", "validate", "sysid", "import-runs", "synth-runs", "rollout", "bench")


def test_every_subcommand_and_option_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(COMMANDS) <= set(sub.choices)
    for name in COMMANDS:
        for action in sub.choices[name]._actions:
            if action.dest != "help":
                assert action.help, f"{name} {action.dest} has no --help text"


def test_bad_input_exits_2_with_the_field_named(tmp_path, capsys):
    assert main(["rollout", "roll_999_1"]) == 2
    assert "unknown primitive 'roll_999_1'" in capsys.readouterr().err
    bad = tmp_path / "runs.json"
    bad.write_text(json.dumps({"version": 9, "kind": "tensegrity-recorded-runs", "runs": []}))
    assert main(["sysid", str(bad), "--report", str(tmp_path / "r")]) == 2
    assert "field 'version' is 9" in capsys.readouterr().err
    assert main(["primitives", "--out", str(tmp_path / "x.json"), "--param", "grip=3"]) == 2
    assert "unknown parameter 'grip'" in capsys.readouterr().err


@pytest.mark.slow
def test_validate_prints_the_comparison_for_the_committed_library():
    r = subprocess.run([sys.executable, "-m", "tensegrity_sim.cli", "validate",
                        "sim/libraries/open_source_platform_sim.json", "--json"],
                       capture_output=True, text=True, timeout=120, cwd=str(__import__("pathlib").Path(__file__)
                                                                              .resolve().parents[3]))
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert len(rows) == 11
    assert {"translation_error", "heading_error_deg", "turn_error", "passed", "within_noise"} <= set(rows[0])


@pytest.mark.parametrize("name", ["open_source_platform_sim", "open_source_platform_sim_authors_gait",
                                  "open_source_platform_sim_landing", "open_source_platform_sim_landing_turns"])
def test_the_committed_validation_reports_are_what_the_strict_checker_prints(capsys, name):
    # regenerate with: tensegrity-sim validate sim/libraries/NAME.json > sim/libraries/NAME.validation.txt
    libraries = __import__("pathlib").Path(__file__).resolve().parents[3] / "sim" / "libraries"
    assert main(["validate", str(libraries / f"{name}.json")]) == 0
    assert capsys.readouterr().out == (libraries / f"{name}.validation.txt").read_text()


def test_bench_json_prints_one_object_per_batch_dtype_and_thread_count(capsys):
    assert main(["bench", "--json", "--batches", "1,4", "--dtypes", "float64,float32", "--thread-counts", "1",
                 "--steps", "20", "--repeats", "1"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    # the fused step has a row of its own where it applies (float64 here)
    assert [(r["batch"], r["dtype"], r["threads"], r["path"]) for r in rows] == [
        (1, "float64", 1, "fused"), (1, "float64", 1, "batched"), (4, "float64", 1, "fused"),
        (4, "float64", 1, "batched"), (1, "float32", 1, "batched"), (4, "float32", 1, "batched")]
    for r in rows:
        assert r["dt_s"] == 0.0025
        assert r["steps_per_s_wall"] > 0 and r["steps_per_s_cpu"] > 0
        assert r["robot_steps_per_s_wall"] == pytest.approx(r["batch"] * r["steps_per_s_wall"])


def test_bench_json_rows_carry_the_contract_fields_for_every_thread_count(capsys):
    # the contract: one JSON object per line with at least batch, dtype, threads, dt_s,
    # steps_per_s_wall and steps_per_s_cpu, for each batch size, dtype and thread count asked for
    assert main(["bench", "--json", "--batches", "2", "--dtypes", "float64", "--thread-counts", "1,2",
                 "--steps", "10", "--repeats", "1", "--dt", "0.005"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert sorted({r["threads"] for r in rows}) == [1, 2]
    for r in rows:
        assert isinstance(r["batch"], int) and r["batch"] == 2 and r["dtype"] == "float64"
        assert r["dt_s"] == 0.005
        for key in ("steps_per_s_wall", "steps_per_s_cpu"):
            assert isinstance(r[key], float) and math.isfinite(r[key]) and r[key] > 0


def test_rollout_json_prints_one_line_with_the_se2_change(capsys):
    assert main(["rollout", "ccw", "--json", "--dt", "0.01"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1
    row = json.loads(lines[0])
    assert {"dx_m", "dy_m", "dtheta_rad"} <= set(row) and row["dt_s"] == 0.01
    assert row["dtheta_rad"] > 0.05  # ccw turns counter-clockwise
