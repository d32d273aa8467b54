"""Table-driven encode and decode of whole frames (SPEC sections 1, 2 and 4).

There is no per-message code: every message is packed and parsed by walking its compiled layout
(`table.MessageDef`). Bytes are `bytes`; a key is the robot's 32-byte key.
"""
from __future__ import annotations

import hashlib
import hmac
import struct
from typing import TYPE_CHECKING, Any

from tensegrity_protocol.errors import ProtocolError
from tensegrity_protocol.frame import Frame, Header, check_scalar
from tensegrity_protocol.table import (
    HEADER_BYTES,
    HEADER_STRUCT,
    MAC_BYTES,
    OVERHEAD_BYTES,
    Field,
    MessageDef,
    Table,
    default_table,
)

if TYPE_CHECKING:
    from tensegrity_protocol.replay import ReplayGuard

KEY_BYTES = 32


def compute_mac(key: bytes, table_hash: int, body: bytes) -> bytes:
    """BLAKE2s(digest_size=8, key) over table_hash (LE u32) || header || payload (SPEC section 4)."""
    if len(key) != KEY_BYTES:
        raise ProtocolError("BAD_FIELD", f"key: {len(key)} bytes, the robot key has {KEY_BYTES}")
    h = hashlib.blake2s(digest_size=MAC_BYTES, key=key)
    h.update(struct.pack("<I", table_hash & 0xFFFFFFFF))
    h.update(body)
    return h.digest()


# ----------------------------------------------------------------------------------- sizing

def payload_size(m: MessageDef, count: int = 0) -> int:
    """Payload bytes of message `m` whose variable field (if any) holds `count` records/bytes."""
    if m.variable is None:
        return m.fixed_struct.size
    return m.min_payload + count * m.element_size


def frame_size(name: str, count: int = 0, table: Table | None = None) -> int:
    """Bytes on the wire of one `name` frame: 30 + payload (`count`: records or bytes of its variable field)."""
    t = table or default_table()
    m = t.message(name)
    if m.variable is not None and not 0 <= count <= m.variable.max:
        raise ProtocolError("BAD_FIELD", f"{name}.{m.variable.name}: count {count} outside 0..{m.variable.max}")
    return OVERHEAD_BYTES + payload_size(m, count)


# ----------------------------------------------------------------------------------- encode

def _flat_scalars(where: str, fields: tuple[Field, ...], values: dict[str, Any]) -> list[Any]:
    if not isinstance(values, dict):
        raise ProtocolError("BAD_FIELD", f"{where}: expected a dict of fields, got {values!r}")
    extra = sorted(set(values) - {f.name for f in fields})
    if extra:
        raise ProtocolError("BAD_FIELD", f"{where}: unknown field {extra[0]!r}")
    out: list[Any] = []
    for f in fields:
        if f.name not in values:
            raise ProtocolError("BAD_FIELD", f"{where}.{f.name}: missing")
        v = values[f.name]
        if f.kind != "scalar":
            continue
        if f.has_count:
            if not isinstance(v, list | tuple) or len(v) != f.count:
                raise ProtocolError("BAD_FIELD", f"{where}.{f.name}: expected {f.count} values, got {v!r}")
            out.extend(check_scalar(f"{where}.{f.name}[{i}]", f.type, x) for i, x in enumerate(v))
        else:
            out.append(check_scalar(f"{where}.{f.name}", f.type, v))
    return out


def encode_payload(m: MessageDef, message: dict[str, Any]) -> bytes:
    """The payload bytes of `message` (a dict of field values) for message `m`."""
    where = f"message ({m.name})"
    parts = [m.fixed_struct.pack(*_flat_scalars(where, m.fields, message))]
    var = m.variable
    if var is not None:
        value = message[var.name]
        if var.kind == "bytes":
            if not isinstance(value, bytes | bytearray):
                raise ProtocolError("BAD_FIELD", f"{where}.{var.name}: expected bytes, got {value!r}")
            items: list[bytes] = [bytes(value)]
            n = len(value)
        else:
            if not isinstance(value, list | tuple):
                raise ProtocolError("BAD_FIELD", f"{where}.{var.name}: expected a list of records")
            assert m.record_struct is not None
            items = [m.record_struct.pack(*_flat_scalars(f"{where}.{var.name}[{i}]", var.record, rec))
                     for i, rec in enumerate(value)]
            n = len(value)
        if n > var.max:
            raise ProtocolError("BAD_FIELD", f"{where}.{var.name}: {n} items, at most {var.max} allowed")
        parts.append(bytes([n]))
        parts.extend(items)
    return b"".join(parts)


def encode_raw(table: Table, type_id: int, h: Header, payload: bytes, key: bytes, table_hash: int) -> bytes:
    """Header + `payload` + MAC, with no checks of the payload (tools use it for invalid vectors)."""
    body = HEADER_STRUCT.pack(table.magic, table.protocol_version, type_id, h.src, h.dst, table_hash & 0xFFFF,
                              h.seq, h.ack_seq, h.flags, len(payload), h.boot_id, h.counter) + payload
    return body + compute_mac(key, table_hash, body)


def encode(frame: Frame, key: bytes, table: Table | None = None) -> bytes:
    """The wire bytes of `frame`; ProtocolError BAD_FIELD/UNKNOWN_TYPE names the value at fault."""
    t = table or default_table()
    h = frame.header
    m = t.message(h.type)
    for name, hi in (("src", 0xFF), ("dst", 0xFF), ("seq", 0xFFFF), ("ack_seq", 0xFFFF), ("flags", 0xFF),
                     ("boot_id", 0xFFFFFFFF), ("counter", 0xFFFFFFFF)):
        v = getattr(h, name)
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= hi:
            raise ProtocolError("BAD_FIELD", f"header.{name}: {v!r} is outside 0..{hi}")
    if h.flags & ~t.flag_mask:
        raise ProtocolError("BAD_FIELD", f"header.flags: 0x{h.flags:02x} sets a reserved bit")
    payload = encode_payload(m, frame.message)
    if OVERHEAD_BYTES + len(payload) > t.max_frame_bytes:
        raise ProtocolError("BUFFER_TOO_SMALL", f"{m.name}: {OVERHEAD_BYTES + len(payload)} bytes exceed "
                                                f"the {t.max_frame_bytes}-byte frame limit")
    return encode_raw(t, m.id, h, payload, key, t.hash)


# ----------------------------------------------------------------------------------- decode

def _unflatten(fields: tuple[Field, ...], flat: tuple[Any, ...], pos: int = 0) -> tuple[dict[str, Any], int]:
    out: dict[str, Any] = {}
    for f in fields:
        if f.kind != "scalar":
            continue
        if f.has_count:
            out[f.name] = list(flat[pos:pos + f.count])
            pos += f.count
        else:
            out[f.name] = flat[pos]
            pos += 1
    return out, pos


def decode_payload(m: MessageDef, payload: bytes) -> dict[str, Any]:
    """Parse the payload of message `m` (SPEC step 8): LENGTH_MISMATCH for a size the count does
    not imply, then BAD_FIELD for a count above its maximum."""
    n = len(payload)
    fixed = m.fixed_struct.size
    var = m.variable
    if var is None:
        if n != fixed:
            raise ProtocolError("LENGTH_MISMATCH", f"{m.name}: payload_len {n} at offset 13, the message has "
                                                   f"exactly {fixed} bytes")
        message, _ = _unflatten(m.fields, m.fixed_struct.unpack(payload))
        return message
    if n < fixed + 1:
        raise ProtocolError("LENGTH_MISMATCH", f"{m.name}: payload_len {n} at offset 13 leaves no room for the "
                                               f"count of '{var.name}' (needs at least {fixed + 1})")
    count = payload[fixed]
    implied = fixed + 1 + count * m.element_size
    if n != implied:
        raise ProtocolError("LENGTH_MISMATCH", f"{m.name}.{var.name}: count {count} at offset "
                                               f"{HEADER_BYTES + fixed} implies a {implied}-byte payload, "
                                               f"payload_len is {n}")
    if count > var.max:
        raise ProtocolError("BAD_FIELD", f"{m.name}.{var.name}: count {count} at offset {HEADER_BYTES + fixed} "
                                         f"is above its maximum {var.max}")
    message, _ = _unflatten(m.fields, m.fixed_struct.unpack_from(payload))
    body = payload[fixed + 1:]
    if var.kind == "bytes":
        message[var.name] = bytes(body)
    else:
        assert m.record_struct is not None
        message[var.name] = [_unflatten(var.record, rec)[0] for rec in m.record_struct.iter_unpack(body)]
    return message


def decode(data: bytes, key: bytes, table: Table | None = None, table_hash: int | None = None,
           guard: ReplayGuard | None = None) -> Frame:
    """Check and parse one datagram in the normative order of SPEC section 2.

    table_hash: the receiver's table hash (default: `table`'s own); it sets the expected table_tag
    and seeds the MAC. guard: if given, step 9 runs and a frame that passes updates it.
    Raises ProtocolError with the code of the first failing step.
    """
    t = table or default_table()
    th = t.hash if table_hash is None else table_hash
    n = len(data)
    if n < OVERHEAD_BYTES:
        raise ProtocolError("TRUNCATED", f"datagram of {n} bytes, a frame has at least {OVERHEAD_BYTES}")
    (magic, version, type_id, src, dst, tag, seq, ack_seq, flags, plen, boot_id,
     counter) = HEADER_STRUCT.unpack_from(data)
    if magic != t.magic:
        raise ProtocolError("BAD_MAGIC", f"magic 0x{magic:04x} at offset 0, expected 0x{t.magic:04x}")
    if version != t.protocol_version:
        raise ProtocolError("BAD_VERSION", f"version {version} at offset 2, this codec speaks {t.protocol_version}")
    if tag != th & 0xFFFF:
        raise ProtocolError("TABLE_MISMATCH", f"table_tag 0x{tag:04x} at offset 6, ours is 0x{th & 0xFFFF:04x}: "
                                              "the sender was built from another messages.json")
    total = OVERHEAD_BYTES + plen
    if n < total:
        raise ProtocolError("TRUNCATED", f"payload_len {plen} at offset 13 needs a {total}-byte datagram, got {n}")
    if n > total:
        raise ProtocolError("LENGTH_MISMATCH", f"payload_len {plen} at offset 13 gives a {total}-byte frame, "
                                               f"the datagram has {n}")
    body = bytes(data[:HEADER_BYTES + plen])
    if not hmac.compare_digest(compute_mac(key, th, body), bytes(data[HEADER_BYTES + plen:])):
        raise ProtocolError("BAD_MAC", f"MAC at offset {HEADER_BYTES + plen} does not match (wrong key, "
                                       "corrupted or forged frame)")
    m = t.by_id.get(type_id)
    if m is None:
        raise ProtocolError("UNKNOWN_TYPE", f"type {type_id} at offset 3 is not in the message table")
    if flags & ~t.flag_mask:
        raise ProtocolError("BAD_FIELD", f"flags 0x{flags:02x} at offset 12 set reserved bits "
                                         f"0x{flags & ~t.flag_mask:02x}")
    message = decode_payload(m, body[HEADER_BYTES:])
    if guard is not None:
        guard.check_and_update(src, boot_id, counter)
    return Frame(Header(m.name, src, dst, seq, ack_seq, flags, boot_id, counter), message)
