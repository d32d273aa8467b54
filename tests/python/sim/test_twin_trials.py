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
