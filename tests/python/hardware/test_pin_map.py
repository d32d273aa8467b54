"""hardware/pin_map.json: the single pin source the firmware is checked against.

The Nano 33 IoT facts below come from the Arduino SAMD core, variants/nano_33_iot/variant.cpp
(g_APinDescription): header pin -> (Arduino pin number, SAMD21 port pin, external-interrupt line or
None where the core declares EXTERNAL_INT_NONE, TCC/TC channel used by analogWrite or None).
"""
from __future__ import annotations

import pytest

NANO33IOT = {
    "D2": (2, "PB10", 10, "TC5"), "D3": (3, "PB11", 11, "TC5"), "D4": (4, "PA07", None, "TCC1"),
    "D5": (5, "PA05", None, "TCC0"), "D6": (6, "PA04", None, "TCC0"), "D7": (7, "PA06", None, None),
    "D8": (8, "PA18", None, None), "D9": (9, "PA20", 4, "TCC0"), "D10": (10, "PA21", 5, "TCC0"),
    "D11": (11, "PA16", 0, "TCC2"), "D12": (12, "PA19", None, "TC3"), "D13": (13, "PA17", 1, None),
    "A0": (14, "PA02", None, None), "A1": (15, "PB02", 2, None), "A2": (16, "PA11", None, "TCC0"),
    "A3": (17, "PA10", None, "TCC0"), "A4": (18, "PB08", None, None), "A5": (19, "PB09", 9, "TC4"),
    "A6": (20, "PA09", None, None), "A7": (21, "PB03", 3, None),
}
CONTRACT = {  # signal -> header pin, from the pin-map contract shared with the firmware
    "TB6612_PWMA": "D5", "TB6612_AIN1": "D7", "TB6612_AIN2": "D8", "TB6612_PWMB": "D6",
    "TB6612_BIN1": "D9", "TB6612_BIN2": "D10", "TB6612_STBY": "D4", "I2C_SDA": "A4", "I2C_SCL": "A5",
    "MPR121_IRQ": "D2", "STATUS_LED": "D13", "VBAT_SENSE": "A7",
}
OPTIONAL: set[str] = set()  # the motor encoders were dropped (pin_map.json notes); VBAT_SENSE is required
INTERRUPT_SIGNALS = {"MPR121_IRQ"}


def test_header_and_fields(pin_map):
    assert pin_map["version"] == 1
    assert pin_map["board"].startswith("Arduino Nano 33 IoT")
    for p in pin_map["pins"]:
        assert set(p) >= {"signal", "pin", "arduino_pin", "samd21", "direction", "function", "required"}, p
        assert p["direction"] in {"input", "output", "bidirectional", "analog_input"}, p


def test_every_contract_signal_is_on_its_pin_and_required(pin_map):
    by_signal = {p["signal"]: p for p in pin_map["pins"]}
    for signal, pin in CONTRACT.items():
        assert by_signal[signal]["pin"] == pin, signal
        assert by_signal[signal]["required"] is True, signal
    for signal in OPTIONAL:
        assert by_signal[signal]["required"] is False, signal


def test_pins_are_unique_and_match_the_board_variant(pin_map):
    pins = [p["pin"] for p in pin_map["pins"]]
    signals = [p["signal"] for p in pin_map["pins"]]
    assert len(set(pins)) == len(pins), "two signals share a header pin"
    assert len(set(signals)) == len(signals)
    for p in pin_map["pins"]:
        number, port, _, _ = NANO33IOT[p["pin"]]
        assert p["arduino_pin"] == number, p["signal"]
        assert p["samd21"] == port, p["signal"]


def test_both_pwm_outputs_share_one_timer_so_they_run_at_the_same_20khz(pin_map):
    by_signal = {p["signal"]: p for p in pin_map["pins"]}
    timers = {NANO33IOT[by_signal[s]["pin"]][3] for s in ("TB6612_PWMA", "TB6612_PWMB")}
    assert timers == {"TCC0"}


def test_interrupt_inputs_have_distinct_external_interrupt_lines(pin_map):
    by_signal = {p["signal"]: p for p in pin_map["pins"]}
    lines = [NANO33IOT[by_signal[s]["pin"]][2] for s in INTERRUPT_SIGNALS]
    assert None not in lines, "an interrupt input sits on a pin the core gives no EXTINT line"
    assert len(set(lines)) == len(lines), "two interrupt inputs share an EXTINT line"


@pytest.mark.parametrize("strut", ["0", "1", "2"])
def test_motor_and_electrode_order_follows_the_robot_file(pin_map, robot, strut):
    assert pin_map["motor_of_strut"][strut] == robot["motors"]["strut_of_motor"][strut]
    assert pin_map["mpr121_electrodes_of_strut"][strut] == robot["motors"]["sensors_read_by_strut"][strut]


def test_i2c_function_names_the_mpr121_address_from_the_robot_file(pin_map, robot):
    sda = next(p for p in pin_map["pins"] if p["signal"] == "I2C_SDA")
    assert robot["strain_sensors"]["mpr121"]["i2c_address"] in sda["function"]
