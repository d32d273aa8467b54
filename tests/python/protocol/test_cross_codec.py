"""The two codecs agree: random frames of every type encoded by the Python codec decode identically
with the C tool `tg-proto`, and the C tool's bytes decode identically in Python. Needs the host
build (scripts/test.sh builds it before pytest); skipped with a reason when it is absent."""
import json
import math
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tensegrity_protocol import Frame, ProtocolError, decode, encode

from .strategies import frames

ROOT = Path(__file__).resolve().parents[3]
TG_PROTO = ROOT / "build" / "host" / "protocol" / "c" / "tg-proto"
KEY = bytes(range(32))
pytestmark = pytest.mark.skipif(not TG_PROTO.is_file(), reason=f"{TG_PROTO} not built (run the CMake host build)")


def c_tool(*args, stdin=""):
    return subprocess.run([str(TG_PROTO), *args, "--key-hex", KEY.hex()], input=stdin, capture_output=True,
                          text=True, timeout=10)


def same(a, b):
    """Equal JSON values, floats compared as binary32 (C prints %.9g)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-7, abs_tol=0.0) or (a == 0 and b == 0)
    return a == b


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames)
def test_python_frames_decode_the_same_in_c_and_back(frame):
    wire = encode(frame, KEY)
    r = c_tool("decode", wire.hex())
    assert r.returncode == 0, r.stderr
    assert same(frame.to_json(), json.loads(r.stdout))
    e = c_tool("encode", "-", stdin=json.dumps(frame.to_json()))
    assert e.returncode == 0, e.stderr
    assert e.stdout.strip() == wire.hex()


@settings(max_examples=60, deadline=None)
@given(frames, st.integers(0, 255), st.integers(0, 7))
def test_corrupted_frames_get_the_same_error_code(frame, where, bit):
    wire = bytearray(encode(frame, KEY))
    wire[where % len(wire)] ^= 1 << bit
    try:
        decode(bytes(wire), KEY)
        expected = None
    except ProtocolError as exc:
        expected = exc.code
    r = c_tool("decode", bytes(wire).hex())
    assert expected is not None and r.returncode == 1
    assert r.stderr.startswith(f"error: {expected}: "), r.stderr


def test_frame_round_trip_parses_in_python():
    vec = {"header": {"type": "CONFIG", "src": 0, "dst": 1, "seq": 3, "ack_seq": 0, "flags": 1, "boot_id": 2,
                      "counter": 9}, "message": {"op": 0, "entries": [{"param": 1, "index": 0, "value": 0.07}]}}
    e = c_tool("encode", "-", stdin=json.dumps(vec))
    assert e.returncode == 0, e.stderr
    back = decode(bytes.fromhex(e.stdout.strip()), KEY)
    assert back.to_json()["message"]["entries"][0]["value"] == 0.07
    assert encode(Frame.from_json(vec), KEY).hex() == e.stdout.strip()
