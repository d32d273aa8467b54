"""The firmware's pin constants (firmware/hal/arduino/pins.h) against hardware/pin_map.json."""
from __future__ import annotations

import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
PIN_RE = re.compile(r"constexpr\s+uint8_t\s+kPin(\w+)\s*=\s*(\d+)\s*;")


def firmware_pins() -> dict[str, int]:
    text = (REPO / "firmware" / "hal" / "arduino" / "pins.h").read_text()
    return {m.group(1): int(m.group(2)) for m in PIN_RE.finditer(text)}


def pin_map() -> dict:
    doc = json.loads((REPO / "hardware" / "pin_map.json").read_text())
    assert doc.get("version") == 1, "hardware/pin_map.json: unknown version"
    return doc


def test_every_firmware_pin_matches_the_pin_map():
    pins = firmware_pins()
    assert len(pins) >= 10
    by_signal = {p["signal"]: p for p in pin_map()["pins"]}
    for signal, number in pins.items():
        assert signal in by_signal, f"pins.h kPin{signal}: no such signal in hardware/pin_map.json"
        assert by_signal[signal]["arduino_pin"] == number, (
            f"pins.h kPin{signal} = {number}, hardware/pin_map.json says {by_signal[signal]['arduino_pin']}")


def test_every_required_signal_has_a_firmware_pin():
    pins = firmware_pins()
    missing = [p["signal"] for p in pin_map()["pins"] if p["required"] and p["signal"] not in pins]
    assert not missing, f"required signals without a constant in pins.h: {missing}"


def test_pwm_channels_match_the_tcc_outputs():
    text = (REPO / "firmware" / "hal" / "arduino" / "pins.h").read_text()
    by_signal = {p["signal"]: p for p in pin_map()["pins"]}
    for sig, const in (("TB6612_PWMA", "kTccChannelPWMA"), ("TB6612_PWMB", "kTccChannelPWMB")):
        wo = int(re.search(r"TCC0/WO\[(\d+)\]", by_signal[sig]["function"]).group(1))
        ch = int(re.search(rf"{const}\s*=\s*(\d+)", text).group(1))
        assert ch == wo % 4, f"{const} = {ch}, but {sig} is TCC0/WO[{wo}] (CC{wo % 4})"


def test_pin_map_wiring_agrees_with_the_firmware_table():
    doc = pin_map()
    text = (REPO / "firmware" / "core" / "wiring.cpp").read_text()
    rows = re.findall(r"\{\{(\d+), (\d+)\}, \{(\d+), (\d+), (\d+)\}, \{(\d+), (\d+)\}\},\s*// strut (\d)", text)
    assert len(rows) == 3
    for r in rows:
        s = r[7]
        assert [int(r[0]), int(r[1])] == doc["motor_of_strut"][s]
        assert [int(r[2]), int(r[3]), int(r[4])] == doc["mpr121_electrodes_of_strut"][s]
