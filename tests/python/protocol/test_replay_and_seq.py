"""Replay guard (SPEC section 4, decode step 9) and 16-bit serial-number arithmetic (section 5)."""
import pytest
from tensegrity_protocol import (
    Frame,
    Header,
    ProtocolError,
    ReplayGuard,
    decode,
    encode,
    seq_diff,
    seq_newer,
    seq_next,
)

KEY = bytes(range(32))


def hb(src=0, boot=10, counter=1, seq=1):
    return encode(Frame(Header("HEARTBEAT", src, 15, seq, 0, 0, boot, counter), {"base_time_ms": counter}), KEY)


def test_counter_must_increase_within_a_boot():
    g = ReplayGuard()
    assert g.check_and_update(1, 10, 5) is True  # first frame of a boot
    assert g.check_and_update(1, 10, 6) is False
    for counter in (6, 5, 0):
        with pytest.raises(ProtocolError) as err:
            g.check_and_update(1, 10, counter)
        assert err.value.code == "REPLAY" and "node 1" in err.value.message
    assert g.newest(1) == (10, 6), "a refused frame must not move the guard"


def test_a_new_boot_resets_the_counter_and_old_boots_are_refused():
    g = ReplayGuard()
    g.check_and_update(2, 10, 900)
    assert g.check_and_update(2, 11, 1) is True
    assert g.reboots == {2: 1}
    with pytest.raises(ProtocolError):
        g.check_and_update(2, 10, 901)


def test_sources_are_independent():
    g = ReplayGuard()
    g.check_and_update(1, 10, 100)
    g.check_and_update(2, 10, 1)  # strut 1's counter says nothing about strut 2
    assert g.sources() == [1, 2]
    assert g.would_accept(3, 0, 0) and not g.would_accept(1, 10, 100)
    g.forget(1)
    assert g.would_accept(1, 10, 100)


def test_decode_with_guard_refuses_a_replayed_datagram_and_keeps_counting():
    g = ReplayGuard()
    first, second = hb(counter=1), hb(counter=2)
    decode(first, KEY, guard=g)
    decode(second, KEY, guard=g)
    for replayed in (first, second):
        with pytest.raises(ProtocolError) as err:
            decode(replayed, KEY, guard=g)
        assert err.value.code == "REPLAY"
    decode(hb(counter=3), KEY, guard=g)
    decode(hb(boot=11, counter=1), KEY, guard=g)
    assert g.newest(0) == (11, 1)


def test_a_frame_with_a_bad_mac_does_not_advance_the_guard():
    g = ReplayGuard()
    forged = bytearray(hb(counter=4_000_000_000))
    forged[-1] ^= 1
    with pytest.raises(ProtocolError):
        decode(bytes(forged), KEY, guard=g)
    decode(hb(counter=1), KEY, guard=g)  # would be REPLAY if the forgery had counted


@pytest.mark.parametrize("a,b,newer", [
    (1, 0, True), (0, 1, False), (5, 5, False), (0, 65535, True), (65535, 0, False),
    (100, 65500, True), (32767, 0, True), (32768, 0, False), (0, 32769, True),
])
def test_seq_newer_wraps(a, b, newer):
    assert seq_newer(a, b) is newer


def test_seq_diff_and_next():
    assert seq_diff(0, 65535) == 1 and seq_diff(65535, 0) == -1
    assert seq_diff(3, 3) == 0
    assert seq_next(65535) == 0 and seq_next(7) == 8
    s = 65530
    for _ in range(20):
        n = seq_next(s)
        assert seq_newer(n, s) and seq_diff(n, s) == 1
        s = n
