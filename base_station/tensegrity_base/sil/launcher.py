"""Start and stop the three `strut-sil` processes (the strut firmware built for the host) on
loopback, one UDP port each, pointed at the base station's port.

The binary is found at $TG_STRUT_SIL, else under build/host/firmware/ of the repository (CMake's
host build: `cmake -S . -B build/host -G Ninja && cmake --build build/host -j2`). Its options are
described in firmware/README.md. Each strut gets its own state directory (the persisted boot
counter and configuration, which holds the robot key) under `state_root` (default: the work
folder), created mode 0700; its stdout/stderr go to a log file in the work folder. The daemon puts
the state in a private temporary folder, so that run folders, which people share, carry no key.

With `plant_ports` ({strut: port}) the struts run on a stepped clock with an external plant
(`--clock stepped --plant udp:PORT`): whoever sends their S lines (sil.plant_port.PlantPorts: the
twin's physics, a stepped test) owns their time. With `step_ports` instead they keep their built-in
plant on a stepped clock (`--clock stepped --step-port PORT`): whoever sends their "S t" lines
(PlantPorts.step: the stepped SIL robot, sil/stepper.py) owns their time. This class is the one
place strut-sil is started.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

from tensegrity_base.errors import InputError

STRUTS = (0, 1, 2)


def repo_root() -> Path:
    return Path(__file__).resolve().parents[3]


def find_strut_sil(explicit: str | None = None) -> Path:
    """Path of the strut-sil binary; InputError saying how to build it when it is missing."""
    candidates = []
    if explicit:
        candidates.append(Path(explicit))
    if os.environ.get("TG_STRUT_SIL"):
        candidates.append(Path(os.environ["TG_STRUT_SIL"]))
    build = repo_root() / "build" / "host"
    candidates += [build / "firmware" / "strut-sil", build / "firmware" / "hal" / "posix" / "strut-sil",
                   build / "strut-sil"]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    found = shutil.which("strut-sil")
    if found:
        return Path(found)
    raise InputError("strut-sil not found (looked at $TG_STRUT_SIL and build/host/firmware/); build it with "
                     "`cmake -S . -B build/host -G Ninja && cmake --build build/host -j2`")


class StrutSilProcesses:
    """Three strut-sil processes; `start()`, `kill(strut)` and `restart(strut)` (tests), `stop()`."""

    def __init__(self, binary: Path, key_file: Path, base_port: int, workdir: Path, ports: dict[int, int],
                 extra_args: list[str] | None = None, struts: tuple[int, ...] = STRUTS,
                 args_for: dict[int, list[str]] | None = None, state_root: Path | None = None,
                 plant_ports: dict[int, int] | None = None, step_ports: dict[int, int] | None = None):
        if plant_ports is not None and step_ports is not None:
            raise ValueError("strut-sil takes an external plant (plant_ports) or a stepped built-in one "
                             "(step_ports), not both")
        self.binary, self.key_file, self.base_port = Path(binary), Path(key_file), int(base_port)
        self.workdir, self.ports = Path(workdir), dict(ports)
        self.state_root = Path(state_root) if state_root is not None else self.workdir
        self.extra_args = list(extra_args or [])
        self.args_for = dict(args_for or {})
        self.struts = struts
        self.plant_ports = dict(plant_ports) if plant_ports is not None else None
        self.step_ports = dict(step_ports) if step_ports is not None else None
        self.procs: dict[int, subprocess.Popen] = {}
        self._logs: list = []

    def command_line(self, strut: int) -> list[str]:
        state = self.state_root / f"strut{strut}"
        state.mkdir(mode=0o700, parents=True, exist_ok=True)
        os.chmod(state, 0o700)  # the stored config holds the key (strut-sil keeps the file 0600)
        return [str(self.binary), "--strut-id", str(strut), "--port", str(self.ports[strut]),
                "--base", f"127.0.0.1:{self.base_port}", "--key-file", str(self.key_file),
                "--state-dir", str(state), *self.plant_args(strut), *self.extra_args, *self.args_for.get(strut, [])]

    def plant_args(self, strut: int) -> list[str]:
        if self.step_ports is not None:
            return ["--clock", "stepped", "--step-port", str(self.step_ports[strut])]
        if self.plant_ports is None:
            return []
        return ["--clock", "stepped", "--plant", f"udp:{self.plant_ports[strut]}"]

    def relaunch_if_plant_port_taken(self, strut: int, new_port: int) -> bool:
        """When strut-sil exited because its (probed) plant port was taken in between: start it
        again on `new_port`; True when it did."""
        p = self.procs.get(strut)
        ports = self.plant_ports if self.plant_ports is not None else self.step_ports
        tail = self.log_tail(strut, 2000)
        if ports is None or p is None or p.poll() is None \
                or ("cannot bind the plant port" not in tail and "cannot bind the step port" not in tail):
            return False
        ports[strut] = new_port
        self._launch(strut, "a")
        return True

    def exited(self, strut: int) -> str | None:
        """Text saying strut-sil `strut` has exited (status and log tail), None while it runs."""
        p = self.procs.get(strut)
        if p is None or p.poll() is None:
            return None
        return f"strut-sil {strut} exited with status {p.returncode}: {self.log_tail(strut).strip()}"

    def _launch(self, strut: int, mode: str) -> None:
        log = (self.workdir / f"strut{strut}.log").open(mode)
        self._logs.append(log)
        self.procs[strut] = subprocess.Popen(self.command_line(strut), stdout=log, stderr=subprocess.STDOUT,
                                             stdin=subprocess.DEVNULL, start_new_session=True)

    def _check_started(self, struts: tuple[int, ...]) -> None:
        time.sleep(0.05)
        for s in struts:
            p = self.procs[s]
            if p.poll() is not None:
                raise InputError(f"strut-sil for strut {s} exited at once (status {p.returncode}); see "
                                 f"{self.workdir / f'strut{s}.log'}: {self.log_tail(s)}")

    def start(self) -> None:
        for s in self.struts:
            self._launch(s, "w")
        self._check_started(self.struts)

    def restart(self, strut: int) -> None:
        """SIGKILL strut `strut` and start it again: same port, key and state folder (its boot
        counter and saved configuration), as a board that lost power and came back."""
        self.kill(strut)
        self._launch(strut, "a")
        self._check_started((strut,))

    def log_tail(self, strut: int, n: int = 400) -> str:
        p = self.workdir / f"strut{strut}.log"
        return p.read_text(errors="replace")[-n:] if p.is_file() else ""

    def alive(self, strut: int) -> bool:
        p = self.procs.get(strut)
        return p is not None and p.poll() is None

    def kill(self, strut: int) -> None:
        """SIGKILL one strut (simulates a board losing power)."""
        p = self.procs.get(strut)
        if p is not None and p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait(timeout=5)

    def stop(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + 2.0
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.05, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
        for log in self._logs:
            log.close()
        self._logs.clear()
