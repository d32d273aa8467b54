"""The portable core holds only what runs on the strut (issue 19, bug 10): the SIL plant model
lives in the POSIX HAL, and the MPR121 charge settings that the counts -> pF conversion needs come
from the strain-sensor interface (StrainSensor::charge()), not from constants the core copies."""
from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
CORE = REPO / "firmware" / "core"


def test_no_sil_model_in_the_core_or_the_board_image():
    assert not list(CORE.glob("plant_model.*")), "firmware/core holds the SIL plant model"
    listed = (CORE / "arm_sources.txt").read_text()
    assert "plant" not in listed, "the Cortex-M0+ build still compiles the plant model"
    for p in CORE.glob("*.[ch]*"):
        assert '#include "plant_model.h"' not in p.read_text(), f"{p.name} includes the SIL plant model"


def test_charge_settings_come_through_the_strain_interface():
    hal = (CORE / "hal_strain.h").read_text()
    assert re.search(r"Charge\s+charge\(\)\s*const", hal), "StrainSensor has no charge() interface"
    strut = (CORE / "strut.cpp").read_text()
    assert "strain->charge()" in strut, "Strut does not read the charge settings from the strain sensor"
    assert not re.search(r"kChargeUa\s*=", strut), "strut.cpp keeps its own copy of the charge current"
    for backend in ("arduino", "posix"):
        text = (REPO / "firmware" / "hal" / backend / "strain_sensor.h").read_text()
        assert "hook_charge" in text, f"hal/{backend} strain sensor does not report its charge settings"
