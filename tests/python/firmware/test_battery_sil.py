"""Low battery end to end in SIL (issue 19): one strut-sil process whose pack (--battery) falls
from 7.8 V to 6.2 V (8 s after start) while armed and holding: its TELEMETRY carries the pack voltage (battery_dv,
0.1 V), it brakes, sends FAULT BATTERY_LOW, sits in FAULT, and refuses ARM while the pack is low.
The base station is the real link (tensegrity_base.link.StrutLink), on the real clock: the profile
step is in the strut's seconds."""
from __future__ import annotations

import os
import time

import pytest
from tensegrity_base.link.keys import next_boot_id
from tensegrity_base.link.link import CommandRejected, StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration
from tensegrity_base.sil.launcher import StrutSilProcesses

BATTERY_LOW_BIT = 13


@pytest.fixture
def one_strut(strut_sil, tmp_path):
    key = os.urandom(32)
    key_file = tmp_path / "robot.key"
    key_file.write_text(key.hex() + "\n")
    faults: list[dict] = []
    link = StrutLink(key, next_boot_id(),
                     on_record=lambda kind, **f: faults.append(f["message"]) if kind == "strut_fault" else None)
    procs = StrutSilProcesses(strut_sil, key_file, link.port, tmp_path, {0: 0}, struts=(0,),
                              extra_args=["--battery", "7.8,6.2@8"])
    procs.start()
    try:
        yield link, faults
    finally:
        link.close()
        procs.stop()


def wait_for(pred, timeout_s: float, what: str):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        got = pred()
        if got:
            return got
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def test_low_pack_brakes_faults_and_refuses_arm(one_strut):
    link, faults = one_strut
    t0 = time.monotonic()
    link.discover(struts=(0,), timeout_s=10.0)
    push_calibration(link, load_calibration(default_calibration_path()), [0])
    link.arm([0])
    h = link.health[0]
    wait_for(lambda: (h.telemetry or {}).get("battery_dv", 0) >= 77, 3.0, "telemetry at 7.8 V")
    assert time.monotonic() - t0 < 7.0, "armed too late for the 8 s profile step (a very loaded machine)"
    # hold the current lengths (a SET_TARGETS of "leave unchanged" servoes both tendons)
    link.command([0], "SET_TARGETS", {"targets_dmm": [0xFFFF] * 6})
    fault = wait_for(lambda: [m for m in faults if m["cause"] == BATTERY_LOW_BIT], 12.0, "FAULT BATTERY_LOW")[0]
    assert 58 <= fault["value"] // 10 <= 66, fault  # value: pack voltage, 0.01 V
    time.sleep(0.3)
    tel = h.telemetry
    assert h.state == "FAULT"
    assert tel["fault_flags"] & (1 << BATTERY_LOW_BIT)
    assert 60 <= tel["battery_dv"] <= 64
    assert tel["motor_cmd"] == [0, 0]
    with pytest.raises(CommandRejected) as refused:
        link.command([0], "ARM", {})
    assert refused.value.detail == 1 << BATTERY_LOW_BIT
