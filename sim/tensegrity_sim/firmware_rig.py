"""The strut side of `firmware_plant`: three stepped-clock strut-sil processes and their wiring.

`StrutProcs` launches three `strut-sil --clock stepped --plant udp:PORT` processes (the firmware core
built for the host, build/host/firmware/strut-sil) and exchanges S / M lines with them
(firmware/README.md, "Plant interface"); `Wiring` maps the physics' nine tendon lengths onto each
strut's three electrodes' MPR121 counts and the struts' motor commands onto the six actuated tendons
(robot_3bar.json motors, the reference strain calibration). Every port is chosen by the OS;
datagrams stay on 127.0.0.1.
"""
from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tensegrity_base.daemon.strain_cal import COUNTS_TO_PF as COUNTS_PF  # counts x pF (42 uA, 1 us, 3.3 V)
from tensegrity_base.dispatch.load import driven_tendons
from tensegrity_base.link.provision import default_calibration_path, load_calibration, sensors_of
from tensegrity_base.sil.launcher import StrutSilProcesses
from tensegrity_base.sil.plant_port import PlantPorts, free_udp_port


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
    """Three strut-sil processes on a stepped clock (the base station's launcher,
    sil.launcher.StrutSilProcesses) and our end of their plant ports (sil.plant_port.PlantPorts)."""

    def __init__(self, exe: Path, key_file: Path, base_port: int, workdir: Path, reply_timeout_s: float) -> None:
        self.workdir = workdir
        plant = {s: free_udp_port() for s in range(3)}
        self.launcher = StrutSilProcesses(exe, key_file, base_port, workdir, {s: 0 for s in range(3)},
                                          plant_ports=plant)
        self.launcher.start()
        self.ports = self.launcher.plant_ports
        self.plant = PlantPorts(self.ports, reply_timeout_s, dead=self.launcher.exited)

    @property
    def procs(self) -> list[subprocess.Popen]:
        return [self.launcher.procs[s] for s in range(3)]

    def log(self, s: int) -> str:
        return self.launcher.log_tail(s, 1 << 20)

    def connect(self, t_us: int, timeout_s: float = 20.0) -> None:
        """Repeats an S line until every strut answers (it may still be starting)."""
        def relaunch(s: int) -> bool:
            if not self.launcher.relaunch_if_plant_port_taken(s, free_udp_port()):
                return False
            self.plant.ports[s] = self.launcher.plant_ports[s]
            return True
        self.plant.connect(t_us, timeout_s, relaunch)

    def exchange(self, t_us: int, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """S line at t_us to every strut, then their M lines: commands (3,2) and standby (3,) bool."""
        return self.plant.exchange(t_us, counts)

    def stop(self) -> None:
        self.launcher.stop()
        self.plant.close()
