"""The heartbeat sender, in its own process.

Heartbeats are the struts' lifeline (they stop their motors 250 ms after the last one), so they
must not wait for the base station's Python work: in one process a long NumPy/OpenCV call or a
busy machine can hold the GIL for longer than that (seen here: 200 ms gaps while the SIL renderer
ran). A forked child with its own interpreter sends them on the link's socket (same source
address), sharing with the parent, through shared memory, the frame counter and seq (one sequence
for the base's node id, as the replay guard requires), the struts' addresses, the on/off switch and
the time each strut's last heartbeat left (for the motor-without-heartbeat check).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import random
import socket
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


def _run(sock: socket.socket, key: bytes, boot_id: int, t0: float, rate_hz: float, loss: float, seed: int | None,
         st: SharedState) -> None:
    rng = random.Random(seed)
    period = 1.0 / rate_hz
    next_t = time.monotonic()
    # The base station that forked us. If it dies without setting `stop` (kill -9, a crash), we must
    # not go on: heartbeats from an orphan would keep the struts' motors running with nobody in charge.
    parent = os.getppid()
    while not st.stop.is_set() and os.getppid() == parent:
        now = time.monotonic()
        if now < next_t:
            time.sleep(next_t - now)
            continue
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


def start_heartbeat_process(sock: socket.socket, key: bytes, boot_id: int, t0: float, rate_hz: float, loss: float,
                            seed: int | None) -> tuple[Any, SharedState]:
    """Fork the sender (it uses only its arguments: no locks of the parent's threads)."""
    ctx = mp.get_context("fork")
    st = SharedState(ctx)
    proc = ctx.Process(target=_run, args=(sock, key, boot_id, t0, rate_hz, loss, seed, st), name="tg-heartbeat",
                       daemon=True)
    proc.start()
    return proc, st
