"""The plant side of `strut-sil --clock stepped --plant udp:PORT` (firmware/README.md, "Plant
interface"): one socket per strut on 127.0.0.1; an S line `S <t_us> <c0> <c1> <c2>` sets the strut's
clock to t_us with those three MPR121 counts and runs every control tick due by then; the strut
answers `M <t_us> <cmd0> <cmd1> <standby>`. Whoever sends the S lines owns the struts' time: the
twin's physics, or a test stepping the struts and the base station's session together.
"""
from __future__ import annotations

import socket
import time
from collections.abc import Callable, Sequence

import numpy as np

STRUT_T0_US = 1_000_000  # strut-sil's stepped clock starts here


class PlantPorts:
    """Our end of each strut's plant port. ports: {strut: plant port}; alive(strut) -> text naming
    why the strut is gone, or None (checked while waiting for its M line)."""

    def __init__(self, ports: dict[int, int], reply_timeout_s: float = 20.0,
                 dead: Callable[[int], str | None] | None = None):
        self.ports = dict(ports)
        self.reply_timeout_s = reply_timeout_s
        self._dead = dead or (lambda s: None)
        self.socks: dict[int, socket.socket] = {}
        for s in sorted(self.ports):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            self.socks[s] = sock

    def _check(self, s: int) -> None:
        why = self._dead(s)
        if why:
            raise RuntimeError(why)

    def connect(self, t_us: int = STRUT_T0_US, timeout_s: float = 20.0,
                relaunch: Callable[[int], bool] | None = None, only: Sequence[int] | None = None) -> None:
        """Repeat an S line (mid-scale counts) until every strut (or those in `only`) answers (it
        may still be starting). relaunch(s) may start strut s again (it lost its plant port to
        another program) and says whether it did."""
        end = time.monotonic() + timeout_s
        pending = set(self.ports if only is None else only)
        for s in pending:  # M lines of an earlier process (a restarted strut) are no answer
            self.socks[s].setblocking(False)
            try:
                while self.socks[s].recv(200):
                    pass
            except (BlockingIOError, InterruptedError):
                pass
        while pending:
            for s in sorted(pending):
                if relaunch is None or not relaunch(s):
                    self._check(s)
                self.socks[s].sendto(f"S {t_us} 500 500 500\n".encode(), ("127.0.0.1", self.ports[s]))
            for s in sorted(pending):
                self.socks[s].settimeout(0.05)
                try:
                    self.socks[s].recv(200)
                    pending.discard(s)
                except TimeoutError:
                    pass
            if pending and time.monotonic() > end:
                raise RuntimeError(f"strut-sil {sorted(pending)} did not answer on its plant port within "
                                   f"{timeout_s} s")

    def exchange(self, t_us: int, counts: Sequence[Sequence[int]] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """S line at t_us to every strut (counts[s]: its three electrodes), then their M lines:
        commands (n, 2) and standby (n,) bool, in strut order."""
        order = sorted(self.ports)
        for i, s in enumerate(order):
            c = counts[i]
            self._send(s, f"S {t_us} {int(c[0])} {int(c[1])} {int(c[2])}\n")
        cmds = np.zeros((len(order), 2))
        standby = np.zeros(len(order), dtype=bool)
        for i, s in enumerate(order):
            f = self._await_m(s, t_us)
            cmds[i] = (float(f[2]), float(f[3]))
            standby[i] = f[4] == "1"
        return cmds, standby

    def step(self, t_us: int, struts: Sequence[int] | None = None) -> None:
        """Struts on their built-in plant (`strut-sil --clock stepped --step-port P`): "S t_us" to
        each of `struts` (default all), then wait for each one's M line (it ran its ticks due by t_us)."""
        order = sorted(self.ports) if struts is None else sorted(struts)
        for s in order:
            self._send(s, f"S {t_us}\n")
        for s in order:
            self._await_m(s, t_us)

    def _send(self, s: int, line: str) -> None:
        self.socks[s].sendto(line.encode(), ("127.0.0.1", self.ports[s]))

    def _await_m(self, s: int, t_us: int) -> list[str]:
        """Strut s's M line for t_us (older lines, from start-up, are skipped); RuntimeError naming
        the strut when it exits or stays silent for reply_timeout_s wall seconds."""
        end = time.monotonic() + self.reply_timeout_s
        self.socks[s].settimeout(0.2)  # short waits, so that a strut that died is noticed at once
        while True:
            try:
                f = self.socks[s].recv(200).decode().split()
            except TimeoutError:
                self._check(s)
                if time.monotonic() > end:
                    raise RuntimeError(f"strut-sil {s} sent no M line for t = {t_us} us within "
                                       f"{self.reply_timeout_s} s") from None
                continue
            if len(f) == 5 and f[0] == "M" and int(f[1]) == t_us:
                return f

    def close(self) -> None:
        for sock in self.socks.values():
            sock.close()


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 free now, for a process that binds it itself (strut-sil's plant port, the
    twin's daemon): it can only be probed, so another process could still take it first."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    return port
