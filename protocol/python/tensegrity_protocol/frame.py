"""Frames as Python values, and their FRAME_JSON form (protocol/README.md, shared contract).

A `Frame` is a `Header` plus `message`, a dict of field values by name in table order:
integers as int, `count` arrays as lists, struct arrays as lists of dicts, `bytes` fields as
`bytes` in Python (lowercase hex strings in FRAME_JSON), f32 as float.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Any

from tensegrity_protocol.errors import ProtocolError
from tensegrity_protocol.table import SCALAR_TYPES, Field, Table, default_table

HEADER_KEYS = ("type", "src", "dst", "seq", "ack_seq", "flags", "boot_id", "counter")
_HEADER_RANGES = {"src": 0xFF, "dst": 0xFF, "seq": 0xFFFF, "ack_seq": 0xFFFF, "flags": 0xFF,
                  "boot_id": 0xFFFFFFFF, "counter": 0xFFFFFFFF}


@dataclass
class Header:
    """The header fields FRAME_JSON carries; magic, version, table_tag and payload_len are implied.

    type: message name. src/dst: node ids (0 base, 1..3 strut 0..2, 15 all struts).
    seq/ack_seq: u16. flags: bit field of header_flags. boot_id/counter: u32 (SPEC section 4).
    """

    type: str
    src: int = 0
    dst: int = 0
    seq: int = 0
    ack_seq: int = 0
    flags: int = 0
    boot_id: int = 0
    counter: int = 0


@dataclass
class Frame:
    """One decoded (or to-be-encoded) frame."""

    header: Header
    message: dict[str, Any] = field(default_factory=dict)

    def to_json(self, table: Table | None = None) -> dict[str, Any]:
        """FRAME_JSON: header keys in contract order, message fields in table order."""
        return frame_to_json(self, table)

    @classmethod
    def from_json(cls, obj: Any, table: Table | None = None) -> Frame:
        """Parse FRAME_JSON; ProtocolError BAD_FIELD (or UNKNOWN_TYPE) names the key at fault."""
        return frame_from_json(obj, table)


def shortest_f32(value: float) -> float:
    """The float with the shortest decimal repr that packs to the same binary32 as `value`.

    1.25 stays 1.25; the binary32 nearest 0.1 (0.10000000149...) becomes 0.1. Non-finite
    values are returned as they are.
    """
    if value != value or value in (float("inf"), float("-inf")):
        return value
    bits = struct.pack("<f", value)
    for digits in range(1, 10):
        candidate = float(f"{value:.{digits}g}")
        try:
            if struct.pack("<f", candidate) == bits:
                return candidate
        except OverflowError:  # rounded past FLT_MAX: more digits needed
            continue
    return value


def _value_to_json(f: Field, value: Any) -> Any:
    if f.kind == "bytes":
        return bytes(value).hex()
    if f.kind == "struct":
        return [{r.name: _value_to_json(r, rec[r.name]) for r in f.record} for rec in value]
    if f.type == "f32":
        return [shortest_f32(v) for v in value] if f.has_count else shortest_f32(value)
    return list(value) if f.has_count else value


def frame_to_json(frame: Frame, table: Table | None = None) -> dict[str, Any]:
    """FRAME_JSON of `frame` (see module docstring)."""
    t = table or default_table()
    m = t.message(frame.header.type)
    header = {k: getattr(frame.header, k) for k in HEADER_KEYS}
    return {"header": header, "message": {f.name: _value_to_json(f, frame.message[f.name]) for f in m.fields}}


def _int(where: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError("BAD_FIELD", f"{where}: expected an integer, got {value!r}")
    if not lo <= value <= hi:
        raise ProtocolError("BAD_FIELD", f"{where}: {value} is outside {lo}..{hi}")
    return value


def check_scalar(where: str, typ: str, value: Any) -> Any:
    """`value` checked against scalar type `typ` (range for integers, binary32 range for f32).

    Raises ProtocolError BAD_FIELD naming `where`.
    """
    if typ == "f32":
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ProtocolError("BAD_FIELD", f"{where}: expected a number, got {value!r}")
        try:
            struct.pack("<f", float(value))
        except OverflowError:
            raise ProtocolError("BAD_FIELD", f"{where}: {value!r} does not fit in a binary32") from None
        return float(value)
    lo, hi = SCALAR_TYPES[typ][2]
    return _int(where, value, int(lo), int(hi))


def _field_from_json(where: str, f: Field, value: Any) -> Any:
    if f.kind == "bytes":
        if not isinstance(value, str):
            raise ProtocolError("BAD_FIELD", f"{where}: expected a hex string, got {value!r}")
        try:
            data = bytes.fromhex(value)
        except ValueError:
            raise ProtocolError("BAD_FIELD", f"{where}: {value!r} is not hex") from None
        if len(data) > f.max:
            raise ProtocolError("BAD_FIELD", f"{where}: {len(data)} bytes, at most {f.max} allowed")
        return data
    if f.kind == "struct":
        if not isinstance(value, list):
            raise ProtocolError("BAD_FIELD", f"{where}: expected a list of records, got {value!r}")
        if len(value) > f.max:
            raise ProtocolError("BAD_FIELD", f"{where}: {len(value)} records, at most {f.max} allowed")
        return [_record_from_json(f"{where}[{i}]", f.record, rec) for i, rec in enumerate(value)]
    if f.has_count:
        if not isinstance(value, list) or len(value) != f.count:
            raise ProtocolError("BAD_FIELD", f"{where}: expected a list of {f.count} values, got {value!r}")
        return [check_scalar(f"{where}[{i}]", f.type, v) for i, v in enumerate(value)]
    return check_scalar(where, f.type, value)


def _record_from_json(where: str, fields: tuple[Field, ...], obj: Any) -> dict[str, Any]:
    if not isinstance(obj, dict):
        raise ProtocolError("BAD_FIELD", f"{where}: expected an object, got {obj!r}")
    names = [f.name for f in fields]
    extra = sorted(set(obj) - set(names))
    if extra:
        raise ProtocolError("BAD_FIELD", f"{where}: unknown field {extra[0]!r} (fields: {', '.join(names)})")
    out = {}
    for f in fields:
        if f.name not in obj:
            raise ProtocolError("BAD_FIELD", f"{where}.{f.name}: missing")
        out[f.name] = _field_from_json(f"{where}.{f.name}", f, obj[f.name])
    return out


def frame_from_json(obj: Any, table: Table | None = None) -> Frame:
    """Parse and range-check FRAME_JSON into a Frame."""
    t = table or default_table()
    if not isinstance(obj, dict) or not isinstance(obj.get("header"), dict):
        raise ProtocolError("BAD_FIELD", "frame: expected an object with 'header' and 'message'")
    extra = sorted(set(obj) - {"header", "message"})
    if extra:
        raise ProtocolError("BAD_FIELD", f"frame: unknown key {extra[0]!r}")
    h = obj["header"]
    extra = sorted(set(h) - set(HEADER_KEYS))
    if extra:
        raise ProtocolError("BAD_FIELD", f"header: unknown key {extra[0]!r} (keys: {', '.join(HEADER_KEYS)})")
    if not isinstance(h.get("type"), str):
        raise ProtocolError("BAD_FIELD", f"header.type: expected a message name, got {h.get('type')!r}")
    m = t.message(h["type"])
    values = {k: _int(f"header.{k}", h.get(k, 0), 0, hi) for k, hi in _HEADER_RANGES.items()}
    if values["flags"] & ~t.flag_mask:
        raise ProtocolError("BAD_FIELD", f"header.flags: 0x{values['flags']:02x} sets a reserved bit")
    message = obj.get("message", {})
    return Frame(Header(type=m.name, **values), _record_from_json(f"message ({m.name})", m.fields, message))
