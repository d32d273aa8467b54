"""The message table (protocol/messages.json), compiled once into layouts the codec walks.

Where the table comes from: a checkout (every install this project makes is editable, see
scripts/setup.sh) reads the single table at ``protocol/messages.json``, i.e.
``Path(__file__).parents[2] / "messages.json"``, so there is never a second copy to drift. Only when
that file is absent (a wheel installed from an sdist elsewhere) does it fall back to a
``messages.json`` shipped inside the package, which the build copies in (protocol/python/setup.py)
and a test checks is byte-identical to the table. ``TG_MESSAGES_JSON`` overrides both (tests use it
to load another table).
"""
from __future__ import annotations

import enum
import hashlib
import json
import os
import struct
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from tensegrity_protocol.errors import ProtocolError

#: struct format character, size in bytes and inclusive range of every scalar type the table may use.
SCALAR_TYPES: dict[str, tuple[str, int, tuple[float, float] | None]] = {
    "u8": ("B", 1, (0, 0xFF)),
    "i8": ("b", 1, (-0x80, 0x7F)),
    "u16": ("H", 2, (0, 0xFFFF)),
    "i16": ("h", 2, (-0x8000, 0x7FFF)),
    "u32": ("I", 4, (0, 0xFFFFFFFF)),
    "i32": ("i", 4, (-0x80000000, 0x7FFFFFFF)),
    "f32": ("f", 4, None),
}

HEADER_BYTES = 22
MAC_BYTES = 8
OVERHEAD_BYTES = HEADER_BYTES + MAC_BYTES
#: header layout on the wire (SPEC section 1): magic version type src dst table_tag seq ack_seq
#: flags payload_len boot_id counter
HEADER_STRUCT = struct.Struct("<HBBBBHHHBBII")


def table_path() -> Path:
    """Path of the messages.json this process uses (see the module docstring for the order)."""
    override = os.environ.get("TG_MESSAGES_JSON")
    if override:
        return Path(override)
    checkout = Path(__file__).resolve().parents[2] / "messages.json"
    if checkout.is_file():
        return checkout
    return Path(__file__).resolve().with_name("messages.json")


def strip_doc(obj: Any) -> Any:
    """`obj` with every key named ``doc`` removed at every depth."""
    if isinstance(obj, dict):
        return {k: strip_doc(v) for k, v in obj.items() if k != "doc"}
    if isinstance(obj, list):
        return [strip_doc(v) for v in obj]
    return obj


def compute_table_hash(table: dict[str, Any]) -> int:
    """SPEC section 3: BLAKE2s-256 of the doc-free canonical JSON, first 4 bytes as a LE u32."""
    canon = json.dumps(strip_doc(table), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return int.from_bytes(hashlib.blake2s(canon.encode("ascii")).digest()[:4], "little")


@dataclass(frozen=True)
class Field:
    """One field of a message (or of a struct record).

    kind: ``"scalar"`` (``count`` scalars, 1 when the table gives none), ``"struct"`` (u8 record
    count <= ``max`` then the records, each ``record`` fields) or ``"bytes"`` (u8 length <= ``max``
    then the bytes).
    """

    name: str
    type: str
    kind: str
    count: int = 1
    max: int = 0
    record: tuple[Field, ...] = ()
    has_count: bool = False

    @property
    def fixed_size(self) -> int:
        """Bytes of a scalar field (all its elements)."""
        return SCALAR_TYPES[self.type][1] * self.count


@dataclass(frozen=True)
class MessageDef:
    """A message of the table, compiled.

    fixed: the scalar fields before the variable one; fixed_struct packs them all at once.
    variable: the trailing struct/bytes field or None. record_struct packs one struct record.
    """

    name: str
    id: int
    sender: str
    delivery: str
    fields: tuple[Field, ...]
    fixed: tuple[Field, ...]
    variable: Field | None
    fixed_struct: struct.Struct
    record_struct: struct.Struct | None

    @property
    def min_payload(self) -> int:
        """Smallest payload in bytes (a variable field counts its length byte only)."""
        return self.fixed_struct.size + (1 if self.variable else 0)

    @property
    def max_payload(self) -> int:
        """Largest payload in bytes (variable field at its maximum)."""
        return self.min_payload + (self.variable.max * self.element_size if self.variable else 0)

    @property
    def element_size(self) -> int:
        """Bytes per record (struct) or 1 (bytes); 0 for a message with no variable field."""
        if self.variable is None:
            return 0
        return self.record_struct.size if self.record_struct is not None else 1


def _scalar_fmt(f: Field) -> str:
    return SCALAR_TYPES[f.type][0] * f.count


def _compile_field(raw: dict[str, Any], where: str) -> Field:
    name, typ = raw["name"], raw["type"]
    if typ == "struct":
        rec = tuple(_compile_field(r, f"{where}.{name}") for r in raw["of"])
        if any(r.kind != "scalar" for r in rec):
            raise ProtocolError("BAD_FIELD", f"messages.json: {where}.{name}: records must hold scalars only")
        return Field(name, typ, "struct", max=int(raw["max"]), record=rec)
    if typ == "bytes":
        return Field(name, typ, "bytes", max=int(raw["max"]))
    if typ not in SCALAR_TYPES:
        raise ProtocolError("BAD_FIELD", f"messages.json: {where}.{name}: unknown type {typ!r}")
    return Field(name, typ, "scalar", count=int(raw.get("count", 1)), has_count="count" in raw)


def _compile_message(raw: dict[str, Any]) -> MessageDef:
    fields = tuple(_compile_field(f, raw["name"]) for f in raw["fields"])
    variable = [f for f in fields if f.kind != "scalar"]
    if len(variable) > 1 or (variable and fields[-1] is not variable[0]):
        raise ProtocolError("BAD_FIELD", f"messages.json: {raw['name']}: a variable field must be the last one")
    var = variable[0] if variable else None
    fixed = tuple(f for f in fields if f.kind == "scalar")
    rec = struct.Struct("<" + "".join(_scalar_fmt(r) for r in var.record)) if var and var.kind == "struct" else None
    return MessageDef(
        name=raw["name"], id=int(raw["id"]), sender=raw["from"], delivery=raw["delivery"], fields=fields,
        fixed=fixed, variable=var, fixed_struct=struct.Struct("<" + "".join(_scalar_fmt(f) for f in fixed)),
        record_struct=rec,
    )


class Table:
    """messages.json compiled: messages by name and id, the hash, and the enum mappings."""

    def __init__(self, raw: dict[str, Any], source: str = "messages.json") -> None:
        self.raw = raw
        self.source = source
        self.hash = compute_table_hash(raw)
        self.magic = int(raw["magic"])
        self.protocol_version = int(raw["protocol_version"])
        self.max_frame_bytes = int(raw["max_frame_bytes"])
        self.flags: dict[str, int] = {k: int(v) for k, v in raw["header_flags"].items()}
        self.flag_mask = 0
        for v in self.flags.values():
            self.flag_mask |= v
        self.messages = tuple(_compile_message(m) for m in raw["messages"])
        self.by_name = {m.name: m for m in self.messages}
        self.by_id = {m.id: m for m in self.messages}
        self.Node = enum.IntEnum("Node", {k: int(v) for k, v in raw["nodes"].items()})
        self.CodecError = enum.IntEnum("CodecError", {e["name"]: int(e["code"]) for e in raw["codec_errors"]})
        self.NackCode = enum.IntEnum("NackCode", {e["name"]: int(e["code"]) for e in raw["nack_codes"]})
        self.StrutState = enum.IntEnum("StrutState", {e["name"]: int(e["code"]) for e in raw["strut_states"]})
        self.FaultBit = enum.IntFlag("FaultBit", {e["name"]: 1 << int(e["bit"]) for e in raw["fault_bits"]})
        self.ConfigParam = enum.IntEnum("ConfigParam", {e["name"]: int(e["code"]) for e in raw["config_params"]})
        self.MessageType = enum.IntEnum("MessageType", {m.name: m.id for m in self.messages})
        self.HeaderFlag = enum.IntFlag("HeaderFlag", dict(self.flags))

    @property
    def tag(self) -> int:
        """Low 16 bits of the table hash (the header's table_tag)."""
        return self.hash & 0xFFFF

    def message(self, name: str) -> MessageDef:
        """The message called `name`, or ProtocolError UNKNOWN_TYPE naming it."""
        try:
            return self.by_name[name]
        except KeyError:
            raise ProtocolError("UNKNOWN_TYPE", f"header.type: no message named {name!r} in {self.source}") from None


def load_table(path: Path | str) -> Table:
    """Read and compile a messages.json."""
    p = Path(path)
    with p.open(encoding="utf-8") as fh:
        raw = json.load(fh)
    if raw.get("version") != 1:
        raise ProtocolError("BAD_VERSION", f"{p}: field 'version' is {raw.get('version')!r}, this codec reads 1")
    return Table(raw, str(p))


@lru_cache(maxsize=1)
def default_table() -> Table:
    """The table this process uses (see table_path)."""
    return load_table(table_path())
