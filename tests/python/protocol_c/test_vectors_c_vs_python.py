"""Every golden vector through the C command line `tg-proto`, against the Python codec.

valid:   `tg-proto decode` prints what the Python codec decodes (floats compared as f32) and what
         the vector records; `tg-proto encode` of the vector's FRAME_JSON prints the vector's hex.
invalid: `tg-proto decode` exits 1 with `error: <CODE>:` where CODE is the vector's error and the
         Python codec's; a REPLAY vector is valid on its own (the CLI has no replay history), so both
         codecs decode it alike (the C replay guard runs these in tests/firmware/test_protocol_vectors).
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from tensegrity_protocol import ProtocolError, decode

VECTORS = json.loads((Path(__file__).resolve().parents[3] / "protocol" / "vectors" / "vectors.json").read_text())


@pytest.mark.parametrize("vec", VECTORS["valid"], ids=[v["name"] for v in VECTORS["valid"]])
def test_valid_vector_decodes_like_python_and_encodes_byte_exact(vec, tg_proto, key, same_json):
    r = tg_proto.decode(vec["hex"])
    assert r.rc == 0, r.err
    assert r.out.count("\n") == 1, "decode prints one line"
    c_json = json.loads(r.out)
    py_json = decode(bytes.fromhex(vec["hex"]), key).to_json()
    assert same_json(c_json, py_json) is None, same_json(c_json, py_json)
    assert same_json(c_json, vec["frame"]) is None, same_json(c_json, vec["frame"])
    e = tg_proto.encode(vec["frame"])
    assert e.rc == 0, e.err
    assert e.out.strip() == vec["hex"]


@pytest.mark.parametrize("vec", VECTORS["invalid"], ids=[v["name"] for v in VECTORS["invalid"]])
def test_invalid_vector_fails_with_the_same_code(vec, tg_proto, key, same_json):
    data = bytes.fromhex(vec["hex"])
    table_hash = vec.get("receiver_table_hash")
    r = tg_proto.decode(vec["hex"], table_hash=table_hash)
    if vec.get("preceded_by"):
        assert vec["error"] == "REPLAY"
        assert r.rc == 0, r.err
        assert same_json(json.loads(r.out), decode(data, key).to_json()) is None
        return
    with pytest.raises(ProtocolError) as py_err:
        decode(data, key, table_hash=table_hash)
    assert py_err.value.code == vec["error"]
    assert r.rc == 1, (r.out, r.err)
    assert r.out == ""
    assert r.code == vec["error"], r.err
    assert len(r.err.strip()) > len(f"error: {vec['error']}: "), "plain words follow the code"
