"""The strut side of `firmware_plant`: three stepped-clock strut-sil processes and their wiring.

`StrutProcs` launches three `strut-sil --clock stepped --plant udp:PORT` processes (the firmware core
built for the host, build/host/firmware/strut-sil) and exchanges S / M lines with them
(firmware/README.md, "Plant interface"); `Wiring` maps the physics' nine tendon lengths onto each
strut's three electrodes' MPR121 counts and the struts' motor commands onto the six actuated tendons
(robot_3bar.json motors, the reference strain calibration); `load_sil_base` loads the minimal base
station of firmware/tools/sil_base.py. Every port is chosen by the OS; datagrams stay on 127.0.0.1.
"""
from __future__ import annotations

import importlib.util
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np
from tensegrity_base.daemon.strain_cal import COUNTS_TO_PF as COUNTS_PF  # counts x pF (42 uA, 1 us, 3.3 V)
from tensegrity_base.dispatch.load import driven_tendons
from tensegrity_base.link.provision import default_calibration_path, load_calibration, sensors_of

REPO = Path(__file__).resolve().parents[2]


def load_sil_base() -> ModuleType:
    """firmware/tools/sil_base.py as a module (it is a script folder, not a package)."""
    name = "tg_sil_base"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, REPO / "firmware" / "tools" / "sil_base.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@dataclass(frozen=True)
class Wiring:
    """Which tendons each strut winds and senses, and the sensors' calibration (C[pF] = m L[mm] + b).

    motor_tendon[s][m]: tendon wound by motor m of strut s; sensor_tendon[s][e]: tendon read by
    electrode e; cal_m, cal_b: (9,) per tendon.
    """

    motor_tendon: tuple[tuple[int, int], ...]
    sensor_tendon: tuple[tuple[int, int, int], ...]
    cal_m: np.ndarray
    cal_b: np.ndarray

    @staticmethod
    def reference() -> Wiring:
        """robot_3bar.json motors + strain_calibration_open_source_platform.json, read as the base
        station reads them (dispatch.load.driven_tendons, link.provision)."""
        motors = driven_tendons()
        cal = load_calibration(default_calibration_path())
        return Wiring(tuple(motors[s] for s in range(3)), tuple(tuple(sensors_of(s)) for s in range(3)),
                      np.asarray(cal["m"], dtype=float), np.asarray(cal["b"], dtype=float))

    def counts(self, lengths_mm: np.ndarray) -> np.ndarray:
        """(3,3) int MPR121 counts per strut and electrode from the nine tendon lengths (mm)."""
        idx = np.asarray(self.sensor_tendon)
        c = COUNTS_PF / (self.cal_m[idx] * lengths_mm[idx] + self.cal_b[idx])
        return np.clip(np.rint(c), 0, 1023).astype(int)

    def tendon_commands(self, m_cmds: np.ndarray, standby: np.ndarray, dir_flip: np.ndarray) -> np.ndarray:
        """(6,) simulator motor commands from the struts' M lines: m_cmds (3,2), standby (3,) bool."""
        out = np.zeros(6)
        for s in range(3):
            for m in range(2):
                t = self.motor_tendon[s][m]
                out[t] = 0.0 if standby[s] else dir_flip[t] * m_cmds[s, m]
        return out


class StrutProcs:
    """Three strut-sil processes on a stepped clock, each with its plant port and our socket to it."""

    def __init__(self, exe: Path, key_file: Path, base_port: int, workdir: Path, reply_timeout_s: float) -> None:
        self.exe, self.key_file, self.base_port = exe, key_file, base_port
        self.workdir = workdir
        self.reply_timeout_s = reply_timeout_s
        self.procs: list[subprocess.Popen] = []
        self.socks: list[socket.socket] = []
        self.ports = [0, 0, 0]
        for s in range(3):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            self.socks.append(sock)
            self.procs.append(self._launch(s))

    def _launch(self, s: int) -> subprocess.Popen:
        # strut-sil binds the plant port itself: probe a free one (as the plant-port test does)
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", 0))
        self.ports[s] = probe.getsockname()[1]
        probe.close()
        with open(self.workdir / f"strut{s}.log", "w") as log:
            args = [str(self.exe), "--strut-id", str(s), "--port", "0", "--base", f"127.0.0.1:{self.base_port}",
                    "--key-file", str(self.key_file), "--state-dir", str(self.workdir / f"state{s}"),
                    "--clock", "stepped", "--plant", f"udp:{self.ports[s]}"]
            return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=log, stdin=subprocess.DEVNULL)

    def log(self, s: int) -> str:
        try:
            return (self.workdir / f"strut{s}.log").read_text()
        except OSError:
            return ""

    def _dead(self, s: int) -> None:
        if self.procs[s].poll() is not None:
            raise RuntimeError(f"strut-sil {s} exited with status {self.procs[s].returncode}: "
                               f"{self.log(s).strip()[-400:]}")

    def connect(self, t_us: int, timeout_s: float = 20.0) -> None:
        """Repeats an S line until every strut answers (it may still be starting)."""
        end = time.monotonic() + timeout_s
        pending = {0, 1, 2}
        relaunched = 0
        while pending:
            for s in sorted(pending):
                if self.procs[s].poll() is not None and "cannot bind the plant port" in self.log(s) and relaunched < 3:
                    relaunched += 1  # another program took the probed port in between: probe again
                    self.procs[s] = self._launch(s)
                self._dead(s)
                self.socks[s].sendto(f"S {t_us} 500 500 500\n".encode(), ("127.0.0.1", self.ports[s]))
            for s in sorted(pending):
                self.socks[s].settimeout(0.05)
                try:
                    self.socks[s].recv(200)
                    pending.discard(s)
                except TimeoutError:
                    pass
            if time.monotonic() > end:
                raise RuntimeError(f"strut-sil {sorted(pending)} did not answer on its plant port within "
                                   f"{timeout_s} s: {self.log(min(pending)).strip()[-400:]}")

    def exchange(self, t_us: int, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """S line at t_us to every strut, then their M lines: commands (3,2) and standby (3,) bool."""
        for s in range(3):
            c = counts[s]
            self.socks[s].sendto(f"S {t_us} {c[0]} {c[1]} {c[2]}\n".encode(), ("127.0.0.1", self.ports[s]))
        cmds = np.zeros((3, 2))
        standby = np.zeros(3, dtype=bool)
        for s in range(3):
            self.socks[s].settimeout(self.reply_timeout_s)
            while True:
                try:
                    f = self.socks[s].recv(200).decode().split()
                except TimeoutError:
                    self._dead(s)
                    raise RuntimeError(f"strut-sil {s} sent no M line for t = {t_us} us within "
                                       f"{self.reply_timeout_s} s") from None
                if len(f) == 5 and f[0] == "M" and int(f[1]) == t_us:  # older lines (start-up) are skipped
                    cmds[s] = (float(f[2]), float(f[3]))
                    standby[s] = f[4] == "1"
                    break
        return cmds, standby

    def stop(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for sock in self.socks:
            sock.close()
