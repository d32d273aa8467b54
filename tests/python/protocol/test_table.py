"""The message table: its hash, its enum mappings and the frame-size budget of SPEC section 10."""
import json
from pathlib import Path

import pytest
from tensegrity_protocol import ProtocolError, compute_table_hash, default_table, frame_size, load_table
from tensegrity_protocol.table import table_path

ROOT = Path(__file__).resolve().parents[3]
REFERENCE = ROOT / "base_station" / "tensegrity_base" / "data" / "reference"
T = default_table()


def test_table_hash_is_the_published_value():
    assert T.hash == 0x8461E489
    assert T.tag == 0xE489
    assert table_path().resolve() == (ROOT / "protocol" / "messages.json").resolve()


def test_doc_text_does_not_change_the_hash_but_a_field_does():
    raw = json.loads((ROOT / "protocol" / "messages.json").read_text())
    raw["messages"][0]["doc"] = "rewritten commentary"
    raw["doc"] = "other words"
    assert compute_table_hash(raw) == 0x8461E489
    raw["messages"][2]["fields"][0]["type"] = "u16"
    assert compute_table_hash(raw) != 0x8461E489


def test_packaged_copy_if_any_is_identical():
    copy = ROOT / "protocol" / "python" / "tensegrity_protocol" / "messages.json"
    if copy.exists():
        assert copy.read_bytes() == (ROOT / "protocol" / "messages.json").read_bytes()


def test_unknown_table_version_is_rejected(tmp_path):
    raw = json.loads((ROOT / "protocol" / "messages.json").read_text())
    raw["version"] = 2
    p = tmp_path / "messages.json"
    p.write_text(json.dumps(raw))
    with pytest.raises(ProtocolError) as err:
        load_table(p)
    assert str(p) in err.value.message and "version" in err.value.message


@pytest.mark.parametrize("section,enum_name,key", [
    ("codec_errors", "CodecError", "code"), ("nack_codes", "NackCode", "code"),
    ("strut_states", "StrutState", "code"), ("config_params", "ConfigParam", "code"),
])
def test_enum_mappings_round_trip(section, enum_name, key):
    enum = getattr(T, enum_name)
    entries = T.raw[section]
    assert len(enum) == len(entries)
    for e in entries:
        assert enum[e["name"]].value == e[key]
        assert enum(e[key]).name == e["name"]


def test_node_fault_and_flag_mappings_round_trip():
    for name, code in T.raw["nodes"].items():
        assert T.Node[name] == code and T.Node(code).name == name
    for e in T.raw["fault_bits"]:
        assert T.FaultBit[e["name"]] == 1 << e["bit"] and T.FaultBit(1 << e["bit"]).name == e["name"]
    for name, bit in T.raw["header_flags"].items():
        assert T.HeaderFlag[name] == bit and T.HeaderFlag(bit).name == name
    for m in T.messages:
        assert T.MessageType(m.id).name == m.name and T.by_id[m.id] is T.by_name[m.name]


def test_sizes_meet_the_budget():
    assert frame_size("TELEMETRY") <= 64, "telemetry must fit in 64 bytes"
    gaits = json.loads((REFERENCE / "robot_3bar.json").read_text())["gaits_normalised"]
    longest = max(len(gaits[name]) for name in ("roll", "cw", "ccw"))  # published gaits: 3, 4, 4 steps
    assert longest == 4
    assert frame_size("LOAD_PRIMITIVE", longest) <= T.max_frame_bytes
    for m in T.messages:
        biggest = frame_size(m.name, m.variable.max if m.variable else 0)
        assert biggest <= T.max_frame_bytes == 256, m.name


def test_frame_size_rejects_a_count_above_max():
    with pytest.raises(ProtocolError) as err:
        frame_size("LOG", 65)
    assert err.value.code == "BAD_FIELD" and "LOG.text" in err.value.message


def test_spec_size_table_matches_the_codec():
    spec = (ROOT / "protocol" / "SPEC.md").read_text()
    section = spec[spec.index("## 10. Frame sizes"):spec.index("## 11.")]
    rows = [r.split("|")[1:-1] for r in section.splitlines() if r.startswith("| ") and r[2:3].isupper()]
    assert {r[0].strip() for r in rows} == {m.name for m in T.messages}
    for name, mid, sender, delivery, size in (map(str.strip, r) for r in rows):
        m = T.message(name)
        assert (int(mid), sender, delivery) == (m.id, m.sender, m.delivery), name
        assert int(size.split()[0]) == frame_size(name), name
        if m.variable is not None:
            assert f"+ {m.element_size} per" in size and f"{frame_size(name, m.variable.max)} for {m.variable.max}" \
                in size, name
