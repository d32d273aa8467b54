"""Hypothesis strategies for valid frames of every message type, built from the message table."""
from hypothesis import strategies as st
from tensegrity_protocol import Frame, Header, default_table
from tensegrity_protocol.table import SCALAR_TYPES, Field

T = default_table()


def scalar(typ: str) -> st.SearchStrategy:
    if typ == "f32":
        return st.floats(width=32, allow_nan=False)
    lo, hi = SCALAR_TYPES[typ][2]
    return st.integers(int(lo), int(hi))


def field_value(f: Field) -> st.SearchStrategy:
    if f.kind == "bytes":
        return st.binary(max_size=f.max)
    if f.kind == "struct":
        return st.lists(st.fixed_dictionaries({r.name: field_value(r) for r in f.record}), max_size=f.max)
    if f.has_count:
        return st.lists(scalar(f.type), min_size=f.count, max_size=f.count)
    return scalar(f.type)


def headers(name: str) -> st.SearchStrategy:
    return st.builds(Header, type=st.just(name), src=st.integers(0, 255), dst=st.integers(0, 255),
                     seq=st.integers(0, 0xFFFF), ack_seq=st.integers(0, 0xFFFF),
                     flags=st.integers(0, T.flag_mask), boot_id=st.integers(0, 0xFFFFFFFF),
                     counter=st.integers(0, 0xFFFFFFFF))


def frames_of(name: str) -> st.SearchStrategy:
    m = T.message(name)
    return st.builds(Frame, headers(name), st.fixed_dictionaries({f.name: field_value(f) for f in m.fields}))


frames = st.sampled_from([m.name for m in T.messages]).flatmap(frames_of)
