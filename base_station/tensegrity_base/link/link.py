"""The UDP link from the base station to the three struts.

One socket, one receive thread, one heartbeat process (link.heartbeat: immune to the GIL). What it does (protocol/SPEC.md):
  - discovery: wait for HELLO from each expected strut, check its protocol version, table hash and
    key (a wrong key shows as frames failing the MAC), answer it, and remember its address;
  - heartbeats to every known strut at `heartbeat_hz` (>= 10 Hz; struts stop their motors 250 ms
    after the last valid one);
  - commands with ACK_REQ, re-sent with the RETRY flag every `retry_s` (50 ms, SPEC section 8)
    until every addressed strut ACKs or NACKs, or the timeout passes (default 1.5 s: longer than
    the SPEC's 300 ms so that a command survives 20 % loss each way, where six sends all fail with
    probability 0.36^6 = 0.2 %, i.e. most runs of a few hundred commands); one sequence counter
    for all destinations, so each strut sees the base's seq grow whatever the destination;
  - intake: telemetry updates per-strut health; strut commands (STEP_REACHED, FAULT, CONFIG) are
    ACKed every time (retries included) and delivered once (duplicate suppression by seq);
  - reboot detection (SPEC section 9): a frame from a known strut with a new boot id (HELLO,
    TELEMETRY, anything) means the strut restarted, unarmed and without its primitives or pushed
    CONFIG; it is logged (`strut_reboot`), counted in `reboots`, and its duplicate-suppression
    state is cleared. What to do about it (DISARM, CONFIG, ARM, re-plan) is link.recovery's job;
  - a loss simulator (`loss`): drops that fraction of datagrams in each direction, for SIL tests.

Node ids: base 0, strut k is node k + 1, 15 = all struts. Times: time.monotonic() seconds.
"""
from __future__ import annotations

import collections
import queue
import random
import socket
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from tensegrity_protocol.codec import decode, encode
from tensegrity_protocol.errors import ProtocolError
from tensegrity_protocol.frame import Frame, Header
from tensegrity_protocol.replay import ReplayGuard
from tensegrity_protocol.table import HEADER_STRUCT, default_table

from tensegrity_base.link.common import (
    ALL_STRUTS,
    BASE_NODE,
    CommandRejected,
    LinkError,
    StrutInfo,
    _loggable,
    _refusal_text,
    node_of,
    strut_of,
)
from tensegrity_base.link.health import StrutHealth
from tensegrity_base.link.heartbeat import start_heartbeat_process

STRUT_COMMANDS = {"STEP_REACHED", "FAULT", "CONFIG"}


@dataclass
class _Pending:
    type: str
    seqs: dict[int, int]
    waiting: set[int]
    answers: dict[int, Frame]
    event: threading.Event


class StrutLink:
    """UDP link to struts 0..2 (see module docstring). Use as a context manager or call close()."""

    def __init__(self, key: bytes, boot_id: int, bind: tuple[str, int] = ("127.0.0.1", 0),
                 heartbeat_hz: float = 50.0, retry_s: float = 0.05, loss: float = 0.0, seed: int | None = None,
                 on_record: Callable[..., None] | None = None, telemetry_log_hz: float = 5.0):
        if heartbeat_hz < 10.0:
            raise ValueError("heartbeat_hz must be at least 10 (struts stop motors after 250 ms)")
        self.table = default_table()
        self.key = key
        self.boot_id = boot_id
        self.heartbeat_hz = heartbeat_hz
        #: a strut must stop its motors this long after the last heartbeat (SPEC, firmware failsafe);
        #: telemetry showing a running motor later than this plus one telemetry period is counted.
        self.heartbeat_limit_s = 0.25 + 0.1
        self.retry_s = retry_s
        self.loss = float(loss)
        self._rng = random.Random(seed)
        self._record = on_record or (lambda kind, **kw: None)
        self._telemetry_period = 1.0 / telemetry_log_hz if telemetry_log_hz > 0 else float("inf")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(bind)
        self._sock.settimeout(0.05)
        self.port = self._sock.getsockname()[1]
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._t0 = time.monotonic()
        self._guard = ReplayGuard()
        self.struts: dict[int, StrutInfo] = {}
        self.health: dict[int, StrutHealth] = {}
        self.refusals: dict[int, str] = {}
        #: reboots seen per strut since discovery (a new boot id from a known strut)
        self.reboots: dict[int, int] = {}
        self._last_delivered_seq: dict[int, int] = {}
        self._pending: list[_Pending] = []
        self.events: queue.Queue[tuple[int, Frame]] = queue.Queue()
        self.dropped = {"tx": 0, "rx": 0}
        #: round trips (s) of recent commands answered by every strut on their first send
        self._rtts: collections.deque[float] = collections.deque(maxlen=32)
        self._stop = threading.Event()
        self._hb_proc, self._shared = start_heartbeat_process(self._sock, key, boot_id, self._t0, heartbeat_hz,
                                                              self.loss, None if seed is None else seed + 1)
        self._rx = threading.Thread(target=self._rx_loop, name="link-rx", daemon=True)
        self._rx.start()

    @property
    def heartbeat_pid(self) -> int:
        """Process id of the heartbeat sender (it dies with this process: link.heartbeat)."""
        return self._hb_proc.pid

    # ------------------------------------------------------------------ basics
    def base_time_ms(self) -> int:
        """The base station clock the struts follow (ms since the link started, u32)."""
        return int((time.monotonic() - self._t0) * 1000.0) & 0xFFFFFFFF

    def record(self, kind: str, **fields: Any) -> None:
        """Write one record to the run log (the on_record callback)."""
        self._record(kind, **fields)

    def __enter__(self) -> StrutLink:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self._shared.enabled.clear()
        self._shared.stop.set()
        self._stop.set()
        self._hb_proc.close_pipe()
        self._hb_proc.join(timeout=1.0)
        if self._hb_proc.is_alive():
            self._hb_proc.kill()
        self._rx.join(timeout=1.0)
        self._sock.close()

    def _next_header(self, type_: str, dst: int, flags: int = 0, seq: int | None = None) -> Header:
        seq, counter = self._shared.next_ids(seq=seq)
        return Header(type=type_, src=BASE_NODE, dst=dst, seq=seq, ack_seq=0, flags=flags,
                      boot_id=self.boot_id, counter=counter)

    def _sendto(self, data: bytes, addr: tuple[str, int]) -> bool:
        if self.loss > 0.0 and self._rng.random() < self.loss:
            self.dropped["tx"] += 1
            return False
        try:
            with self._send_lock:
                self._sock.sendto(data, addr)
            return True
        except OSError:
            return False

    def _send(self, strut: int, type_: str, message: dict[str, Any], dst: int | None = None, flags: int = 0,
              seq: int | None = None) -> tuple[Header, bool]:
        info = self.struts.get(strut)
        if info is None:
            raise LinkError(f"strut {strut} has not been discovered")
        h = self._next_header(type_, node_of(strut) if dst is None else dst, flags, seq)
        return h, self._sendto(encode(Frame(h, message), self.key, self.table), info.addr)

    def send_stream(self, struts: Iterable[int], type_: str, message: dict[str, Any]) -> None:
        """Send a stream message (no ACK) to each strut."""
        for s in struts:
            self._send(s, type_, message)

    # ------------------------------------------------------------------ commands
    def command(self, struts: Iterable[int], type_: str, message: dict[str, Any], timeout_s: float = 1.5,
                raise_on_nack: bool = True, watch: Callable[[], str | None] | None = None) -> dict[int, Frame]:
        """Send one command with ACK_REQ to `struts` (dst 15 when more than one) and wait for each
        one's ACK or NACK; see command_each. `watch()`, called between sends, may end the wait
        early: a text it returns is raised as LinkError (dispatch: a strut went silent)."""
        targets = sorted(set(struts))
        if not targets:
            return {}
        return self._command({s: message for s in targets}, type_, timeout_s, raise_on_nack,
                             shared_dst=ALL_STRUTS if len(targets) > 1 else None, watch=watch)

    def command_each(self, messages: dict[int, dict[str, Any]], type_: str, timeout_s: float = 1.5,
                     raise_on_nack: bool = True) -> dict[int, Frame]:
        """Send each strut its own `type_` command (message per strut) and wait for all answers."""
        return self._command(messages, type_, timeout_s, raise_on_nack, shared_dst=None)

    def command_when_free(self, struts: Iterable[int] | None, type_: str, message: dict[str, Any] | None = None,
                          messages: dict[int, dict[str, Any]] | None = None, busy_s: float = 0.5) -> None:
        """A command that a strut may refuse with BUSY for a moment after a primitive ended (it
        leaves RUNNING on its next control tick after the final STEP_ADVANCE): re-sent, as a new
        command, to the struts that said BUSY (only them) until `busy_s` has passed."""
        todo = dict(messages) if messages is not None else {s: dict(message or {}) for s in sorted(set(struts or []))}
        deadline = time.monotonic() + busy_s
        while True:
            if messages is not None or len(todo) == 1:
                answers = self.command_each(todo, type_, raise_on_nack=False)
            else:
                answers = self.command(sorted(todo), type_, next(iter(todo.values())), raise_on_nack=False)
            busy = []
            for s, f in sorted(answers.items()):
                if f.header.type != "NACK":
                    continue
                code = self._nack_name(f.message["error"])
                if code != "BUSY" or time.monotonic() > deadline:
                    raise CommandRejected(s, type_, code, f.message["detail"])
                busy.append(s)
            if not busy:
                return
            self._record("busy_retry", command=type_, struts=busy)
            todo = {s: todo[s] for s in busy}
            time.sleep(0.01)

    def _nack_name(self, err: int) -> str:
        return self.table.NackCode(err).name if err in self.table.NackCode._value2member_map_ else str(err)

    def _command(self, messages: dict[int, dict[str, Any]], type_: str, timeout_s: float, raise_on_nack: bool,
                 shared_dst: int | None, watch: Callable[[], str | None] | None = None) -> dict[int, Frame]:
        """Re-sent with RETRY to the struts still silent every retry_s. Returns the answer frame per
        strut. Raises LinkError naming the struts that never answered, CommandRejected on a NACK."""
        for s in messages:
            if s not in self.struts:
                raise LinkError(f"strut {s} has not been discovered")
        flags_req = self.table.flags["ACK_REQ"]
        seqs: dict[int, int] = {}
        shared_seq = None
        for s in sorted(messages):
            if shared_dst is None or shared_seq is None:
                shared_seq = self._shared.next_ids()[0]  # one seq per frame sent (its counter is unused)
            seqs[s] = shared_seq
        pend = _Pending(type_, seqs, set(messages), {}, threading.Event())
        with self._lock:
            self._pending.append(pend)
        deadline = time.monotonic() + timeout_s
        next_send = 0.0
        tries = 0
        t_first = time.monotonic()
        try:
            while True:
                with self._lock:
                    missing = sorted(pend.waiting)
                if not missing:
                    break
                why = watch() if watch is not None else None
                if why:
                    err = LinkError(why)
                    err.struts = missing
                    raise err
                if time.monotonic() >= deadline:
                    self._record("link_timeout", command=type_, struts=missing, tries=tries)
                    err = LinkError(f"strut {', '.join(map(str, missing))} did not acknowledge {type_} within "
                                    f"{timeout_s:.2f} s ({tries} tries)")
                    err.struts = missing
                    raise err
                now = time.monotonic()
                if now >= next_send:
                    flags = flags_req | (self.table.flags["RETRY"] if tries else 0)
                    for s in missing:
                        self._send(s, type_, messages[s], dst=shared_dst, flags=flags, seq=seqs[s])
                    tries += 1
                    next_send = now + self.retry_s
                # an answer wakes us early; the next re-send still waits for its time
                pend.event.wait(max(0.0, min(next_send, deadline, time.monotonic() + 0.01 if watch else deadline)
                                    - time.monotonic()))
                pend.event.clear()
        finally:
            with self._lock:
                self._pending.remove(pend)
        if tries == 1:
            self._rtts.append(time.monotonic() - t_first)
        self._record("command", type=type_, struts=sorted(messages), seq=seqs, tries=tries,
                     message={s: _loggable(m) for s, m in messages.items()} if shared_dst is None
                     else _loggable(next(iter(messages.values()))))
        if raise_on_nack:
            for s, f in sorted(pend.answers.items()):
                if f.header.type == "NACK":
                    raise CommandRejected(s, type_, self._nack_name(f.message["error"]), f.message["detail"])
        return pend.answers

    # ------------------------------------------------------------------ heartbeats
    def start_heartbeats(self) -> None:
        """Heartbeats to every discovered strut, from the heartbeat process (link.heartbeat)."""
        self._shared.enabled.set()

    def stop_heartbeats(self) -> None:
        self._shared.enabled.clear()

    @property
    def last_heartbeat_t(self) -> dict[int, float]:
        """Per strut: when its last heartbeat left the base (time.monotonic(), not dropped)."""
        return {s: self._shared.last_sent[s] for s in range(3) if self._shared.last_sent[s] > 0}

    @property
    def recent_rtt_s(self) -> float:
        """The longest round trip of the last 32 commands answered on their first send (0 before
        any): how long a frame and its answer may take on this link, jitter included."""
        return max(self._rtts, default=0.0)

    @property
    def heartbeats_dropped(self) -> int:
        return int(self._shared.dropped.value)

    # ------------------------------------------------------------------ receive
    def _rx_loop(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self._sock.recvfrom(512)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            if self.loss > 0.0 and self._rng.random() < self.loss:
                self.dropped["rx"] += 1
                continue
            try:
                self._receive(data, addr)
            except Exception as exc:  # noqa: BLE001 - the receive thread must survive one bad frame
                self._record("link_error", error=repr(exc), addr=list(addr))

    def _raw_src(self, data: bytes) -> int | None:
        if len(data) < HEADER_STRUCT.size:
            return None
        return HEADER_STRUCT.unpack_from(data)[3]

    def _receive(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            frame = decode(data, self.key, self.table, guard=self._guard)
        except ProtocolError as exc:
            src = self._raw_src(data)
            strut = strut_of(src) if src is not None and 1 <= src <= 3 else None
            if strut is not None:
                self.health.setdefault(strut, StrutHealth(strut)).rejected[exc.code] += 1
                if exc.code in ("TABLE_MISMATCH", "BAD_MAC", "BAD_VERSION"):
                    self.refusals[strut] = _refusal_text(strut, addr, exc.code)
            return
        h = frame.header
        if not 1 <= h.src <= 3 or h.dst not in (BASE_NODE, ALL_STRUTS):
            return
        strut = strut_of(h.src)
        health = self.health.setdefault(strut, StrutHealth(strut))
        health.frame(h.boot_id, h.counter)
        t = h.type
        known = self.struts.get(strut)
        rebooted = known is not None and h.boot_id != known.boot_id  # the replay guard let it in: newer
        if rebooted:
            self._on_reboot(strut, known, frame)
        if t == "HELLO":
            self._on_hello(strut, frame, addr, rebooted)
        elif t == "TELEMETRY":
            self._on_telemetry(strut, health, frame)
        elif t in ("ACK", "NACK"):
            self._on_answer(strut, frame)
        elif t in STRUT_COMMANDS:
            if h.flags & self.table.flags["ACK_REQ"] and strut in self.struts:
                self._send(strut, "ACK", {"acked_seq": h.seq, "acked_type": self.table.by_name[t].id})
            last = self._last_delivered_seq.get(strut)
            if last is None or 0 < ((h.seq - last) & 0xFFFF) < 0x8000:  # newer by serial arithmetic
                self._last_delivered_seq[strut] = h.seq
                if t == "FAULT":
                    health.fault_flags |= frame.message["fault_flags"]
                self._record("strut_" + t.lower(), strut=strut, message=_loggable(frame.message))
                self.events.put((strut, frame))
        elif t == "HEALTH":
            self._on_health(strut, health, frame)
        elif t == "LOG":
            self._record("strut_log", strut=strut, level=frame.message["level"], code=frame.message["code"],
                         text=frame.message["text"].decode("utf-8", "replace"))

    def _on_reboot(self, strut: int, known: StrutInfo, frame: Frame) -> None:
        old_boot = known.boot_id
        known.boot_id = frame.header.boot_id
        self._last_delivered_seq.pop(strut, None)
        self.reboots[strut] = self.reboots.get(strut, 0) + 1
        self._record("strut_reboot", strut=strut, old_boot_id=old_boot, boot_id=frame.header.boot_id,
                     seen_in=frame.header.type, count=self.reboots[strut])

    def _on_hello(self, strut: int, frame: Frame, addr: tuple[str, int], rebooted: bool = False) -> None:
        m = frame.message
        problems = []
        if m["strut_id"] != strut:
            problems.append(f"says strut_id {m['strut_id']} but sends as node {frame.header.src}")
        if m["proto_version"] != self.table.protocol_version:
            problems.append(f"protocol version {m['proto_version']}, ours is {self.table.protocol_version}")
        if m["table_hash"] != self.table.hash:
            problems.append(f"table hash 0x{m['table_hash']:08x}, ours is 0x{self.table.hash:08x} "
                            "(built from another messages.json)")
        if problems:
            self.refusals[strut] = f"strut {strut} at {addr[0]}:{addr[1]} refused: " + "; ".join(problems)
            return
        info = StrutInfo(strut, addr, f"{m['fw_major']}.{m['fw_minor']}.{m['fw_patch']}", m["proto_version"],
                         m["table_hash"], m["boot_id"], m["capabilities"])
        old = self.struts.get(strut)
        self.struts[strut] = info
        self._shared.set_address(strut, addr)
        self.refusals.pop(strut, None)
        if old is None or rebooted or old.boot_id != info.boot_id or old.addr != addr:
            self._last_delivered_seq.pop(strut, None)
            self._record("hello", strut=strut, addr=list(addr), fw=info.fw, boot_id=info.boot_id,
                         rebooted=rebooted)
        self._send(strut, "ACK", {"acked_seq": frame.header.seq, "acked_type": self.table.by_name["HELLO"].id})

    def _on_telemetry(self, strut: int, health: StrutHealth, frame: Frame) -> None:
        m = frame.message
        now = time.monotonic()
        state = m["state"]
        health.state = self.table.StrutState(state).name if state in self.table.StrutState._value2member_map_ \
            else str(state)
        health.fault_flags = m["fault_flags"]
        health.loop_max_us, health.loop_mean_us = m["loop_max_us"], m["loop_mean_us"]
        health.telemetry = m
        health.telemetry_rx_t = now
        health.telemetry_count += 1
        sent = self.last_heartbeat_t.get(strut)
        gap = now - sent if sent is not None else float("inf")
        if any(m["motor_cmd"]):
            health.motor_on_frames += 1
            health.max_motor_heartbeat_gap_s = max(health.max_motor_heartbeat_gap_s, min(gap, 1e6))
            if gap > self.heartbeat_limit_s:
                health.motor_without_heartbeat += 1
        if health.telemetry_t is None or now - health.telemetry_t >= self._telemetry_period:
            health.telemetry_t = now
            self._record("telemetry", strut=strut, **{**_loggable(m), "state": health.state})

    def _on_health(self, strut: int, health: StrutHealth, frame: Frame) -> None:
        """The strut's own counters (HEALTH, 1 Hz): kept, and logged with codec error names."""
        health.counters = self.strut_counters(frame.message)
        self._record("strut_health", strut=strut, **health.counters)

    def strut_counters(self, m: dict[str, Any]) -> dict[str, Any]:
        """A HEALTH message with its rx_errors array as {codec error name: count} (non-zero only)."""
        names = {c.value: c.name for c in self.table.CodecError}
        errors = {names.get(i, str(i)): n for i, n in enumerate(m["rx_errors"]) if i and n}
        return {**{k: v for k, v in m.items() if k != "rx_errors"}, "rx_errors": errors}

    def _on_answer(self, strut: int, frame: Frame) -> None:
        acked_type = self.table.by_id.get(frame.message["acked_type"])
        with self._lock:
            for p in self._pending:
                if strut in p.waiting and p.seqs.get(strut) == frame.message["acked_seq"] \
                        and acked_type is not None and p.type == acked_type.name:
                    p.waiting.discard(strut)
                    p.answers[strut] = frame
                    p.event.set()

    # ------------------------------------------------------------------ discovery
    def discover(self, struts: Iterable[int] = (0, 1, 2), timeout_s: float = 5.0) -> dict[int, StrutInfo]:
        """Wait until every strut in `struts` has said HELLO and passed the checks; LinkError otherwise.

        A strut whose frames fail the table tag, the MAC (wrong key) or the version is refused with
        a message naming it and the mismatch.
        """
        wanted = set(struts)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            refused = {s: r for s, r in self.refusals.items() if s in wanted}
            if refused:
                raise LinkError("; ".join(refused[s] for s in sorted(refused)))
            if wanted <= set(self.struts):
                self.start_heartbeats()
                return {s: self.struts[s] for s in sorted(wanted)}
            time.sleep(0.02)
        missing = sorted(wanted - set(self.struts))
        raise LinkError(f"strut {', '.join(map(str, missing))} not found within {timeout_s:.1f} s "
                        f"(no HELLO on UDP port {self.port})")

    def arm(self, struts: Iterable[int] | None = None, timeout_s: float = 3.0) -> None:
        """ARM the struts. A strut refuses ARM (NOT_ARMED) until it has seen heartbeats, so the
        refusal is retried until `timeout_s`; any other refusal is raised at once."""
        targets = sorted(self.struts if struts is None else struts)
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self.command(targets, "ARM", {})
                return
            except CommandRejected as exc:
                if exc.code != "NOT_ARMED" or time.monotonic() + 0.05 > deadline:
                    raise
                time.sleep(0.05)

    def estop(self, struts: Iterable[int] | None = None, reason: int = 0, timeout_s: float = 0.5) -> list[int]:
        """ESTOP every known strut (best effort; returns the struts that did not acknowledge)."""
        targets = sorted(self.struts if struts is None else struts)
        try:
            self.command(targets, "ESTOP", {"reason": reason}, timeout_s=timeout_s, raise_on_nack=False)
            return []
        except LinkError as exc:
            return list(getattr(exc, "struts", targets))
