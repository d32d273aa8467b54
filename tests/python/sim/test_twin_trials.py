"""sim/bench/twin_trials.py's table: counts per mode and the 95 % Wilson interval (no twin runs here)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[3] / "sim" / "bench" / "twin_trials.py"


def load():
    spec = importlib.util.spec_from_file_location("twin_trials", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_table_counts_each_mode_with_its_wilson_interval():
    m = load()
    trials = [{"mode": "closed", "seed": s, "success": s < 8, "primitives": 3, "real_time_factor": 1.0, "wall_s": 10.0}
              for s in range(10)]
    trials += [{"mode": "open", "seed": s, "success": s < 1, "primitives": 5, "real_time_factor": None, "wall_s": 20.0}
               for s in range(10)]
    rows = {r["mode"]: r for r in m.table(trials)}
    assert rows["closed"]["successes"] == 8 and rows["closed"]["trials"] == 10
    # Wilson 95 % for 8 / 10: 0.490 - 0.943 (textbook value)
    assert rows["closed"]["wilson95"] == pytest.approx([0.490, 0.943], abs=0.001)
    assert rows["open"]["wilson95"] == pytest.approx([0.018, 0.404], abs=0.001)
    assert rows["open"]["median_real_time_factor"] is None and rows["open"]["wall_s"] == 200.0


def test_seed_lists():
    m = load()
    assert m.seeds_of("0-3") == [0, 1, 2, 3]
    assert m.seeds_of("1,5,9") == [1, 5, 9]


def test_primitive_errors_split_the_first_primitive_from_later_ones(tmp_path):
    import json

    m = load()
    run = tmp_path / "closed_seed0"
    run.mkdir()
    recs = [{"kind": "start"},
            {"kind": "primitive", "name": "roll_140_140", "completed": True, "truth_error": [0.003, 0.004, 0.01]},
            {"kind": "primitive", "name": "roll_140_140", "completed": False},
            {"kind": "primitive", "name": "roll_140_140", "completed": True, "truth_error": [0.06, 0.08, -0.2]}]
    (run / "log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    rows = {r["when"]: r for r in m.primitive_errors([run, tmp_path / "missing"])}
    assert rows["first"]["n"] == 1 and rows["first"]["mean_position_error_m"] == pytest.approx(0.005)
    assert rows["later"]["mean_position_error_m"] == pytest.approx(0.1)
    assert rows["later"]["mean_abs_heading_error_deg"] == pytest.approx(11.46, abs=0.01)
