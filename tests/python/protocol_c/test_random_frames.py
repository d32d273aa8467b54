"""Random frames made by the Python codec decode identically in C, and C encodes them identically.

Frames are drawn from protocol/messages.json with a seeded generator (so a failure reproduces):
every message type, variable fields empty, full and in between, integers over their whole range,
f32 from random bit patterns (subnormals, -0.0, infinities and NaN included). Then corrupted
datagrams (cut, extended, bit-flipped, header bytes changed, half of them re-signed with a correct
MAC so the later decode steps are reached) must fail with the same code in both codecs, or decode
to the same frame.
"""
from __future__ import annotations

import json
import math
import random
import struct

import pytest
from tensegrity_protocol import Frame, ProtocolError, compute_mac, decode, encode

RANGES = {"u8": (0, 0xFF), "i8": (-0x80, 0x7F), "u16": (0, 0xFFFF), "i16": (-0x8000, 0x7FFF),
          "u32": (0, 0xFFFFFFFF), "i32": (-0x80000000, 0x7FFFFFFF)}
FRAMES_PER_TYPE = 6
CORRUPTIONS = 160


def rand_scalar(rng: random.Random, typ: str):
    if typ == "f32":
        special = [0.0, -0.0, 1.5, -3.25, math.inf, -math.inf, math.nan, 1e-45, 3.4028234663852886e38]
        if rng.random() < 0.25:
            return rng.choice(special)
        x = struct.unpack("<f", rng.getrandbits(32).to_bytes(4, "little"))[0]
        return x
    lo, hi = RANGES[typ]
    return rng.choice([lo, hi, rng.randint(lo, hi)])


def rand_fields(rng: random.Random, fields: list[dict], fill: str) -> dict:
    out: dict = {}
    for f in fields:
        if f["type"] == "struct":
            n = {"empty": 0, "full": f["max"]}.get(fill, rng.randint(0, f["max"]))
            out[f["name"]] = [rand_fields(rng, f["of"], fill) for _ in range(n)]
        elif f["type"] == "bytes":
            n = {"empty": 0, "full": f["max"]}.get(fill, rng.randint(0, f["max"]))
            out[f["name"]] = bytes(rng.getrandbits(8) for _ in range(n)).hex()
        elif "count" in f:
            out[f["name"]] = [rand_scalar(rng, f["type"]) for _ in range(f["count"])]
        else:
            out[f["name"]] = rand_scalar(rng, f["type"])
    return out


def rand_frame_json(rng: random.Random, msg: dict, fill: str) -> dict:
    header = {"type": msg["name"], "src": rng.randint(0, 255), "dst": rng.randint(0, 255),
              "seq": rng.randint(0, 0xFFFF), "ack_seq": rng.randint(0, 0xFFFF), "flags": rng.randint(0, 7),
              "boot_id": rng.randint(0, 0xFFFFFFFF), "counter": rng.randint(0, 0xFFFFFFFF)}
    return {"header": header, "message": rand_fields(rng, msg["fields"], fill)}


def _frames(table: dict, seed: int) -> list[dict]:
    rng = random.Random(seed)
    out = []
    for msg in table["messages"]:
        for i in range(FRAMES_PER_TYPE):
            out.append(rand_frame_json(rng, msg, ["empty", "full"][i] if i < 2 else "random"))
    return out


def test_random_python_frames_decode_and_encode_identically_in_c(table, tg_proto, key, same_json):
    frames = _frames(table, seed=20261213)
    assert {f["header"]["type"] for f in frames} == {m["name"] for m in table["messages"]}
    for fj in frames:
        # NaN does not survive json.dumps -> loads comparisons, but does survive the codecs
        wire = encode(Frame.from_json(json.loads(json.dumps(fj))), key)
        r = tg_proto.decode(wire.hex())
        assert r.rc == 0, (fj, r.err)
        diff = same_json(json.loads(r.out), decode(wire, key).to_json())
        assert diff is None, (fj["header"]["type"], diff)
        e = tg_proto.encode(fj)
        assert e.rc == 0, (fj, e.err)
        assert e.out.strip() == wire.hex(), fj["header"]["type"]


SPECIAL_F32 = [0.0, -0.0, 1.0, -3.25, 0.1, 1e-45, 1.1754942e-38, 3.4028234663852886e38, -3.4028234663852886e38,
               16777217.0, 1e20, math.inf, -math.inf, math.nan]


def test_special_floats_survive_both_ways(tg_proto, key, same_json):
    """-0.0 keeps its sign, subnormals, FLT_MAX, infinities and NaN print and read back as the same f32."""
    entries = [{"param": 1, "index": i, "value": v} for i, v in enumerate(SPECIAL_F32)]
    fj = {"header": {"type": "CONFIG", "src": 0, "dst": 1, "seq": 1, "ack_seq": 0, "flags": 0, "boot_id": 1,
                     "counter": 1}, "message": {"op": 0, "entries": entries}}
    wire = encode(Frame.from_json(fj), key)
    r = tg_proto.decode(wire.hex())
    assert r.rc == 0, r.err
    got = [e["value"] for e in json.loads(r.out)["message"]["entries"]]
    for want, v in zip(SPECIAL_F32, got, strict=True):
        assert isinstance(v, float), (want, v)
        assert (math.isnan(want) and math.isnan(v)) or struct.pack("<f", want) == struct.pack("<f", v), (want, v)
    assert same_json(json.loads(r.out), decode(wire, key).to_json()) is None
    e = tg_proto.encode(json.loads(r.out))  # what C printed, read back by C
    assert e.out.strip() == wire.hex()


def _corrupt(rng: random.Random, wire: bytes, key: bytes, table_hash: int) -> bytes:
    b = bytearray(wire)
    kind = rng.randrange(5)
    if kind == 0:
        b = b[:rng.randrange(len(b))]
    elif kind == 1:
        b += bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 4)))
    elif kind == 2:
        i = rng.randrange(len(b))
        b[i] ^= 1 << rng.randrange(8)
    elif kind == 3:  # a header byte: type, flags, payload_len, magic, version, table_tag
        i = rng.choice([0, 1, 2, 3, 6, 7, 12, 13, 13, 13])
        b[i] = rng.getrandbits(8)
    else:  # the count / length byte of a variable field, or any payload byte
        if len(b) > 30:
            b[rng.randrange(22, len(b) - 8)] = rng.getrandbits(8)
    if len(b) >= 30 and rng.random() < 0.5:
        b[-8:] = compute_mac(key, table_hash, bytes(b[:-8]))  # re-sign: reach steps 7 and 8
    return bytes(b)


def _py_decode(data: bytes, key: bytes):
    try:
        return "OK", decode(data, key).to_json()
    except ProtocolError as exc:
        return exc.code, None


@pytest.mark.parametrize("seed", [1, 2])
def test_corrupted_datagrams_fail_alike(table, tg_proto, key, same_json, seed):
    from tensegrity_protocol import default_table

    th = default_table().hash
    rng = random.Random(seed)
    frames = _frames(table, seed=seed)
    codes = set()
    for _ in range(CORRUPTIONS // 2):
        fj = rng.choice(frames)
        wire = encode(Frame.from_json(fj), key)
        data = _corrupt(rng, wire, key, th)
        py_code, py_json = _py_decode(data, key)
        r = tg_proto.decode(data.hex())
        c_code = "OK" if r.rc == 0 else r.code
        assert c_code == py_code, (data.hex(), r.err)
        if py_json is not None:
            assert same_json(json.loads(r.out), py_json) is None
        codes.add(py_code)
    # the corruptions reach most decode steps, so the agreement above means something
    assert {"TRUNCATED", "LENGTH_MISMATCH", "BAD_MAC"} <= codes, codes
    assert len(codes) >= 5, codes
