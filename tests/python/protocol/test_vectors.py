"""Golden vectors (protocol/vectors/vectors.json): the Python codec passes every one, and the
committed file is what protocol/tools/make_vectors.py generates."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
from tensegrity_protocol import Frame, ProtocolError, ReplayGuard, decode, default_table, encode

ROOT = Path(__file__).resolve().parents[3]
VECTORS = json.loads((ROOT / "protocol" / "vectors" / "vectors.json").read_text())
KEY = bytes.fromhex(VECTORS["key_hex"])
ERROR_NAMES = {e["name"] for e in default_table().raw["codec_errors"]}


def test_schema_and_coverage():
    assert VECTORS["version"] == 1
    assert KEY == bytes(range(32))
    assert VECTORS["table_hash"] == default_table().hash == 0x8461E489
    types = {v["frame"]["header"]["type"] for v in VECTORS["valid"]}
    assert types == {m.name for m in default_table().messages}, "a message type has no valid vector"
    errors = {v["error"] for v in VECTORS["invalid"]}
    assert errors <= ERROR_NAMES
    assert errors >= {"TRUNCATED", "BAD_MAGIC", "BAD_VERSION", "LENGTH_MISMATCH", "TABLE_MISMATCH", "BAD_MAC",
                      "REPLAY", "UNKNOWN_TYPE", "BAD_FIELD"}
    names = [v["name"] for v in VECTORS["valid"] + VECTORS["invalid"]]
    assert len(names) == len(set(names)), "vector names must be unique"


@pytest.mark.parametrize("vec", VECTORS["valid"], ids=lambda v: v["name"])
def test_valid_vector_decodes_and_reencodes(vec):
    wire = bytes.fromhex(vec["hex"])
    frame = decode(wire, KEY, guard=ReplayGuard())
    assert frame.to_json() == vec["frame"]
    assert encode(Frame.from_json(vec["frame"]), KEY).hex() == vec["hex"]


@pytest.mark.parametrize("vec", VECTORS["invalid"], ids=lambda v: v["name"])
def test_invalid_vector_fails_with_its_code(vec):
    guard = ReplayGuard()
    th = vec.get("receiver_table_hash")
    for before in vec.get("preceded_by", []):
        decode(bytes.fromhex(before), KEY, table_hash=th, guard=guard)
    with pytest.raises(ProtocolError) as err:
        decode(bytes.fromhex(vec["hex"]), KEY, table_hash=th, guard=guard)
    assert err.value.code == vec["error"], err.value.message


def test_committed_vectors_are_up_to_date():
    r = subprocess.run([sys.executable, str(ROOT / "protocol" / "tools" / "make_vectors.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_check_mode_fails_on_a_stale_file(tmp_path):
    stale = tmp_path / "vectors.json"
    stale.write_text((ROOT / "protocol" / "vectors" / "vectors.json").read_text().replace('"BAD_MAC"', '"REPLAY"', 1))
    r = subprocess.run([sys.executable, str(ROOT / "protocol" / "tools" / "make_vectors.py"), "--check",
                        "--out", str(stale)], capture_output=True, text=True)
    assert r.returncode == 1 and "stale" in r.stderr
