"""The live view shows each strut's pack voltage from TELEMETRY's battery_dv (0.1 V; 0 = not measured)."""
from __future__ import annotations

from tensegrity_base.view.live_state import LiveState


def _telemetry(strut: int, battery_dv: int) -> dict:
    return {"kind": "telemetry", "t": 1.0, "strut": strut, "state": 3, "motor_cmd": [0, 0], "fault_flags": 0,
            "length_dmm": [2000, 2000, 2000], "battery_dv": battery_dv}


def test_pack_voltage_from_battery_dv_and_none_when_not_measured():
    live = LiveState()
    live.record(_telemetry(0, 78))
    live.record(_telemetry(1, 0))
    struts = {s["strut"]: s for s in live.snapshot()["struts"]}
    assert struts[0]["pack_v"] == 7.8
    assert struts[1]["pack_v"] is None
