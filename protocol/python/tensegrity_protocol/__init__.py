"""Python codec of the tensegrity strut wire protocol (see protocol/SPEC.md).

Typical use::

    from tensegrity_protocol import Frame, Header, ReplayGuard, decode, encode
    wire = encode(Frame(Header("HEARTBEAT", src=0, dst=15, seq=1, boot_id=7, counter=1),
                        {"base_time_ms": 1000}), key)
    frame = decode(wire, key, guard=ReplayGuard())
"""
from tensegrity_protocol.codec import compute_mac, decode, decode_payload, encode, encode_payload, frame_size
from tensegrity_protocol.endpoint import Endpoint
from tensegrity_protocol.errors import ProtocolError
from tensegrity_protocol.frame import Frame, Header, frame_from_json, frame_to_json, shortest_f32
from tensegrity_protocol.replay import ReplayGuard
from tensegrity_protocol.seq import seq_diff, seq_newer, seq_next
from tensegrity_protocol.table import Table, compute_table_hash, default_table, load_table

__all__ = [
    "Endpoint", "Frame", "Header", "ProtocolError", "ReplayGuard", "Table", "compute_mac", "compute_table_hash", "decode",
    "decode_payload", "default_table", "encode", "encode_payload", "frame_from_json", "frame_size",
    "frame_to_json", "load_table", "seq_diff", "seq_newer", "seq_next", "shortest_f32",
]
