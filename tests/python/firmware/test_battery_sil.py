"""Low battery end to end in SIL (issue 19): one strut-sil process whose pack (--battery) falls
from 7.8 V to 6.2 V (8 s after start) while armed and holding: its TELEMETRY carries the pack voltage (battery_dv,
0.1 V), it brakes, sends FAULT BATTERY_LOW, sits in FAULT, and refuses ARM while the pack is low."""
from __future__ import annotations

import os
import time

import pytest

FAULT_STATE = 5  # messages.json strut_states
BATTERY_LOW_BIT = 13


@pytest.fixture
def one_strut(sil_base, strut_sil, tmp_path):
    key = os.urandom(32)
    key_file = tmp_path / "robot.key"
    key_file.write_text(key.hex() + "\n")
    base = sil_base.SilBase(key, struts=(1,))
    procs = sil_base.launch_struts(strut_sil, key_file, base.port, tmp_path, n=1,
                                   extra=["--battery", "7.8,6.2@8"])
    try:
        yield base, sil_base
    finally:
        sil_base.stop_struts(procs)
        base.close()


def test_low_pack_brakes_faults_and_refuses_arm(one_strut):
    base, sil = one_strut
    t0 = time.monotonic()
    base.wait_for(lambda: base.of("HELLO", 1), 10.0, "HELLO from strut 0")
    assert base.command(1, "CONFIG", {"op": 0, "entries": sil.calibration_entries(0)}).result == "ACK"
    assert base.command(1, "ARM", {}).result == "ACK"
    base.wait_for(lambda: (base.latest_telemetry(1) or {}).get("battery_dv", 0) >= 77, 3.0, "telemetry at 7.8 V")
    assert time.monotonic() - t0 < 7.0, "armed too late for the 8 s profile step (a very loaded machine)"
    # hold the current lengths (a SET_TARGETS of "leave unchanged" servoes both tendons)
    assert base.command(1, "SET_TARGETS", {"targets_dmm": [0xFFFF] * 6}).result == "ACK"
    fault = base.wait_for(lambda: [e for e in base.of("FAULT", 1) if e.msg["cause"] == BATTERY_LOW_BIT], 12.0,
                          "FAULT BATTERY_LOW")[0]
    assert 58 <= fault.msg["value"] // 10 <= 66, fault.msg  # value: pack voltage, 0.01 V
    base.pump(0.3)
    tel = base.latest_telemetry(1)
    assert tel["state"] == FAULT_STATE
    assert tel["fault_flags"] & (1 << BATTERY_LOW_BIT)
    assert 60 <= tel["battery_dv"] <= 64
    assert tel["motor_cmd"] == [0, 0]
    refused = base.command(1, "ARM", {})
    assert refused.result == "NACK" and refused.nack.message["detail"] == 1 << BATTERY_LOW_BIT
