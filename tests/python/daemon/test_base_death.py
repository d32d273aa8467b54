"""The base station dies mid-primitive (kill -9, as a crash or the OOM killer would): its heartbeat
process dies with it, so every strut brakes within 250 ms of its last heartbeat (issue 20 item 1),
in fact within 220 ms (item 4: 201-202 ms measured at a load average of 7 on 2 cores).

Three real strut-sil processes (started here, so they outlive the killed base station) and a base
station process running the real link (base_that_dies.py). After the kill a passive listener on
the base station's port reads what the struts send: a FAULT HEARTBEAT_LOST whose value is the
heartbeat's age at the stop (the strut's own clock), and telemetry with the motors at zero.
"""
import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from tensegrity_base.link.keys import write_key
from tensegrity_base.sil.launcher import StrutSilProcesses
from tensegrity_base.sil.robot import free_udp_ports
from tensegrity_protocol import decode

pytestmark = pytest.mark.slow
HERE = Path(__file__).resolve().parent


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # a zombie still answers kill(0): it is reaped by init once its parent died
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    except (FileNotFoundError, IndexError):
        return True


def test_kill_9_of_the_base_station_mid_primitive_stops_every_strut(strut_sil, tmp_path):
    key = secrets.token_bytes(32)
    key_file = tmp_path / "robot.key"
    write_key(key_file, key)
    base_port, *ports = free_udp_ports(4)
    (tmp_path / "sil").mkdir()
    struts = StrutSilProcesses(strut_sil, key_file, base_port, tmp_path / "sil", dict(enumerate(ports)))
    struts.start()
    base = subprocess.Popen([sys.executable, str(HERE / "base_that_dies.py"), str(key_file), str(base_port),
                             str(tmp_path / "state")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = base.stdout.readline()
        assert line, base.stderr.read()
        info = json.loads(line)
        assert "heartbeat_pid" in info, info
        base.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        base.wait(timeout=5)
        # the port is free once the heartbeat process (which shares the socket) is gone too
        hb_gone_at = None
        while hb_gone_at is None and time.monotonic() < t_kill + 0.5:
            if _gone(info["heartbeat_pid"]):
                hb_gone_at = time.monotonic() - t_kill
            time.sleep(0.001)
        assert hb_gone_at is not None, "the heartbeat process outlived the base station by 0.5 s"
        listen = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for _ in range(100):
            try:
                listen.bind(("127.0.0.1", base_port))
                break
            except OSError:
                time.sleep(0.002)
        listen.settimeout(0.05)
        faults: dict[int, dict] = {}
        after: dict[int, list] = {1: [], 2: [], 3: []}
        while time.monotonic() < t_kill + 1.5:
            try:
                f = decode(listen.recv(512), key)
            except (TimeoutError, Exception):  # noqa: BLE001 - undecodable datagrams are not counted
                continue
            if f.header.type == "FAULT" and f.message["cause"] == 0:  # HEARTBEAT_LOST
                faults.setdefault(f.header.src, f.message)
            if f.header.type == "TELEMETRY" and time.monotonic() - t_kill > 0.3:
                after[f.header.src].append(f.message)
        listen.close()
    finally:
        if base.poll() is None:
            base.kill()
        struts.stop()
    assert hb_gone_at < 0.2, f"the heartbeat process outlived the base station by {hb_gone_at:.3f} s"
    assert set(faults) == {1, 2, 3}, f"HEARTBEAT_LOST from {sorted(faults)} only"
    ages = {s - 1: m["value"] for s, m in sorted(faults.items())}
    print(f"\nheartbeat age at the stop, ms: {ages}; heartbeat process gone {1e3 * hb_gone_at:.0f} ms after the kill")
    # the limit is 250 ms; the stop is judged on every pass of the strut's loop (not only in its
    # control ticks), so it comes within a few ms of the 200 ms timeout even on a loaded host
    assert all(v <= 220 for v in ages.values()), ages
    for src, tel in after.items():
        assert tel, f"no telemetry from strut {src - 1} after the stop"
        assert all(t["state"] == 0 and t["motor_cmd"] == [0, 0] for t in tel), tel[-1]
