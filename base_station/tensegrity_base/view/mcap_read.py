"""Reading run.mcap back with the `mcap` library's reader, keeping what is readable.

A run killed mid-way leaves an MCAP without its summary section (or cut inside a record): the
reader then goes record by record from the start and stops at the first damaged one, reporting
the file and the byte offset; everything before it is returned.
"""
from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tensegrity_base.errors import InputError


@dataclass
class McapContents:
    """What a run.mcap holds: per topic its schema name and encoding, message counts, the JSON
    messages decoded (topics with message_encoding json, when asked for), and problems found."""

    path: Path
    channels: dict[str, dict[str, str]] = field(default_factory=dict)
    counts: Counter = field(default_factory=Counter)
    json_messages: dict[str, list[Any]] = field(default_factory=dict)
    raw: dict[str, list[bytes]] = field(default_factory=dict)
    schema_data: dict[str, bytes] = field(default_factory=dict)  # per topic: its schema's bytes
    log_times_ns: dict[str, list[int]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)  # MCAP metadata records by name
    problems: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return not self.problems


def read_mcap(path: Path | str, decode_json: bool = True, keep_raw: tuple[str, ...] = ()) -> McapContents:
    """Every message of `path` (record by record, so a truncated file gives what it has);
    `keep_raw`: topics whose message bytes to keep (e.g. "/camera/image")."""
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such MCAP file")
    out = McapContents(p)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with p.open("rb") as f:
        reader = StreamReader(f, skip_magic=False)
        where = 0
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    sc = schemas.get(rec.schema_id)
                    out.channels[rec.topic] = {"schema": sc.name if sc else "", "schema_encoding": sc.encoding if sc else "",
                                               "message_encoding": rec.message_encoding}
                    out.schema_data[rec.topic] = bytes(sc.data) if sc else b""
                elif isinstance(rec, Metadata):
                    out.metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        out.problems.append(f"{p}: byte {where}: a message on channel {rec.channel_id}, "
                                            "which no channel record announced; skipped")
                        continue
                    out.counts[ch.topic] += 1
                    out.log_times_ns.setdefault(ch.topic, []).append(rec.log_time)
                    if decode_json and ch.message_encoding == "json":
                        try:
                            out.json_messages.setdefault(ch.topic, []).append(json.loads(rec.data))
                        except ValueError as exc:
                            out.problems.append(f"{p}: {ch.topic} message {out.counts[ch.topic]}: not JSON ({exc})")
                    if ch.topic in keep_raw:
                        out.raw.setdefault(ch.topic, []).append(bytes(rec.data))
                where = f.tell()
        except Exception as exc:  # noqa: BLE001 - the mcap reader raises struct.error, McapError, EOFError ... on damage
            total = p.stat().st_size
            out.problems.append(f"{p}: damaged or cut short after byte {where} of {total} ({type(exc).__name__}: "
                                f"{exc}); kept the {sum(out.counts.values())} messages before it")
    return out


def decode_protobuf(contents: McapContents, topic: str) -> list[Any]:
    """The kept raw messages of a protobuf `topic` (read_mcap's keep_raw) as protobuf messages,
    built from the FileDescriptorSet the MCAP carries as the schema (needs the `protobuf` package)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(contents.schema_data[topic])
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(contents.channels[topic]["schema"]))
    return [cls.FromString(b) for b in contents.raw.get(topic, [])]
