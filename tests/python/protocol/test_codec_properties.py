"""Property tests of the codec: round trips of every message type, and hostile bytes that may only
ever raise ProtocolError and never yield a frame whose MAC is wrong (SPEC section 13 invariants)."""
import hashlib
import json
import struct
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tensegrity_protocol import Frame, ProtocolError, ReplayGuard, decode, default_table, encode, shortest_f32
from tensegrity_protocol.table import OVERHEAD_BYTES

from .strategies import frames, frames_of

T = default_table()
KEY = bytes(range(32))
ROOT = Path(__file__).resolve().parents[3]
VALID = [bytes.fromhex(v["hex"]) for v in
         json.loads((ROOT / "protocol" / "vectors" / "vectors.json").read_text())["valid"]]
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def mac_ok(data: bytes) -> bool:
    body = data[:-8]
    return hashlib.blake2s(T.hash.to_bytes(4, "little") + body, digest_size=8, key=KEY).digest() == data[-8:]


@pytest.mark.parametrize("name", [m.name for m in T.messages])
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_round_trip_of_every_type(name, data):
    frame = data.draw(frames_of(name))
    wire = encode(frame, KEY)
    assert len(wire) == OVERHEAD_BYTES + wire[13] <= T.max_frame_bytes
    back = decode(wire, KEY)
    assert back.header == frame.header
    assert back.to_json() == frame.to_json()
    assert encode(Frame.from_json(json.loads(json.dumps(back.to_json()))), KEY) == wire


@FAST
@given(st.binary(max_size=300))
def test_random_bytes_only_raise_protocol_error(data):
    try:
        decode(data, KEY)
    except ProtocolError as exc:
        assert exc.code in T.CodecError.__members__
    else:
        assert mac_ok(data)


@FAST
@given(st.sampled_from(VALID), st.binary(min_size=0, max_size=240))
def test_random_payload_behind_a_good_header_only_raises_protocol_error(frame, tail):
    data = frame[:22] + tail
    try:
        decode(data, KEY)
    except ProtocolError:
        pass
    else:
        assert mac_ok(data)


@st.composite
def mutated(draw):
    wire = bytearray(draw(st.sampled_from(VALID)))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "set", "insert", "delete"]))
        i = draw(st.integers(0, len(wire)))
        if op == "insert":
            wire.insert(i, draw(st.integers(0, 255)))
        elif wire and i < len(wire):
            if op == "flip":
                wire[i] ^= 1 << draw(st.integers(0, 7))
            elif op == "set":
                wire[i] = draw(st.integers(0, 255))
            else:
                del wire[i]
    return bytes(wire)


@settings(max_examples=300, deadline=None)
@given(mutated())
def test_mutations_never_decode_with_a_wrong_mac(data):
    guard = ReplayGuard()
    try:
        frame = decode(data, KEY, guard=guard)
    except ProtocolError as exc:
        assert exc.code in T.CodecError.__members__
        assert guard.sources() == [], "a failed frame changed the guard"
    else:
        assert mac_ok(data) and data in VALID
        assert guard.newest(frame.header.src) == (frame.header.boot_id, frame.header.counter)


@pytest.mark.parametrize("i", range(len(VALID)))
def test_every_truncation_is_truncated(i):
    wire = VALID[i]
    for cut in range(len(wire)):
        with pytest.raises(ProtocolError) as err:
            decode(wire[:cut], KEY)
        assert err.value.code == "TRUNCATED", f"cut at {cut} of {len(wire)}"


def test_decode_accepts_bytearray_and_memoryview():
    assert decode(bytearray(VALID[0]), KEY).header == decode(memoryview(VALID[0]), KEY).header


@pytest.mark.parametrize("change,where", [
    (lambda f: f.message.update(state=256), "message (TELEMETRY).state"),
    (lambda f: f.message.update(motor_cmd=[1, 2, 3]), "message (TELEMETRY).motor_cmd"),
    (lambda f: f.message.update(motor_cmd=[1, -40000]), "message (TELEMETRY).motor_cmd[1]"),
    (lambda f: f.message.pop("step"), "message (TELEMETRY).step: missing"),
    (lambda f: f.message.update(stpe=1), "unknown field 'stpe'"),
    (lambda f: setattr(f.header, "seq", 70000), "header.seq"),
    (lambda f: setattr(f.header, "flags", 8), "header.flags"),
])
def test_encode_names_the_bad_value(change, where):
    frame = decode(VALID[2], KEY)
    assert frame.header.type == "TELEMETRY"
    change(frame)
    with pytest.raises(ProtocolError) as err:
        encode(frame, KEY)
    assert err.value.code == "BAD_FIELD" and where in err.value.message


def test_encode_rejects_too_many_records_and_unknown_types():
    frame = Frame.from_json({"header": {"type": "LOG"}, "message": {"level": 0, "code": 0, "text": ""}})
    frame.message["text"] = b"x" * 65
    with pytest.raises(ProtocolError) as err:
        encode(frame, KEY)
    assert err.value.code == "BAD_FIELD" and "text" in err.value.message
    with pytest.raises(ProtocolError) as err:
        Frame.from_json({"header": {"type": "TELEPORT"}, "message": {}})
    assert err.value.code == "UNKNOWN_TYPE" and "TELEPORT" in err.value.message


@FAST
@given(frames)
def test_json_round_trip_is_stable(frame):
    obj = frame.to_json()
    assert Frame.from_json(json.loads(json.dumps(obj))).to_json() == obj


@pytest.mark.parametrize("value,text", [(0.5, "0.5"), (-3.0, "-3.0"), (0.07, "0.07"), (1 / 3, "0.33333334"),
                                        (1e-45, "1e-45"), (0.0, "0.0")])
def test_f32_prints_as_the_shortest_decimal(value, text):
    assert repr(shortest_f32(struct.unpack("<f", struct.pack("<f", value))[0])) == text


def test_regression_shortest_f32_near_flt_max_does_not_overflow():
    """Found by the round-trip property: 3.4025e38 rounded to 4 digits exceeds FLT_MAX."""
    flt_max = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]
    for v in (flt_max, 3.4025001647762064e38, -flt_max):
        out = shortest_f32(v)
        assert struct.pack("<f", out) == struct.pack("<f", v)
