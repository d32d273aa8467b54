"""A base-station process for the base-death test: the real StrutLink (heartbeat process
included) discovers the struts at --base-port, pushes the reference calibration, arms them,
loads and starts one roll, and prints one JSON line once every strut is RUNNING with a motor
driven. Then it waits to be killed (the test sends SIGKILL).

usage: python base_that_dies.py KEY_FILE BASE_PORT STATE_DIR
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from tensegrity_base.dispatch.load import load_messages
from tensegrity_base.gaits.tables import CANONICAL_FACE
from tensegrity_base.link.keys import load_key, next_boot_id
from tensegrity_base.link.link import StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration


def main() -> int:
    key_file, port, state = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
    link = StrutLink(load_key(key_file), next_boot_id(state), bind=("127.0.0.1", port))
    link.discover(timeout_s=10.0)
    push_calibration(link, load_calibration(default_calibration_path()))
    link.arm()
    link.command_each(load_messages(3, "roll_140_140", CANONICAL_FACE), "LOAD_PRIMITIVE")
    link.command((0, 1, 2), "EXECUTE", {"primitive_id": 3, "exec_id": 1, "start_time_ms": link.base_time_ms() + 40})
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        hs = [link.health.get(s) for s in (0, 1, 2)]
        if all(h is not None and h.state == "RUNNING" and h.telemetry and any(h.telemetry["motor_cmd"])
               and h.age_s() < 0.1 for h in hs):
            print(json.dumps({"heartbeat_pid": link.heartbeat_pid}), flush=True)
            break
        time.sleep(0.005)
    else:
        print(json.dumps({"error": "the struts never ran the roll"}), flush=True)
        return 1
    while True:
        time.sleep(1.0)


if __name__ == "__main__":
    sys.exit(main())
