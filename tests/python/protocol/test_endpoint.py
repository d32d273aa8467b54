"""The link-layer session (SPEC section 8) between a base and three struts over a lossy fake link."""
from tensegrity_protocol import ProtocolError
from tensegrity_protocol.endpoint import ALL_STRUTS, Endpoint

KEY = bytes(range(32))


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def make(clock):
    base = Endpoint(0, KEY, boot_id=1000, clock=clock, max_retries=3)
    struts = {n: Endpoint(n, KEY, boot_id=7, clock=clock) for n in (1, 2, 3)}
    return base, struts


def deliver(datagrams, nodes, drop=lambda dst, wire: False):
    """Hand each (dst, wire) to its node(s); returns {node: [Received]}."""
    got = {}
    for dst, wire in datagrams:
        for n in ([1, 2, 3] if dst == ALL_STRUTS else [dst]):
            if n in nodes and not drop(n, wire):
                got.setdefault(n, []).append(nodes[n].receive(wire))
    return got


def test_command_is_acked_once_and_completes():
    clock = Clock()
    base, struts = make(clock)
    out = base.send(2, "ARM", {})
    got = deliver(out, struts)[2][0]
    assert got.frame.header.type == "ARM" and got.frame.header.flags & 1 and got.new_boot
    ack = struts[2].reply(got.frame)
    res = deliver(ack, {0: base})[0][0]
    assert [o.result for o in res.outcomes] == ["ACK"] and base.pending() == []
    clock.t = 1.0
    assert base.poll() == ([], [])


def test_lost_ack_causes_a_retry_with_same_seq_that_is_suppressed_and_reacked():
    clock = Clock()
    base, struts = make(clock)
    (dst, first), = base.send(1, "LOAD_PRIMITIVE", {"primitive_id": 3, "flags": 0, "steps": []})
    got = struts[1].receive(first)
    struts[1].reply(got.frame)  # this ACK is lost
    clock.t = 0.049
    assert base.poll()[0] == [], "no retry before 50 ms"
    clock.t = 0.050
    (retries, _) = base.poll()
    (_, retry), = retries
    assert retry != first
    dup = struts[1].receive(retry)
    assert dup.duplicate and dup.frame is None, "the application must not see the command twice"
    assert dup.replies, "a duplicate is re-ACKed"
    res = base.receive(dup.replies[0][1])
    assert res.outcomes[0].result == "ACK"
    assert struts[1].guard.newest(0) == (1000, 2), "the retry carried a new counter"


def test_retries_give_up_after_max_retries_and_report_timeout():
    clock = Clock()
    base, _ = make(clock)
    base.send(3, "DISARM", {})
    sent = 1
    outcomes = []
    for step in range(1, 20):
        clock.t = 0.05 * step
        out, done = base.poll()
        sent += len(out)
        outcomes += done
    assert sent == 1 + 3
    assert [(o.dst, o.result) for o in outcomes] == [(3, "TIMEOUT")]


def test_broadcast_waits_for_every_strut_and_retries_only_until_all_answered():
    clock = Clock()
    base, struts = make(clock)
    out = base.send(ALL_STRUTS, "STEP_ADVANCE", {"exec_id": 1, "primitive_id": 2, "step": 1, "start_time_ms": 0})
    got = deliver(out, struts, drop=lambda n, w: n == 3)
    for n in (1, 2):
        res = deliver(struts[n].reply(got[n][0].frame), {0: base})[0][0]
        assert res.outcomes == []
    clock.t = 0.05
    retries, _ = base.poll()
    got = deliver(retries, struts)
    assert got[1][0].duplicate and got[2][0].duplicate and not got[3][0].duplicate
    res = deliver(struts[3].reply(got[3][0].frame), {0: base})[0][0]
    assert res.outcomes[0].result == "ACK" and sorted(res.outcomes[0].by) == [1, 2, 3]


def test_nack_ends_the_command_with_its_code():
    clock = Clock()
    base, struts = make(clock)
    got = deliver(base.send(1, "EXECUTE", {"primitive_id": 9, "exec_id": 4, "start_time_ms": 0}), struts)[1][0]
    nack = struts[1].reply(got.frame, "NACK", error=1)
    res = base.receive(nack[0][1])
    assert res.outcomes[0].result == "NACK" and res.outcomes[0].nack.message["error"] == 1


def test_replayed_and_forged_datagrams_are_counted_and_dropped():
    clock = Clock()
    base, struts = make(clock)
    (_, wire), = base.send(1, "HEARTBEAT", {"base_time_ms": 1})
    assert struts[1].receive(wire).frame is not None
    assert struts[1].receive(wire).error == "REPLAY"
    assert struts[1].receive(wire[:-1] + bytes([wire[-1] ^ 1])).error == "BAD_MAC"
    assert struts[1].errors == {"REPLAY": 1, "BAD_MAC": 1}


def test_a_rebooted_base_is_reported_as_a_new_boot():
    clock = Clock()
    base, struts = make(clock)
    deliver(base.send(1, "HEARTBEAT", {"base_time_ms": 1}), struts)
    restarted = Endpoint(0, KEY, boot_id=1001, clock=clock)
    res = deliver(restarted.send(1, "HEARTBEAT", {"base_time_ms": 2}), struts)[1][0]
    assert res.new_boot and res.frame.header.seq == 1
    try:
        Endpoint(0, KEY, boot_id=1).send(1, "NOT_A_MESSAGE", {})
    except ProtocolError as exc:
        assert exc.code == "UNKNOWN_TYPE"
    else:
        raise AssertionError("unknown message type accepted")


def test_ack_seq_reports_the_highest_seq_received():
    clock = Clock()
    base, struts = make(clock)
    for _ in range(3):
        deliver(base.send(2, "HEARTBEAT", {"base_time_ms": 0}), struts)
    (_, wire), = struts[2].send(0, "LOG", {"level": 1, "code": 0, "text": b"hi"})
    frame = base.receive(wire).frame
    assert frame.header.flags & 4 and frame.header.ack_seq == 3
