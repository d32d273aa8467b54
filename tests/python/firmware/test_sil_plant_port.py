"""strut-sil's external plant interface with the stepped clock (firmware/README.md, "Plant
interface"): a simulator owns time through S lines, gets one M line back per step, and the
strut's own time (its HELLO cadence, its telemetry) follows simulator time, not wall time."""
from __future__ import annotations

import secrets
import socket
import subprocess
import time

from tensegrity_protocol import decode


def test_stepped_clock_follows_the_simulator(tmp_path, strut_sil):
    key = secrets.token_bytes(32)
    (tmp_path / "k").write_text(key.hex())
    base = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    base.bind(("127.0.0.1", 0))
    base.setblocking(False)
    sim = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sim.bind(("127.0.0.1", 0))
    sim.settimeout(2.0)
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    plant_port = probe.getsockname()[1]
    probe.close()
    proc = subprocess.Popen([str(strut_sil), "--strut-id", "1", "--port", "0", "--base",
                             f"127.0.0.1:{base.getsockname()[1]}", "--key-file", str(tmp_path / "k"),
                             "--clock", "stepped", "--plant", f"udp:{plant_port}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        time.sleep(0.3)
        t_us = 1_000_000
        replies = 0
        wall0 = time.monotonic()
        counts = (540, 600, 410)
        for _ in range(1000):  # 5 s of simulator time in 5 ms steps
            t_us += 5000
            sim.sendto(f"S {t_us} {counts[0]} {counts[1]} {counts[2]}\n".encode(), ("127.0.0.1", plant_port))
            line = sim.recv(200).decode()
            fields = line.split()
            assert fields[0] == "M" and int(fields[1]) == t_us, line
            assert float(fields[2]) == 0.0 and float(fields[3]) == 0.0 and fields[4] == "1"  # disarmed: standby
            replies += 1
        wall = time.monotonic() - wall0
        hellos, raw = 0, None
        while True:
            try:
                data = base.recv(512)
            except BlockingIOError:
                break
            f = decode(data, key)
            hellos += f.header.type == "HELLO"
            if f.header.type == "TELEMETRY":
                raw = f.message["raw_counts"]
        assert replies == 1000
        # HELLO every 1 s of strut time: 5 or 6 in 5 s of simulator time, however long that took
        assert 5 <= hellos <= 6, (hellos, wall)
        assert raw == list(counts)  # the strut reads what the simulator supplies
    finally:
        proc.terminate()
        proc.wait(timeout=5)
        base.close()
        sim.close()


def test_bad_options_are_refused_plainly(strut_sil, tmp_path):
    r = subprocess.run([str(strut_sil), "--strut-id", "4"], capture_output=True, text=True)
    assert r.returncode == 2 and "--strut-id must be 0, 1 or 2" in r.stderr
    (tmp_path / "short").write_text("abcd")
    r = subprocess.run([str(strut_sil), "--strut-id", "0", "--port", "0", "--key-file", str(tmp_path / "short")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "64 hex digits" in r.stderr
    r = subprocess.run([str(strut_sil), "--strut-id", "0", "--port", "0", "--key-file", str(tmp_path / "short"),
                        "--clock", "stepped"], capture_output=True, text=True)
    assert r.returncode == 2
    r = subprocess.run([str(strut_sil), "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--plant builtin|udp:PORT" in r.stdout


def test_the_built_in_plant_steps_on_its_step_port(tmp_path, strut_sil):
    """`--clock stepped --step-port P`: "S <t>" lines alone move the strut (its HELLO cadence is in
    stepped seconds, however long the steps took) and its built-in plant makes the counts."""
    from tensegrity_base.sil.plant_port import PlantPorts, free_udp_port

    key = secrets.token_bytes(32)
    (tmp_path / "k").write_text(key.hex())
    base = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    base.bind(("127.0.0.1", 0))
    base.setblocking(False)
    step_port = free_udp_port()
    proc = subprocess.Popen([str(strut_sil), "--strut-id", "0", "--port", "0", "--base",
                             f"127.0.0.1:{base.getsockname()[1]}", "--key-file", str(tmp_path / "k"),
                             "--clock", "stepped", "--step-port", str(step_port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ports = PlantPorts({0: step_port}, reply_timeout_s=5.0)
    try:
        t_us = 1_000_000
        ports.connect(t_us, timeout_s=5.0)
        time.sleep(0.3)  # wall time passes: the strut's does not
        for _ in range(600):  # 3 s of strut time in 5 ms steps
            t_us += 5000
            ports.step(t_us)
        types, raw = [], None
        while True:
            try:
                f = decode(base.recv(512), key)
            except BlockingIOError:
                break
            types.append(f.header.type)
            if f.header.type == "TELEMETRY":
                raw = f.message["raw_counts"]
        assert 3 <= types.count("HELLO") <= 4, types  # HELLO every 1 s of strut time
        assert raw is not None and all(200 < c < 1023 for c in raw), raw  # the built-in model's counts
    finally:
        proc.terminate()
        proc.wait(timeout=5)
        ports.close()
        base.close()


def test_step_port_and_plant_jam_options_are_checked(strut_sil, tmp_path):
    (tmp_path / "k").write_text("00" * 32)
    common = [str(strut_sil), "--strut-id", "0", "--port", "0", "--key-file", str(tmp_path / "k")]
    r = subprocess.run([*common, "--step-port", "9999"], capture_output=True, text=True)
    assert r.returncode == 2 and "--step-port is for the built-in plant on a stepped clock" in r.stderr
    r = subprocess.run([*common, "--clock", "stepped", "--plant", "udp:9998", "--step-port", "9999"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--step-port" in r.stderr
    r = subprocess.run([*common, "--plant-jam", "2@1"], capture_output=True, text=True)
    assert r.returncode == 2 and "--plant-jam must be MOTOR@SECONDS" in r.stderr
    r = subprocess.run([*common, "--help"], capture_output=True, text=True)
    assert "--step-port P" in r.stdout and "--plant-jam M@T_S" in r.stdout
