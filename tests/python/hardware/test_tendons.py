"""The tendon guide's routing table agrees with the tendon topology in robot_3bar.json."""
from __future__ import annotations

import copy
import re
import subprocess
import sys
from pathlib import Path

import pytest

TENDONS = Path(__file__).resolve().parents[3] / "hardware" / "tendons"


def _guide_rows() -> dict[int, list[str]]:
    rows = {}
    for line in (TENDONS / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0].isdigit():
            rows[int(cells[0])] = cells
    return rows


def test_guide_lists_all_nine_tendons_with_their_caps(robot):
    rows = _guide_rows()
    assert sorted(rows) == list(range(len(robot["tendons"]["pairs"])))
    for i, (a, b) in enumerate(robot["tendons"]["pairs"]):
        assert [int(x) for x in re.findall(r"\b(\d) \(", rows[i][1])] == [a, b]
        assert rows[i][2] == ("actuated" if i in robot["tendons"]["actuated"] else "passive")


def test_guide_says_which_strut_winds_and_senses_each_tendon(robot):
    rows = _guide_rows()
    for strut, tendons in robot["motors"]["strut_of_motor"].items():
        if strut.isdigit():
            for motor, t in enumerate(tendons):
                assert rows[t][5].startswith(f"strut {strut}, motor {motor} (TB6612 {'AB'[motor]})"), rows[t]
                cap = int(rows[t][6].split()[1])
                assert robot["end_caps"]["rod_of_cap"][cap] == int(strut), "winch cap must be on the winding strut"
                assert cap in robot["tendons"]["pairs"][t]
    for strut, tendons in robot["motors"]["sensors_read_by_strut"].items():
        if strut.isdigit():
            for electrode, t in enumerate(tendons):
                assert rows[t][7] == f"strut {strut}, electrode {electrode}"
    for t in robot["tendons"]["passive"]:
        assert rows[t][5].startswith("-")


def test_check_mode_passes_now_and_catches_a_stale_table(tmp_path):
    ok = subprocess.run([sys.executable, str(TENDONS / "tendon_table.py"), "--check"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    stale = tmp_path / "README.md"
    stale.write_text((TENDONS / "README.md").read_text().replace("strut 2, electrode 1", "strut 0, electrode 1", 1))
    r = subprocess.run([sys.executable, str(TENDONS / "tendon_table.py"), "--check", "--guide", str(stale)],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "stale" in r.stderr


def test_an_inconsistent_robot_file_is_refused(load_script, robot):
    tt = load_script("tendons/tendon_table.py")
    bad = copy.deepcopy(robot)
    bad["motors"]["strut_of_motor"]["0"] = [0, 4]  # tendon 0 joins caps 3, 5: not on strut 0
    bad["motors"]["strut_of_motor"]["2"] = [2, 5]
    with pytest.raises(ValueError, match="tendon 0"):
        tt.tendon_rows(bad)
