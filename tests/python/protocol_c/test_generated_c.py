"""The C codec's generated files are what protocol/tools/gen_c.py writes now, and its table hash
is the one SPEC section 3 defines (the Python codec's, 0x8461e489 for this session's table)."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from tensegrity_protocol import default_table

REPO = Path(__file__).resolve().parents[3]
GEN = REPO / "protocol" / "tools" / "gen_c.py"


def test_generated_files_are_up_to_date():
    r = subprocess.run([sys.executable, str(GEN), "--check"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_c_table_hash_is_the_spec_hash():
    header = (REPO / "protocol" / "c" / "include" / "tg_proto_gen.h").read_text()
    m = re.search(r"#define TG_TABLE_HASH 0x([0-9a-f]{8})u", header)
    assert m, "TG_TABLE_HASH missing from tg_proto_gen.h"
    assert int(m.group(1), 16) == default_table().hash
    r = subprocess.run([sys.executable, str(GEN), "--print-hash"], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == f"0x{default_table().hash:08x}"


def test_error_enum_names_follow_codec_errors(table):
    header = (REPO / "protocol" / "c" / "include" / "tg_proto_gen.h").read_text()
    for e in table["codec_errors"]:
        cname = "TG_OK" if e["name"] == "OK" else f"TG_ERR_{e['name']}"
        assert re.search(rf"^\s+{cname} = {e['code']},", header, re.M), cname
