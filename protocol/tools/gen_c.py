#!/usr/bin/env python3
"""Generates the C codec's tables from protocol/messages.json (and the Unity test's vector header
from protocol/vectors/vectors.json).

Outputs (committed; `--check` fails when any differs from what this script would write now):
  protocol/c/include/tg_proto_gen.h            constants, enums, one C struct per message, tg_msg_t
  protocol/c/src/tg_proto_tables.c             field descriptors the generic encoder/decoder walk
  tests/firmware/test_protocol_vectors/vectors_gen.h
                                               every golden vector as bytes + expected C frame
                                               (only when vectors.json exists)

Standard library only (json, hashlib) so that it runs with any python3, CMake's included.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MESSAGES = ROOT / "protocol" / "messages.json"
VECTORS = ROOT / "protocol" / "vectors" / "vectors.json"
OUT_HEADER = ROOT / "protocol" / "c" / "include" / "tg_proto_gen.h"
OUT_TABLES = ROOT / "protocol" / "c" / "src" / "tg_proto_tables.c"
OUT_VECTORS = ROOT / "tests" / "firmware" / "test_protocol_vectors" / "vectors_gen.h"

# messages.json scalar type -> (C type, descriptor enum, wire bytes, struct format)
SCALARS = {
    "u8": ("uint8_t", "TG_FT_U8", 1, "<B"),
    "i8": ("int8_t", "TG_FT_I8", 1, "<b"),
    "u16": ("uint16_t", "TG_FT_U16", 2, "<H"),
    "i16": ("int16_t", "TG_FT_I16", 2, "<h"),
    "u32": ("uint32_t", "TG_FT_U32", 4, "<I"),
    "i32": ("int32_t", "TG_FT_I32", 4, "<i"),
    "f32": ("float", "TG_FT_F32", 4, "<f"),
}
HEADER_BYTES = 22
MAC_BYTES = 8
KEY_BYTES = 32


class TableError(ValueError):
    """messages.json or vectors.json does not have the shape this generator understands."""


def strip_doc(obj):
    """obj with every key named 'doc' removed at every depth (SPEC section 3)."""
    if isinstance(obj, dict):
        return {k: strip_doc(v) for k, v in obj.items() if k != "doc"}
    if isinstance(obj, list):
        return [strip_doc(v) for v in obj]
    return obj


def table_hash(table: dict) -> int:
    """SPEC section 3: BLAKE2s-256 of the canonical doc-less JSON, first 4 bytes little-endian."""
    canon = json.dumps(strip_doc(table), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return int.from_bytes(hashlib.blake2s(canon.encode("ascii")).digest()[:4], "little")


def c_comment(text: str | None) -> str:
    return "" if not text else " /* " + text.replace("*/", "* /") + " */"


def field_wire_bytes(f: dict) -> int:
    """Wire bytes of a fixed field (scalar or counted array)."""
    return SCALARS[f["type"]][2] * int(f.get("count", 1))


def record_wire_bytes(fields: list[dict]) -> int:
    return sum(field_wire_bytes(f) for f in fields)


def check_table(table: dict) -> None:
    """Rejects shapes the codec cannot represent, naming the message and field."""
    for m in table["messages"]:
        fields = m["fields"]
        for i, f in enumerate(fields):
            where = f"messages.json: message {m['name']} field {f.get('name')!r}"
            t = f.get("type")
            if t in ("struct", "bytes"):
                if i != len(fields) - 1:
                    raise TableError(f"{where}: variable-length field must be the last field")
                if not 0 < int(f.get("max", 0)) <= 255:
                    raise TableError(f"{where}: 'max' must be 1..255, got {f.get('max')!r}")
                if t == "struct":
                    for g in f["of"]:
                        if g.get("type") not in SCALARS:
                            raise TableError(f"{where}: record field {g.get('name')!r} type {g.get('type')!r}"
                                             " is not a scalar type")
            elif t not in SCALARS:
                raise TableError(f"{where}: unknown type {t!r}")
            elif not 0 < int(f.get("count", 1)) <= 255:
                raise TableError(f"{where}: 'count' must be 1..255, got {f.get('count')!r}")
        if max_payload(m) > table["max_frame_bytes"] - HEADER_BYTES - MAC_BYTES:
            raise TableError(f"messages.json: message {m['name']}: largest payload {max_payload(m)} B does"
                             f" not fit a {table['max_frame_bytes']} B frame")


def var_field(m: dict) -> dict | None:
    fs = [f for f in m["fields"] if f["type"] in ("struct", "bytes")]
    return fs[0] if fs else None


def var_elem_bytes(f: dict) -> int:
    return record_wire_bytes(f["of"]) if f["type"] == "struct" else 1


def fixed_bytes(m: dict) -> int:
    """Wire bytes of the fixed fields plus the variable field's u8 count."""
    return sum(1 if f["type"] in ("struct", "bytes") else field_wire_bytes(f) for f in m["fields"])


def max_payload(m: dict) -> int:
    v = var_field(m)
    return fixed_bytes(m) + (int(v["max"]) * var_elem_bytes(v) if v else 0)


def lname(m: dict) -> str:
    return m["name"].lower()


def rec_type(m: dict, f: dict) -> str:
    return f"tg_{lname(m)}_{f['name']}_t"


# ---------------------------------------------------------------------------------------------
# tg_proto_gen.h


def gen_header(table: dict, thash: int) -> str:
    o: list[str] = []
    w = o.append
    w("/* GENERATED by protocol/tools/gen_c.py from protocol/messages.json: do not edit.")
    w(" * Regenerate: python3 protocol/tools/gen_c.py (a ctest test fails when this file is stale). */")
    w("#ifndef TG_PROTO_GEN_H")
    w("#define TG_PROTO_GEN_H")
    w("")
    w("#include <stdint.h>")
    w("")
    w("#ifdef __cplusplus")
    w('extern "C" {')
    w("#endif")
    w("")
    w("/* SPEC section 3: BLAKE2s-256 of messages.json's canonical doc-less JSON, first 4 bytes LE. */")
    w(f"#define TG_TABLE_HASH 0x{thash:08x}u")
    w(f"#define TG_TABLE_TAG 0x{thash & 0xFFFF:04x}u")
    w(f"#define TG_MAGIC 0x{table['magic']:04x}u")
    w(f"#define TG_PROTOCOL_VERSION {table['protocol_version']}u")
    w(f"#define TG_HEADER_BYTES {HEADER_BYTES}u")
    w(f"#define TG_MAC_BYTES {table['mac']['digest_bytes']}u")
    w(f"#define TG_KEY_BYTES {table['mac']['key_bytes']}u")
    w(f"#define TG_MIN_FRAME_BYTES {HEADER_BYTES + MAC_BYTES}u")
    w(f"#define TG_MAX_FRAME_BYTES {table['max_frame_bytes']}u")
    w(f"#define TG_MAX_PAYLOAD_BYTES {table['max_frame_bytes'] - HEADER_BYTES - MAC_BYTES}u")
    w("")
    w("/* header flags */")
    known = 0
    for name, bit in table["header_flags"].items():
        w(f"#define TG_FLAG_{name} 0x{bit:02x}u")
        known |= bit
    w(f"#define TG_FLAGS_KNOWN 0x{known:02x}u")
    w("")
    w("/* node ids */")
    for name, nid in table["nodes"].items():
        w(f"#define TG_NODE_{name.upper()} {nid}u")
    w("")
    w("/* codec status: TG_OK, or the first error (messages.json codec_errors) */")
    w("typedef enum tg_status {")
    for e in table["codec_errors"]:
        cname = "TG_OK" if e["name"] == "OK" else f"TG_ERR_{e['name']}"
        w(f"    {cname} = {e['code']},{c_comment(e.get('doc'))}")
    w("} tg_status_t;")
    w(f"#define TG_STATUS_COUNT {max(e['code'] for e in table['codec_errors']) + 1}u")
    w("")
    w("/* message ids */")
    w("typedef enum tg_msg_type {")
    for m in table["messages"]:
        w(f"    TG_MSG_{m['name']} = {m['id']},")
    w("} tg_msg_type_t;")
    w(f"#define TG_MSG_COUNT {len(table['messages'])}u")
    w("")
    for key, prefix in (("nack_codes", "TG_NACK_"), ("strut_states", "TG_STATE_"), ("config_params", "TG_PARAM_")):
        w(f"/* {key} */")
        for e in table[key]:
            w(f"#define {prefix}{e['name']} {e['code']}u{c_comment(e.get('doc'))}")
        w("")
    w("/* fault_bits: TG_FAULT_<NAME>_BIT is the bit number, TG_FAULT_<NAME> the mask */")
    for e in table["fault_bits"]:
        w(f"#define TG_FAULT_{e['name']}_BIT {e['bit']}u")
        w(f"#define TG_FAULT_{e['name']} (1u << {e['bit']}u)")
    w("")
    w("/* one struct per message, fields in table order; a struct / bytes field is its u8 count")
    w(" * (<name>_count / <name>_len) and a fixed array of its max */")
    for m in table["messages"]:
        up = m["name"]
        for f in m["fields"]:
            if f["type"] == "struct":
                w(f"typedef struct {rec_type(m, f)[:-2]} {{")
                for g in f["of"]:
                    ct = SCALARS[g["type"]][0]
                    arr = f"[{g['count']}]" if "count" in g else ""
                    w(f"    {ct} {g['name']}{arr};{c_comment(g.get('doc'))}")
                w(f"}} {rec_type(m, f)};")
        doc = (": " + m["doc"].replace("*/", "* /")) if m.get("doc") else ""
        w(f"/* {up} (id {m['id']}, from {m['from']}, {m['delivery']}){doc}")
        w(f" * payload {fixed_bytes(m)}..{max_payload(m)} B, frame at most {max_payload(m) + HEADER_BYTES + MAC_BYTES} B */")
        w(f"typedef struct tg_msg_{lname(m)} {{")
        if not m["fields"]:
            w("    uint8_t unused_; /* C99 has no empty structs; the codec ignores this byte */")
        for f in m["fields"]:
            fu = f"TG_{up}_{f['name'].upper()}"
            if f["type"] == "struct":
                w(f"    uint8_t {f['name']}_count; /* 0..{fu}_MAX */")
                w(f"    {rec_type(m, f)} {f['name']}[{f['max']}];{c_comment(f.get('doc'))}")
            elif f["type"] == "bytes":
                w(f"    uint8_t {f['name']}_len; /* 0..{fu}_MAX */")
                w(f"    uint8_t {f['name']}[{f['max']}];{c_comment(f.get('doc'))}")
            else:
                ct = SCALARS[f["type"]][0]
                arr = f"[{f['count']}]" if "count" in f else ""
                w(f"    {ct} {f['name']}{arr};{c_comment(f.get('doc'))}")
        w(f"}} tg_msg_{lname(m)}_t;")
        for f in m["fields"]:
            fu = f"TG_{up}_{f['name'].upper()}"
            if f["type"] in ("struct", "bytes"):
                w(f"#define {fu}_MAX {f['max']}u")
            elif "count" in f:
                w(f"#define {fu}_COUNT {f['count']}u")
        w(f"#define TG_{up}_MAX_PAYLOAD_BYTES {max_payload(m)}u")
        w(f"#define TG_{up}_MAX_FRAME_BYTES {max_payload(m) + HEADER_BYTES + MAC_BYTES}u")
        w("")
    w("/* the message of a frame, selected by its header's type */")
    w("typedef union tg_msg {")
    for m in table["messages"]:
        w(f"    tg_msg_{lname(m)}_t {lname(m)};")
    w("} tg_msg_t;")
    w("")
    w("#ifdef __cplusplus")
    w("}")
    w("#endif")
    w("#endif /* TG_PROTO_GEN_H */")
    # Names built from different tables (messages, fault bits, nack codes) must not collide.
    names = [ln.split()[1] for ln in o if ln.startswith("#define ")]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise TableError(f"messages.json: generated C names collide: {', '.join(dup)}")
    return "\n".join(o) + "\n"


# ---------------------------------------------------------------------------------------------
# tg_proto_tables.c


def desc_row(ctype: str, f: dict, sub: str | None = None, nsub: int = 0, rec: str | None = None) -> str:
    name = f["name"]
    if f["type"] == "struct":
        return (f'    {{"{name}", TG_FT_STRUCT, {f["max"]}u, 0u, offsetof({ctype}, {name}), '
                f"offsetof({ctype}, {name}_count), sizeof({rec}), {sub}, {nsub}u}},")
    if f["type"] == "bytes":
        return (f'    {{"{name}", TG_FT_BYTES, {f["max"]}u, 0u, offsetof({ctype}, {name}), '
                f"offsetof({ctype}, {name}_len), 1u, NULL, 0u}},")
    return (f'    {{"{name}", {SCALARS[f["type"]][1]}, {int(f.get("count", 1))}u, {1 if "count" in f else 0}u, '
            f'offsetof({ctype}, {name}), '
            "0u, 0u, NULL, 0u},")


def gen_tables(table: dict, thash: int) -> str:
    o: list[str] = []
    w = o.append
    w("/* GENERATED by protocol/tools/gen_c.py from protocol/messages.json: do not edit.")
    w(f" * Field descriptors of table hash 0x{thash:08x}, walked by the generic codec in tg_codec.c. */")
    w("#include <stddef.h>")
    w("")
    w('#include "tg_proto_desc.h"')
    w("")
    for m in table["messages"]:
        ctype = f"tg_msg_{lname(m)}_t"
        for f in m["fields"]:
            if f["type"] == "struct":
                rec = rec_type(m, f)
                w(f"static const tg_field_desc_t tg_fields_{lname(m)}_{f['name']}[{len(f['of'])}] = {{")
                for g in f["of"]:
                    w(desc_row(rec, g))
                w("};")
        if not m["fields"]:
            continue
        w(f"static const tg_field_desc_t tg_fields_{lname(m)}[{len(m['fields'])}] = {{")
        for f in m["fields"]:
            if f["type"] == "struct":
                w(desc_row(ctype, f, f"tg_fields_{lname(m)}_{f['name']}", len(f["of"]), rec_type(m, f)))
            else:
                w(desc_row(ctype, f))
        w("};")
    w("")
    w("const tg_msg_desc_t tg_msg_descs[TG_MSG_COUNT] = {")
    for m in table["messages"]:
        v = var_field(m)
        fields = f"tg_fields_{lname(m)}" if m["fields"] else "NULL"
        w(f'    {{"{m["name"]}", {m["id"]}u, {len(m["fields"])}u, {fixed_bytes(m)}u, '
          f'{var_elem_bytes(v) if v else 0}u, {fields}}},')
    w("};")
    w("")
    max_id = max(m["id"] for m in table["messages"])
    index = [0] * (max_id + 1)
    for i, m in enumerate(table["messages"]):
        index[m["id"]] = i + 1
    w("/* message id -> 1 + index into tg_msg_descs; 0 when the id is not in the table */")
    w(f"static const uint8_t tg_msg_index[{max_id + 1}] = {{{', '.join(f'{x}u' for x in index)}}};")
    w("")
    w("const tg_msg_desc_t *tg_msg_desc(uint8_t type)")
    w("{")
    w(f"    if (type > {max_id}u || tg_msg_index[type] == 0u) {{")
    w("        return NULL;")
    w("    }")
    w("    return &tg_msg_descs[tg_msg_index[type] - 1u];")
    w("}")
    w("")
    w("/* codec_errors names by code (NULL where a code is unused) */")
    w("const char *const tg_status_names[TG_STATUS_COUNT] = {")
    by_code = {e["code"]: e["name"] for e in table["codec_errors"]}
    for c in range(max(by_code) + 1):
        w(f'    "{by_code[c]}",' if c in by_code else "    NULL,")
    w("};")
    return "\n".join(o) + "\n"


# ---------------------------------------------------------------------------------------------
# vectors_gen.h


def c_bytes(name: str, data: bytes) -> tuple[str, str]:
    """(definition, pointer expression) of a byte array; NULL for an empty one (C99: no [] = {})."""
    if not data:
        return "", "NULL"
    rows = [", ".join(f"0x{b:02x}" for b in data[i:i + 16]) for i in range(0, len(data), 16)]
    body = ",\n    ".join(rows)
    return f"static const uint8_t {name}[{len(data)}] = {{\n    {body}}};\n", name


def c_str(text: str) -> str:
    """A C string literal of text (non-ASCII and control characters become '?')."""
    safe = "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in text)
    return '"' + safe.replace("\\", "\\\\").replace('"', '\\"') + '"'


def c_scalar(t: str, v, where: str) -> str:
    if t == "f32":
        x = float(v)
        if not math.isfinite(x) or struct.unpack("<f", struct.pack("<f", x))[0] != x:
            raise TableError(f"{where}: value {v!r} is not exact in f32")
        return f"{x.hex()}f"
    lo, hi = {"u8": (0, 255), "i8": (-128, 127), "u16": (0, 65535), "i16": (-32768, 32767),
              "u32": (0, 2**32 - 1), "i32": (-(2**31), 2**31 - 1)}[t]
    if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
        raise TableError(f"{where}: {v!r} is not a {t}")
    if t == "i32" and v == -(2**31):
        return "(-2147483647 - 1)"
    return f"{v}" if t[0] == "i" else f"{v}u"


def c_fields(fields: list[dict], values: dict, where: str) -> str:
    parts = []
    for f in fields:
        name = f["name"]
        if name not in values:
            raise TableError(f"{where}: missing field {name!r}")
        v = values[name]
        if f["type"] == "struct":
            recs = ", ".join("{" + c_fields(f["of"], r, f"{where}.{name}[{i}]") + "}" for i, r in enumerate(v))
            parts.append(f".{name}_count = {len(v)}u" + (f", .{name} = {{{recs}}}" if v else ""))
        elif f["type"] == "bytes":
            b = bytes.fromhex(v)
            parts.append(f".{name}_len = {len(b)}u" + (f", .{name} = {{{', '.join(f'0x{x:02x}' for x in b)}}}"
                                                     if b else ""))
        elif "count" in f:
            if len(v) != f["count"]:
                raise TableError(f"{where}.{name}: {len(v)} values, table says {f['count']}")
            parts.append(f".{name} = {{{', '.join(c_scalar(f['type'], x, where + '.' + name) for x in v)}}}")
        else:
            parts.append(f".{name} = {c_scalar(f['type'], v, where + '.' + name)}")
    return ", ".join(parts)


def c_frame(table: dict, frame: dict, where: str) -> str:
    h = frame["header"]
    msgs = {m["name"]: m for m in table["messages"]}
    if h["type"] not in msgs:
        raise TableError(f"{where}: header.type {h['type']!r} is not a message name")
    m = msgs[h["type"]]
    hdr = (f".type = TG_MSG_{m['name']}, .src = {h['src']}u, .dst = {h['dst']}u, .seq = {h['seq']}u, "
           f".ack_seq = {h['ack_seq']}u, .flags = {h['flags']}u, .boot_id = {h['boot_id']}u, "
           f".counter = {h['counter']}u")
    body = c_fields(m["fields"], frame["message"], f"{where}.message") if m["fields"] else ".unused_ = 0u"
    return f"{{.header = {{{hdr}}}, .msg = {{.{lname(m)} = {{{body}}}}}}}"


def gen_vectors(table: dict, vec: dict) -> str:
    if vec.get("version") != 1:
        raise TableError(f"vectors.json: field 'version' is {vec.get('version')!r}, this generator reads 1")
    o: list[str] = []
    w = o.append
    w("/* GENERATED by protocol/tools/gen_c.py from protocol/vectors/vectors.json: do not edit.")
    w(" * Every golden vector: its bytes, and for a valid one the frame it decodes to. */")
    w("#ifndef TG_VECTORS_GEN_H")
    w("#define TG_VECTORS_GEN_H")
    w("")
    w("#include <stddef.h>")
    w("#include <stdint.h>")
    w("")
    w('#include "tg_proto.h"')
    w("")
    w("typedef struct { const uint8_t *bytes; size_t len; } tgv_bytes_t;")
    w("typedef struct { const char *name; const uint8_t *bytes; size_t len; tg_frame_t frame; } tgv_valid_t;")
    w("typedef struct {")
    w("    const char *name; const uint8_t *bytes; size_t len; tg_status_t error;")
    w("    int has_receiver_table_hash; uint32_t receiver_table_hash;")
    w("    const tgv_bytes_t *preceded_by; size_t n_preceded_by;")
    w("} tgv_invalid_t;")
    w("")
    key = bytes.fromhex(vec["key_hex"])
    if len(key) != KEY_BYTES:
        raise TableError(f"vectors.json: key_hex has {len(key)} bytes, expected {KEY_BYTES}")
    w(f"static const uint8_t tgv_key[{KEY_BYTES}] = {{{', '.join(f'0x{b:02x}' for b in key)}}};")
    w(f"#define TGV_TABLE_HASH 0x{vec['table_hash']:08x}u")
    w("")
    rows = []
    for i, v in enumerate(vec["valid"]):
        d, p = c_bytes(f"tgv_valid_{i}", bytes.fromhex(v["hex"]))
        w(d)
        rows.append(f'    {{{c_str(v["name"])}, {p}, {len(v["hex"]) // 2}u,\n     {c_frame(table, v["frame"], "vectors.json: valid " + v["name"])}}},')
    w(f"static const tgv_valid_t tgv_valid[{len(rows)}] = {{")
    o.extend(rows)
    w("};")
    w(f"#define TGV_N_VALID {len(rows)}u")
    w("")
    errors = {e["name"] for e in table["codec_errors"]}
    rows = []
    for i, v in enumerate(vec["invalid"]):
        if v["error"] not in errors:
            raise TableError(f"vectors.json: invalid {v['name']}: error {v['error']!r} is not a codec_errors name")
        d, p = c_bytes(f"tgv_invalid_{i}", bytes.fromhex(v["hex"]))
        w(d)
        pre = v.get("preceded_by", [])
        pre_ptr = "NULL"
        if pre:
            refs = []
            for j, hx in enumerate(pre):
                dj, pj = c_bytes(f"tgv_invalid_{i}_pre_{j}", bytes.fromhex(hx))
                w(dj)
                refs.append(f"{{{pj}, {len(hx) // 2}u}}")
            w(f"static const tgv_bytes_t tgv_invalid_{i}_pre[{len(pre)}] = {{{', '.join(refs)}}};")
            pre_ptr = f"tgv_invalid_{i}_pre"
        rth = v.get("receiver_table_hash")
        rows.append(f'    {{{c_str(v["name"])}, {p}, {len(v["hex"]) // 2}u, TG_ERR_{v["error"]}, '
                    f"{0 if rth is None else 1}, {0 if rth is None else rth}u, {pre_ptr}, {len(pre)}u}},")
    w(f"static const tgv_invalid_t tgv_invalid[{len(rows)}] = {{")
    o.extend(rows)
    w("};")
    w(f"#define TGV_N_INVALID {len(rows)}u")
    w("")
    w("#endif /* TG_VECTORS_GEN_H */")
    return "\n".join(o) + "\n"


def outputs() -> dict[Path, str]:
    table = json.loads(MESSAGES.read_text())
    check_table(table)
    thash = table_hash(table)
    out = {OUT_HEADER: gen_header(table, thash), OUT_TABLES: gen_tables(table, thash)}
    if VECTORS.exists():
        out[OUT_VECTORS] = gen_vectors(table, json.loads(VECTORS.read_text()))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 naming every generated file that is missing or stale")
    ap.add_argument("--print-hash", action="store_true", help="print the table hash (SPEC section 3) and exit")
    args = ap.parse_args()
    try:
        if args.print_hash:
            print(f"0x{table_hash(json.loads(MESSAGES.read_text())):08x}")
            return 0
        out = outputs()
    except (TableError, KeyError, json.JSONDecodeError) as e:
        print(f"gen_c: {e}", file=sys.stderr)
        return 2
    stale = [p for p, text in out.items() if not p.exists() or p.read_text() != text]
    if args.check:
        if OUT_VECTORS.exists() and OUT_VECTORS not in out:
            stale.append(OUT_VECTORS)
        for p in stale:
            print(f"gen_c: {p.relative_to(ROOT)} is stale: run python3 protocol/tools/gen_c.py", file=sys.stderr)
        return 1 if stale else 0
    for p in stale:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(out[p])
        print(f"gen_c: wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
