"""Numbers the firmware embeds, checked against shared/reference (Unity tests under `pio test` run
from another directory, so they use committed tables instead of reading the JSON)."""
from __future__ import annotations

import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
REF = (REPO / "base_station" / "tensegrity_base" / "data" / "reference").resolve()


def _floats(block: str, name: str) -> list[float]:
    m = re.search(rf"{name}\[9\]\s*=\s*\{{([^}}]*)\}}", block)
    assert m, f"{name} not found"
    return [float(x.strip().rstrip("f")) for x in m.group(1).split(",") if x.strip()]


def test_reference_calibration_table_matches_json():
    text = (REPO / "firmware" / "hal" / "posix" / "reference_calibration.h").read_text()
    block = text.split("TG_REFCAL_BEGIN")[1].split("TG_REFCAL_END")[0]
    cal = json.loads((REF / "strain_calibration_open_source_platform.json").read_text())
    for name, key in (("kRefCalM", "m"), ("kRefCalB", "b")):
        got = _floats(block, name)
        assert len(got) == 9
        for i, (g, want) in enumerate(zip(got, cal[key], strict=True)):
            assert abs(g - want) <= 1e-6 * max(1.0, abs(want)), f"{name}[{i}] = {g}, JSON {key}[{i}] = {want}"


def test_wiring_table_matches_robot_json():
    robot = json.loads((REF / "robot_3bar.json").read_text())
    text = (REPO / "firmware" / "core" / "wiring.cpp").read_text()
    block = text.split("TG_WIRING_TABLE_BEGIN")[1].split("TG_WIRING_TABLE_END")[0]
    rows = re.findall(r"\{\{(\d+), (\d+)\}, \{(\d+), (\d+), (\d+)\}, \{(\d+), (\d+)\}\},\s*// strut (\d)", block)
    assert [r[7] for r in rows] == ["0", "1", "2"]
    for r in rows:
        s = r[7]
        motors = [int(r[0]), int(r[1])]
        sensors = [int(r[2]), int(r[3]), int(r[4])]
        motor_sensor = [int(r[5]), int(r[6])]
        assert motors == robot["motors"]["strut_of_motor"][s], f"strut {s} motors"
        assert sensors == robot["motors"]["sensors_read_by_strut"][s], f"strut {s} sensors"
        # motor_sensor[m] is the electrode that reads motor m's tendon
        assert [sensors[e] for e in motor_sensor] == motors, f"strut {s} motor_sensor"


def test_plant_speed_matches_the_motor_facts():
    """The built-in plant's defaults: 220 rpm at a 3.5 mm winch radius (robot_3bar.json motors)."""
    robot = json.loads((REF / "robot_3bar.json").read_text())
    text = (REPO / "firmware" / "hal" / "posix" / "plant_model.h").read_text()
    radius = float(re.search(r"winch_radius_m = ([\d.]+)f", text).group(1))
    rpm = float(re.search(r"no_load_rpm = ([\d.]+)f", text).group(1))
    assert radius == robot["motors"]["winch_radius_m"]
    assert rpm == robot["motors"]["no_load_speed_rpm_at_output"]
