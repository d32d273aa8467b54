#!/usr/bin/env python3
"""Generate protocol/vectors/vectors.json, the golden vectors every codec is tested against.

The valid frames are encoded by the Python codec from fixed values (fixed boot ids, counters and
field values, so the output is byte-for-byte repeatable); the invalid ones are valid frames with
one defect each, and name the error a receiver must report (SPEC section 2). The LOAD_PRIMITIVE
vectors carry the published `cw` gait of base_station/tensegrity_base/data/reference/robot_3bar.json (4 steps, the longest
published gait) converted to this strut's tendon targets in 0.1 mm.

    python protocol/tools/make_vectors.py            # rewrite the file
    python protocol/tools/make_vectors.py --check    # exit 1 if the committed file is stale
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path
from typing import Any

from tensegrity_protocol.codec import compute_mac, encode, encode_payload, encode_raw
from tensegrity_protocol.frame import Frame, Header, frame_to_json
from tensegrity_protocol.table import HEADER_BYTES, default_table

REPO = Path(__file__).resolve().parents[2]
OUT = REPO / "protocol" / "vectors" / "vectors.json"
REFERENCE = REPO / "base_station" / "tensegrity_base" / "data" / "reference"
KEY = bytes(range(32))
OTHER_KEY = bytes(range(0xFF, 0xDF, -1))
ACK_REQ, RETRY, ACK_VALID = 1, 2, 4
BASE_BOOT, STRUT_BOOT = 1700000000, 42


def published_gait_steps(gait: str, strut: int) -> list[dict[str, int]]:
    """The records of a LOAD_PRIMITIVE for `strut` from a published normalised gait.

    L_mm = 100 + pos * RANGE (RANGE = 100 mm for turns, robot_3bar.json
    tendon_controller_as_published), in 0.1 mm, for the strut's two motors (strut_of_motor).
    """
    robot = json.loads((REFERENCE / "robot_3bar.json").read_text())
    rows = robot["gaits_normalised"][gait]
    motors = robot["motors"]["strut_of_motor"][str(strut)]
    return [{"target_dmm": [round(10 * (100 + row[m] * 100)) for m in motors], "tolerance_dmm": 150,
             "timeout_ms": 8000} for row in rows]


def valid_frames() -> list[tuple[str, Frame]]:
    """(name, frame) for every message type, plus edge cases (limits, flags, wrap-around)."""
    def h(typ: str, src: int, dst: int, seq: int, counter: int, flags: int = 0, ack_seq: int = 0,
          boot: int | None = None) -> Header:
        return Header(typ, src, dst, seq, ack_seq, flags, (BASE_BOOT if src == 0 else STRUT_BOOT)
                      if boot is None else boot, counter)

    cw = published_gait_steps("cw", 0)
    telemetry = {"time_ms": 123456, "state": 3, "primitive_id": 2, "step": 1, "length_dmm": [1500, 1623, 2987],
                 "raw_counts": [612, 598, 701], "motor_cmd": [-700, 455], "error_dmm": [-12, 37],
                 "fault_flags": 0, "loop_max_us": 912, "loop_mean_us": 401, "battery_dv": 78}
    return [
        ("HELLO from strut 1", Frame(h("HELLO", 2, 0, 1, 1), {
            "strut_id": 1, "fw_major": 0, "fw_minor": 3, "fw_patch": 1, "proto_version": 1,
            "table_hash": default_table().hash, "boot_id": STRUT_BOOT, "capabilities": 5})),
        ("HEARTBEAT broadcast", Frame(h("HEARTBEAT", 0, 15, 100, 900), {"base_time_ms": 4000000000})),
        ("TELEMETRY from strut 0", Frame(h("TELEMETRY", 1, 0, 7, 12), telemetry)),
        ("TELEMETRY with ACK_VALID and extreme values", Frame(h("TELEMETRY", 3, 0, 65535, 4294967295, ACK_VALID, 513), {
            "time_ms": 4294967295, "state": 5, "primitive_id": 255, "step": 255, "length_dmm": [0, 65535, 1],
            "raw_counts": [0, 1023, 65535], "motor_cmd": [-32768, 32767], "error_dmm": [32767, -32768],
            "fault_flags": 0x3FFF, "loop_max_us": 65535, "loop_mean_us": 0, "battery_dv": 255})),
        ("ARM with ACK_REQ", Frame(h("ARM", 0, 1, 10, 20, ACK_REQ), {})),
        ("ARM retry (same seq, RETRY, new counter)", Frame(h("ARM", 0, 1, 10, 21, ACK_REQ | RETRY), {})),
        ("DISARM broadcast", Frame(h("DISARM", 0, 15, 11, 22, ACK_REQ), {})),
        ("ESTOP broadcast", Frame(h("ESTOP", 0, 15, 12, 23, ACK_REQ), {"reason": 2})),
        ("SET_TARGETS", Frame(h("SET_TARGETS", 0, 15, 13, 24, ACK_REQ), {
            "targets_dmm": [2000, 2200, 1000, 65535, 2400, 1500]})),
        ("LOAD_PRIMITIVE cw gait, 4 steps, strut 0", Frame(h("LOAD_PRIMITIVE", 0, 1, 14, 25, ACK_REQ), {
            "primitive_id": 10, "flags": 0, "steps": cw})),
        ("LOAD_PRIMITIVE with no steps", Frame(h("LOAD_PRIMITIVE", 0, 2, 15, 26, ACK_REQ), {
            "primitive_id": 0, "flags": 0, "steps": []})),
        ("LOAD_PRIMITIVE with 16 steps (maximum)", Frame(h("LOAD_PRIMITIVE", 0, 3, 16, 27, ACK_REQ), {
            "primitive_id": 254, "flags": 0, "steps": [
                {"target_dmm": [1000 + 10 * i, 2400 - 10 * i], "tolerance_dmm": 50 + i, "timeout_ms": 500 * i}
                for i in range(16)]})),
        ("EXECUTE broadcast", Frame(h("EXECUTE", 0, 15, 17, 28, ACK_REQ), {
            "primitive_id": 10, "exec_id": 301, "start_time_ms": 125000})),
        ("STEP_REACHED from strut 2", Frame(h("STEP_REACHED", 3, 0, 40, 77, ACK_REQ), {
            "exec_id": 301, "primitive_id": 10, "step": 2, "status": 0, "error_dmm": [-4, 9]})),
        ("STEP_REACHED timed out", Frame(h("STEP_REACHED", 2, 0, 41, 78, ACK_REQ | ACK_VALID, 17), {
            "exec_id": 301, "primitive_id": 10, "step": 3, "status": 1, "error_dmm": [-250, 180]})),
        ("STEP_ADVANCE broadcast", Frame(h("STEP_ADVANCE", 0, 15, 18, 29, ACK_REQ), {
            "exec_id": 301, "primitive_id": 10, "step": 3, "start_time_ms": 123456})),
        ("CONFIG set", Frame(h("CONFIG", 0, 1, 19, 30, ACK_REQ), {"op": 0, "entries": [
            {"param": 1, "index": 0, "value": 0.5}, {"param": 3, "index": 1, "value": -3.0},
            {"param": 12, "index": 0, "value": 0.703125}, {"param": 5, "index": 2, "value": 96.5}]})),
        ("CONFIG get with no entries", Frame(h("CONFIG", 0, 2, 20, 31, ACK_REQ), {"op": 1, "entries": []})),
        ("CONFIG report from strut", Frame(h("CONFIG", 1, 0, 42, 79), {"op": 3, "entries": [
            {"param": 13, "index": 0, "value": 250.0}, {"param": 9, "index": 0, "value": 100.0},
            {"param": 4, "index": 1, "value": 0.0078125}]})),
        ("ACK", Frame(h("ACK", 1, 0, 43, 80, ACK_VALID, 19), {"acked_seq": 19, "acked_type": 12})),
        ("NACK", Frame(h("NACK", 2, 0, 44, 81, ACK_VALID, 17), {
            "acked_seq": 17, "acked_type": 9, "error": 1, "detail": 0})),
        ("FAULT", Frame(h("FAULT", 3, 0, 45, 82, ACK_REQ), {
            "fault_flags": 0x0011, "cause": 4, "tendon": 5, "value": -1234, "time_ms": 98765})),
        ("LOG with text", Frame(h("LOG", 1, 0, 46, 83), {"level": 2, "code": 7,
                                                           "text": b"sensor 8 near range limit"})),
        ("LOG with empty text", Frame(h("LOG", 0, 1, 21, 32), {"level": 0, "code": 0, "text": b""})),
        ("LOG with 64 bytes (maximum)", Frame(h("LOG", 2, 0, 47, 84), {"level": 3, "code": 65535,
                                                                         "text": bytes(range(64))})),
        ("seq wrap: 0 after 65535", Frame(h("HEARTBEAT", 0, 15, 0, 901), {"base_time_ms": 0})),
        ("HEALTH from strut 1", Frame(h("HEALTH", 2, 0, 48, 85), {
            "rx_ok": 70000, "rx_errors": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 65535], "rx_oversized": 12,
            "rx_not_for_us": 0, "tx_failed": 1, "retries": 30, "gave_up": 2, "outbox_dropped": 0,
            "loop_overruns": 4, "heartbeat_max_gap_ms": 61})),
    ]


def invalid_frames(frames: dict[str, Frame], valid: dict[str, bytes]) -> list[dict[str, Any]]:
    """Each a valid frame with one defect, and the error code of the first failing decode step."""
    t = default_table()
    tele = valid["TELEMETRY from strut 0"]
    hb = valid["HEARTBEAT broadcast"]
    arm = valid["ARM with ACK_REQ"]

    def remac(body: bytes, key: bytes = KEY, table_hash: int = t.hash) -> bytes:
        return body + compute_mac(key, table_hash, body)

    def body_of(frame: bytes) -> bytearray:
        return bytearray(frame[:-8])

    def raw(typ_id: int, header: Header, payload: bytes, key: bytes = KEY, table_hash: int = t.hash) -> bytes:
        return encode_raw(t, typ_id, header, payload, key, table_hash)

    other_hash = (t.hash ^ 0x5A5A0000) ^ 0x00001234
    same_tag_hash = (t.hash ^ 0x77770000) & 0xFFFFFFFF
    flipped = bytearray(tele)
    flipped[HEADER_BYTES + 4] ^= 0x01
    magic = bytearray(tele)
    magic[0] ^= 0xFF
    version = body_of(tele)
    version[2] = t.protocol_version + 1  # a version this codec does not speak
    plen_short = body_of(hb)
    plen_short[13] = 3
    reserved = body_of(arm)
    reserved[12] |= 0x08
    unknown = body_of(hb)
    unknown[3] = 200
    lp = t.message("LOAD_PRIMITIVE")
    steps17 = [{"target_dmm": [1500, 1500], "tolerance_dmm": 100, "timeout_ms": 1000}] * 17
    lp_head = Header("LOAD_PRIMITIVE", 0, 1, 50, 0, ACK_REQ, BASE_BOOT, 60)
    lp16 = encode_payload(lp, {"primitive_id": 3, "flags": 0, "steps": steps17[:16]})
    lp17_short = bytearray(lp16)
    lp17_short[2] = 17
    lp17_full = lp16[:2] + bytes([17]) + lp16[3:] + lp16[3:11]
    lg = t.message("LOG")
    log65 = bytes([1]) + (0).to_bytes(2, "little") + bytes([65]) + b"x" * 65
    log_bad_count = encode_payload(lg, {"level": 1, "code": 2, "text": b"abc"})[:-1]
    tele_frame = frames["TELEMETRY from strut 0"]

    def tele_with(**hdr: int) -> bytes:
        f = copy.deepcopy(tele_frame)
        for k, v in hdr.items():
            setattr(f.header, k, v)
        return encode(f, KEY)

    vectors = [
        ("empty datagram", b"", "TRUNCATED"),
        ("one byte", tele[:1], "TRUNCATED"),
        ("29 bytes (one short of the smallest frame)", arm[:29], "TRUNCATED"),
        ("header only", tele[:HEADER_BYTES], "TRUNCATED"),
        ("TELEMETRY cut inside the payload", tele[:40], "TRUNCATED"),
        ("TELEMETRY missing its last MAC byte", tele[:-1], "TRUNCATED"),
        ("bad magic", bytes(magic), "BAD_MAGIC"),
        (f"version {t.protocol_version + 1}", remac(bytes(version)), "BAD_VERSION"),
        ("one byte appended to a valid frame", tele + b"\x00", "LENGTH_MISMATCH"),
        ("HEARTBEAT with payload_len 3 (fixed message of 4 bytes)",
         remac(bytes(plen_short[:HEADER_BYTES + 3])), "LENGTH_MISMATCH"),
        ("HEARTBEAT with 5 payload bytes (fixed message of 4 bytes)",
         raw(2, Header("HEARTBEAT", 0, 15, 101, 0, 0, BASE_BOOT, 950), (7).to_bytes(4, "little") + b"\x00"),
         "LENGTH_MISMATCH"),
        ("ARM with one payload byte (fixed message of 0 bytes)",
         raw(4, Header("ARM", 0, 1, 10, 0, ACK_REQ, BASE_BOOT, 951), b"\x00"), "LENGTH_MISMATCH"),
        ("LOAD_PRIMITIVE step count 17 (above max 16) with 16 records",
         raw(lp.id, lp_head, bytes(lp17_short)), "LENGTH_MISMATCH"),
        ("LOAD_PRIMITIVE with no room for the step count",
         raw(lp.id, lp_head, lp16[:2]), "LENGTH_MISMATCH"),
        ("LOG text length 3 with 2 bytes present", raw(lg.id, Header("LOG", 1, 0, 60, 0, 0, STRUT_BOOT, 90),
                                                       log_bad_count), "LENGTH_MISMATCH"),
        ("frame made with another table hash", encode_raw(t, 3, tele_frame.header, tele[HEADER_BYTES:-8], KEY,
                                                          other_hash), "TABLE_MISMATCH"),
        ("TELEMETRY with one payload bit flipped", bytes(flipped), "BAD_MAC"),
        ("TELEMETRY with a flipped MAC bit", tele[:-1] + bytes([tele[-1] ^ 0x80]), "BAD_MAC"),
        ("HEARTBEAT made with another key", remac(bytes(body_of(hb)), OTHER_KEY), "BAD_MAC"),
        ("counter changed without a new MAC", bytes(body_of(tele)[:18]) + (99).to_bytes(4, "little")
         + tele[22:], "BAD_MAC"),
        ("unknown type 200 with a correct MAC", remac(bytes(unknown)), "UNKNOWN_TYPE"),
        ("unknown type 0 with a correct MAC", raw(0, Header("ARM", 0, 1, 3, 0, 0, BASE_BOOT, 952), b""),
         "UNKNOWN_TYPE"),
        ("reserved flag bit 3 set, correct MAC", remac(bytes(reserved)), "BAD_FIELD"),
        ("reserved flag bit 7 set, correct MAC", raw(2, Header("HEARTBEAT", 0, 15, 5, 0, 0x80, BASE_BOOT, 953),
                                                     (1).to_bytes(4, "little")), "BAD_FIELD"),
        ("LOG text length 65 (above max 64), all bytes present, correct MAC",
         raw(lg.id, Header("LOG", 1, 0, 61, 0, 0, STRUT_BOOT, 91), log65), "BAD_FIELD"),
        ("LOAD_PRIMITIVE step count 17 (above max 16), all 17 records present, correct MAC",
         raw(lp.id, lp_head, lp17_full), "BAD_FIELD"),
    ]
    out: list[dict[str, Any]] = [{"name": n, "hex": b.hex(), "error": e} for n, b, e in vectors]
    out.append({"name": "receiver with another table hash, same low 16 bits", "hex": tele.hex(),
                "error": "BAD_MAC", "receiver_table_hash": same_tag_hash})
    older = tele_with(counter=11)
    newer = tele_with(counter=14)
    old_boot = tele_with(boot_id=STRUT_BOOT - 1, counter=500)
    out += [
        {"name": "same counter twice", "hex": tele.hex(), "error": "REPLAY", "preceded_by": [tele.hex()]},
        {"name": "older counter after a newer one", "hex": older.hex(), "error": "REPLAY",
         "preceded_by": [newer.hex()]},
        {"name": "older boot id with a larger counter", "hex": old_boot.hex(), "error": "REPLAY",
         "preceded_by": [tele.hex()]},
        {"name": "frame of the previous boot after the sender rebooted", "hex": newer.hex(), "error": "REPLAY",
         "preceded_by": [tele.hex(), tele_with(boot_id=STRUT_BOOT + 1, counter=1).hex()]},
    ]
    return out


def build() -> dict[str, Any]:
    """The whole vectors document."""
    t = default_table()
    valid = []
    wires: dict[str, bytes] = {}
    frames = dict(valid_frames())
    for name, frame in frames.items():
        wire = encode(frame, KEY)
        wires[name] = wire
        valid.append({"name": name, "hex": wire.hex(), "frame": frame_to_json(frame)})
    missing = {m.name for m in t.messages} - {v["frame"]["header"]["type"] for v in valid}
    if missing:
        raise SystemExit(f"make_vectors: no valid vector for {sorted(missing)}")
    return {
        "version": 1,
        "doc": ("Golden vectors of the tensegrity strut protocol, generated by protocol/tools/make_vectors.py "
                "from the Python codec; do not edit by hand. key_hex is the TEST key (bytes 0x00..0x1f), never "
                "a robot's. valid: decode hex with the key to frame (FRAME_JSON) and encode frame back to hex. "
                "invalid: a fresh receiver (table hash table_hash, or receiver_table_hash when given, one replay "
                "guard) first accepts every frame in preceded_by, then decoding hex fails with error."),
        "key_hex": KEY.hex(),
        "table_hash": t.hash,
        "valid": valid,
        "invalid": invalid_frames(frames, wires),
    }


def render() -> str:
    """The file's exact text."""
    return json.dumps(build(), indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="Generate the protocol's golden vectors (protocol/vectors/vectors.json).")
    p.add_argument("--check", action="store_true",
                   help="do not write; exit 1 if the file differs from what this script generates")
    p.add_argument("--out", type=Path, default=OUT, help=f"file to write or check (default: {OUT})")
    args = p.parse_args(argv)
    text = render()
    if args.check:
        current = args.out.read_text() if args.out.is_file() else ""
        if current != text:
            print(f"{args.out} is stale: run python protocol/tools/make_vectors.py", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date")
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    doc = json.loads(text)
    print(f"wrote {args.out}: {len(doc['valid'])} valid, {len(doc['invalid'])} invalid vectors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
