"""The heartbeat sender, in its own process.

Heartbeats are the struts' lifeline (they stop their motors 250 ms after the last one), so they
must not wait for the base station's Python work: in one process a long NumPy/OpenCV call or a
busy machine can hold the GIL for longer than that (seen here: 200 ms gaps while the SIL renderer
ran). A forked child with its own interpreter sends them on the link's socket (same source
address), sharing with the parent, through shared memory, the frame counter and seq (one sequence
for the base's node id, as the replay guard requires), the struts' addresses, the on/off switch and
the time each strut's last heartbeat left (for the motor-without-heartbeat check).

The sender dies with the process that owns the session, however that process ends (an orderly
exit, an exception, `kill -9`, the OOM killer), so that a dead base station stops the robot: the
struts brake 200 ms after the last heartbeat. `daemon=True` only covers an orderly exit, so the
child also
  - watches a pipe whose only write end the parent holds: the kernel closes it when the parent
    dies, and the child's next wait (at most one heartbeat period) reads EOF and exits before
    sending again;
  - asks for a parent-death signal (Linux prctl PR_SET_PDEATHSIG), so that it is woken at once;
    that signal also comes when the *thread* that started it exits, so its handler exits only
    when the parent process is really gone (getppid() changed), and the pipe stays the authority;
  - checks getppid() every period (the parent may die before the signal was asked for).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing as mp
import os
import random
import select
import signal
import socket
import sys
import time
from typing import Any

from tensegrity_protocol.codec import encode
from tensegrity_protocol.frame import Frame, Header

N_STRUTS = 3


class SharedState:
    """Shared memory between the link (parent) and the heartbeat child."""

    def __init__(self, ctx: Any):
        self.lock = ctx.Lock()
        self.counter = ctx.Value("Q", 0, lock=False)
        self.seq = ctx.Value("H", 0, lock=False)
        self.ip = ctx.Array("B", 4 * N_STRUTS, lock=False)
        self.port = ctx.Array("i", N_STRUTS, lock=False)
        self.last_sent = ctx.Array("d", N_STRUTS, lock=False)
        self.dropped = ctx.Value("Q", 0, lock=False)
        self.enabled = ctx.Event()
        self.stop = ctx.Event()

    def next_ids(self, new_seq: bool = True, seq: int | None = None) -> tuple[int, int]:
        """(seq, counter) for the next base frame; counter always grows, seq when asked."""
        with self.lock:
            self.counter.value += 1
            if seq is None:
                if new_seq:
                    self.seq.value = (self.seq.value + 1) & 0xFFFF
                seq = self.seq.value
            return seq, self.counter.value

    def set_address(self, strut: int, addr: tuple[str, int]) -> None:
        self.ip[4 * strut:4 * strut + 4] = socket.inet_aton(addr[0])
        self.port[strut] = addr[1]


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _ask_parent_death_signal(sig: int) -> bool:
    """Linux: deliver `sig` to this process when its parent dies; False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent_pid: int) -> None:
    """In the child: exit at once when the parent process is gone (module docstring). Ctrl-C in
    a terminal (or a SIGTERM to the process group) reaches the child too: it ignores both and keeps
    the heartbeats up while the parent sends ESTOP and closes the session (which stops the child;
    the parent's own handlers, inherited by the fork, would print a traceback here)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    def on_parent_death(signum: int, frame: object) -> None:
        if os.getppid() != parent_pid:
            os._exit(0)
    signal.signal(signal.SIGUSR1, on_parent_death)
    _ask_parent_death_signal(signal.SIGUSR1)
    if os.getppid() != parent_pid:  # died before the signal was asked for
        os._exit(0)


def _parent_gone(parent_pid: int, alive_fd: int, wait_s: float) -> bool:
    """Wait up to wait_s on the parent's pipe; True when the parent died (EOF, or a new parent)."""
    try:
        ready, _, _ = select.select([alive_fd], [], [], max(0.0, wait_s))
    except InterruptedError:
        ready = []
    if ready:
        try:
            if os.read(alive_fd, 64) == b"":
                return True
        except OSError:
            return True
    return os.getppid() != parent_pid


def _run(sock: socket.socket, key: bytes, boot_id: int, t0: float, rate_hz: float, loss: float, seed: int | None,
         st: SharedState, parent_pid: int, alive_fd: int) -> None:
    _watch_parent(parent_pid)
    rng = random.Random(seed)
    period = 1.0 / rate_hz
    next_t = time.monotonic()
    # The base station that forked us. If it dies without setting `stop` (kill -9, a crash), we must
    # not go on: heartbeats from an orphan would keep the struts' motors running with nobody in charge.
    parent = os.getppid()
    while not st.stop.is_set() and os.getppid() == parent:
        now = time.monotonic()
        if now < next_t:
            if _parent_gone(parent_pid, alive_fd, next_t - now):
                os._exit(0)  # the session's owner is gone: no heartbeat may outlive it
            continue
        if os.getppid() != parent_pid:
            os._exit(0)
        next_t += period
        if next_t < now:
            next_t = now + period
        if not st.enabled.is_set():
            continue
        for s in range(N_STRUTS):
            port = st.port[s]
            if port <= 0:
                continue
            seq, counter = st.next_ids()
            base_ms = int((time.monotonic() - t0) * 1000.0) & 0xFFFFFFFF
            data = encode(Frame(Header("HEARTBEAT", 0, 15, seq, 0, 0, boot_id, counter), {"base_time_ms": base_ms}),
                          key)
            if loss > 0.0 and rng.random() < loss:
                st.dropped.value += 1
                continue
            try:
                sock.sendto(data, (socket.inet_ntoa(bytes(st.ip[4 * s:4 * s + 4])), port))
                st.last_sent[s] = time.monotonic()
            except OSError:
                pass


class _Child:
    """The heartbeat process and the write end of its parent-alive pipe (closed with it)."""

    def __init__(self, proc: Any, alive_w: int):
        self.proc, self._alive_w = proc, alive_w

    def join(self, timeout: float | None = None) -> None:
        self.proc.join(timeout)

    def is_alive(self) -> bool:
        return bool(self.proc.is_alive())

    def kill(self) -> None:
        self.proc.kill()

    @property
    def pid(self) -> int:
        return int(self.proc.pid)

    def close_pipe(self) -> None:
        if self._alive_w >= 0:
            os.close(self._alive_w)
            self._alive_w = -1


def start_heartbeat_process(sock: socket.socket, key: bytes, boot_id: int, t0: float, rate_hz: float, loss: float,
                            seed: int | None) -> tuple[_Child, SharedState]:
    """Fork the sender (it uses only its arguments: no locks of the parent's threads)."""
    ctx = mp.get_context("fork")
    st = SharedState(ctx)
    alive_r, alive_w = os.pipe()  # not inherited by exec'd programs (strut-sil): O_CLOEXEC
    proc = ctx.Process(target=_child_main, args=(sock, key, boot_id, t0, rate_hz, loss, seed, st, os.getpid(),
                                                 alive_r, alive_w), name="tg-heartbeat", daemon=True)
    proc.start()
    os.close(alive_r)
    return _Child(proc, alive_w), st


def _child_main(sock: socket.socket, key: bytes, boot_id: int, t0: float, rate_hz: float, loss: float,
                seed: int | None, st: SharedState, parent_pid: int, alive_r: int, alive_w: int) -> None:
    os.close(alive_w)  # only the parent may hold the write end, or its death would not close the pipe
    _run(sock, key, boot_id, t0, rate_hz, loss, seed, st, parent_pid, alive_r)
