"""hardware/strain_sensors: the fabrication notes quote the capacitance band that
expected_range.py computes from the reference calibration, and the script fails plainly on a bad
reference folder."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[3] / "hardware" / "strain_sensors"
SCRIPT = HERE / "expected_range.py"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


def test_readme_quotes_the_computed_band():
    r = run("--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["tendons"]) == 9
    lo, hi = out["band_pf"]
    assert 10.0 < lo < hi < 40.0
    text = (HERE / "README.md").read_text()
    assert f"**{lo:.1f}-{hi:.1f} pF**" in text, "update the band quoted in hardware/strain_sensors/README.md"
    s_lo, s_hi = out["pf_per_mm"]
    assert f"{s_lo:.3f}-{s_hi:.3f} pF per mm" in text
    for r_ in out["tendons"]:  # counts fall where the MPR121 resolves them (not near a rail)
        assert 100 < r_["counts"][0] < r_["counts"][1] < 1000


def test_bad_reference_folder_is_exit_2(tmp_path):
    r = run("--reference", str(tmp_path))
    assert r.returncode == 2 and "robot_3bar.json" in r.stderr
