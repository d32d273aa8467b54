"""End to end: three `strut-sil` processes on loopback UDP, driven by the base station's own link.

The base station is the real one (tensegrity_base.link.StrutLink on the session of link/session.py:
discovery, heartbeats, retries; dispatch.execute: the step-synchronisation rule of protocol/SPEC.md
section 7), not a second one written for this test. The struts are provisioned over the protocol
(CONFIG with the reference calibration, provision.push_calibration), armed, loaded with the
published forward roll (roll_100_100: RANGE 100 mm) and run through it, on a clean loopback and on
one with 5 % loss and 8 ms delay each way (strut-sil --loss / --delay-ms). Then the base station
dies in the middle of a move (its heartbeats stop without a DISARM) and the struts must stop their
motors within 500 ms of the last heartbeat. Real time on purpose: the struts' own clocks time it.
"""
from __future__ import annotations

import gc
import re
import secrets
import socket
import time

import pytest
from tensegrity_base.dispatch.execute import execute
from tensegrity_base.dispatch.load import CANONICAL_FACE, load_messages, n_steps
from tensegrity_base.link.keys import next_boot_id
from tensegrity_base.link.link import CommandRejected, StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration
from tensegrity_base.sil.launcher import StrutSilProcesses
from tensegrity_protocol import decode

pytestmark = pytest.mark.slow

#: Latest a strut may stop after the last heartbeat, as the strut itself reports it (FAULT
#: HEARTBEAT_LOST's value, ms). The timeout is 200 ms and the strut checks it every 5 ms tick; the
#: other 300 ms are for a strut-sil process descheduled just then on a loaded machine (two CPU-bound
#: loops beside the suite on 2 cores stall a process for tens of ms, now and then ~100 ms). What
#: this tests is that the struts stop on their own, within a fraction of a second, not the latency.
STOP_AFTER_HEARTBEAT_MS = 500

STEP_RE = re.compile(r"step_start exec=(\d+) prim=(\d+) step=(\d+) t_ms=(\d+)")
DONE_RE = re.compile(r"primitive_done exec=(\d+) prim=(\d+) t_ms=(\d+)")
ROLL = "roll_100_100"


# A clean loopback, and one that drops 5 % of the datagrams each way and delays them by 8 ms. No
# jitter: jitter reorders a sender's datagrams and the replay guard then drops the older one by
# design (SPEC section 4), which loses stream frames such as the LOG events this test reads.
LINKS = {"clean": [], "lossy": ["--loss", "0.05", "--delay-ms", "8", "--seed", "3"]}


class Records:
    """What the link records (its on_record), kept for the test."""

    def __init__(self) -> None:
        self.items: list[tuple[str, dict]] = []

    def __call__(self, kind: str, **fields) -> None:
        self.items.append((kind, fields))

    def of(self, kind: str) -> list[dict]:
        return [f for k, f in self.items if k == kind]


@pytest.fixture(params=sorted(LINKS))
def robot(request, tmp_path, strut_sil):
    key = secrets.token_bytes(32)
    key_file = tmp_path / "robot.key"
    key_file.write_text(key.hex() + "\n")
    rec = Records()
    link = StrutLink(key, next_boot_id(), on_record=rec)
    procs = StrutSilProcesses(strut_sil, key_file, link.port, tmp_path, {s: 0 for s in range(3)},
                              extra_args=LINKS[request.param],
                              args_for={s: ["--status-file", str(tmp_path / f"status{s}.txt")] for s in range(3)})
    procs.start()
    # The link heartbeats from a timer thread of this process every 20 ms, against the struts' 200 ms
    # timeout. A full collection of the garbage collector in a pytest process that has imported the
    # whole suite can hold the GIL for about that long, and did once in CI (both struts faulted
    # HEARTBEAT_LOST at 202 and 204 ms mid-roll). So no collection runs while the struts do: the
    # objects made so far are frozen out of the collector's reach and automatic collection is off
    # until the struts have stopped.
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield link, rec, procs, key, tmp_path, request.param
    finally:
        link.close()
        procs.stop()
        gc.enable()
        gc.unfreeze()


def test_three_struts_roll_in_lockstep_then_stop_when_base_dies(robot):
    link, rec, procs, key, tmp, kind = robot
    found = link.discover(timeout_s=10.0)
    assert sorted(found) == [0, 1, 2]

    # Unprovisioned calibration: ARM must be refused (FAULT_ACTIVE, detail CONFIG_INVALID).
    with pytest.raises(CommandRejected) as refused:
        link.arm()
    assert refused.value.code == "FAULT_ACTIVE"

    push_calibration(link, load_calibration(default_calibration_path()))
    link.arm()
    msgs = load_messages(0, ROLL, CANONICAL_FACE, step_timeout_s=6.0)
    link.command_each(msgs, "LOAD_PRIMITIVE")
    tolerances = {s: [st["tolerance_dmm"] for st in m["steps"]] for s, m in msgs.items()}

    # idle link traffic, for the record (the benchmark script prints it)
    time.sleep(1.0)
    res = execute(link, 0, n_steps(ROLL), exec_id=1, step_timeout_s=6.0, tolerances_dmm=tolerances)
    # LOOP_OVERRUN is a warning that stops nothing: a loaded 2-core CI machine may deschedule a
    # strut-sil process for more than two ticks (dispatch.execute keeps it as a warning)
    assert res.status == "done", f"{res.status}: {res.detail}"
    time.sleep(0.3)
    nsteps = n_steps(ROLL)

    # every strut ran every step; the steps began, and the primitive ended, within 20 ms across the
    # three struts (each strut's own estimate of the base clock, from its LOG events)
    starts: dict[int, dict[int, int]] = {}
    done: dict[int, int] = {}
    for e in rec.of("strut_log"):
        m = STEP_RE.match(e["text"])
        if m and int(m.group(1)) == 1:
            starts.setdefault(int(m.group(3)), {})[e["strut"]] = int(m.group(4))
        d = DONE_RE.match(e["text"])
        if d and int(d.group(1)) == 1:
            done[e["strut"]] = int(d.group(3))
    # LOG is a stream (never retried), so on the lossy link any LOG may be missing: with 5 % loss,
    # two of a step's three LOGs are lost about once in 140 steps, which made a ">= 2 loggers per
    # step" assertion fail about 2 % of CI runs. That every strut ran every step is checked below
    # from STEP_REACHED (a command, retried until ACKed); here the LOGs that did arrive must agree.
    # Step 0 starts at the EXECUTE's start time on each strut's synchronised clock, later steps at
    # the STEP_ADVANCE's start time (protocol version 2), so a lost STEP_ADVANCE no longer costs
    # that strut a 50 ms retry (SPEC sections 7-8).
    lossy = kind == "lossy"
    assert set(starts) <= set(range(nsteps))
    if not lossy:
        assert sorted(starts) == list(range(nsteps))
        assert all(len(by) == 3 for by in starts.values()), starts
        assert len(done) == 3, done
    compared = {k: v for k, v in starts.items() if len(v) >= 2}
    # all three steps logged by at most one strut each: about 4e-7 at 5 % loss
    assert compared, f"no step start was logged by two struts: {starts}"
    for step, by in compared.items():
        assert max(by.values()) - min(by.values()) <= 20, f"step {step} starts spread {by}"
    if len(done) >= 2:
        assert max(done.values()) - min(done.values()) <= 20, f"finish spread {done}"
    # every strut reported every step (commands: retried until ACKed, so none may be missing)
    for step in range(nsteps):
        assert {e["strut"] for e in rec.of("strut_step_reached")
                if e["message"]["exec_id"] == 1 and e["message"]["step"] == step} == {0, 1, 2}
    spreads = {k: max(v.values()) - min(v.values()) for k, v in compared.items()}
    finish = max(done.values()) - min(done.values()) if len(done) >= 2 else None
    print(f"\n[{kind}] step start spread ms {spreads}, finish spread ms {finish}")
    # the last shape was reached: every tendon within tolerance of the roll's final row
    for s in range(3):
        t = link.health[s].telemetry
        assert link.health[s].state == "HOLDING"
        assert all(abs(err) <= 60 for err in t["error_dmm"]), t

    # a long move, then the base station dies without a word
    targets = [1200] * 6
    link.command([0, 1, 2], "SET_TARGETS", {"targets_dmm": targets})
    time.sleep(0.4)
    moving = [link.health[s].telemetry["motor_cmd"] for s in range(3)]
    assert any(abs(c) > 300 for cmds in moving for c in cmds), moving
    port = link.port
    link.close()  # heartbeats stop at once, no DISARM: a crashed base station
    last_hb = max(link.last_heartbeat_t.values())

    # a passive listener on the base station's port sees what the struts do next
    listen = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listen.bind(("127.0.0.1", port))
    listen.settimeout(0.05)
    faults: dict[int, dict] = {}
    telemetry_after: dict[int, list] = {1: [], 2: [], 3: []}
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        try:
            data = listen.recv(512)
        except TimeoutError:
            continue
        try:
            f = decode(data, key)
        except Exception:  # noqa: BLE001 (anything undecodable is simply not counted)
            continue
        if f.header.type == "FAULT" and f.message["cause"] == 0:
            faults.setdefault(f.header.src, f.message)
        if f.header.type == "TELEMETRY" and time.monotonic() - last_hb > 0.3:
            telemetry_after[f.header.src].append(f.message)
    listen.close()
    assert set(faults) == {1, 2, 3}, f"HEARTBEAT_LOST from {sorted(faults)} only"
    print(f"heartbeat age at the stop, ms: { {s - 1: fm['value'] for s, fm in sorted(faults.items())} }")
    for src, fm in faults.items():
        assert fm["value"] <= STOP_AFTER_HEARTBEAT_MS, \
            f"strut {src - 1} stopped {fm['value']} ms after the last heartbeat"
    for src, tel in telemetry_after.items():
        assert tel, f"no telemetry from strut {src - 1} after the stop"
        assert all(t["state"] == 0 and t["motor_cmd"] == [0, 0] for t in tel), tel[-1]
        assert all(t["fault_flags"] & 1 for t in tel)  # HEARTBEAT_LOST reported
    # and nothing odd on the wire: no bad MACs, no replays
    for s in range(3):
        assert procs.alive(s), "a strut-sil process died"
    procs.stop()
    for i in range(3):
        status = (tmp / f"status{i}.txt").read_text()
        assert "rx_bad_mac 0" in status, status
        assert "rx_replay 0" in status, status
