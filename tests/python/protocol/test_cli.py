"""`tensegrity-proto` as a user runs it: round trips, the error line and exit codes, key files."""
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
VECTORS = json.loads((ROOT / "protocol" / "vectors" / "vectors.json").read_text())
KEY_HEX = VECTORS["key_hex"]
EXE = shutil.which("tensegrity-proto", path=str(Path(sys.executable).parent))


def run(*args, stdin="", env_key=None):
    env = {k: v for k, v in os.environ.items() if k != "TG_KEY_HEX"}
    if env_key:
        env["TG_KEY_HEX"] = env_key
    cmd = [EXE] if EXE else [sys.executable, "-m", "tensegrity_protocol.cli"]
    return subprocess.run([*cmd, *args], input=stdin, capture_output=True, text=True, env=env)


def test_console_script_is_installed():
    assert EXE, "tensegrity-proto is not on the venv's PATH: pip install -e protocol/python"


def test_encode_then_decode_round_trip(tmp_path):
    vec = next(v for v in VECTORS["valid"] if v["frame"]["header"]["type"] == "LOAD_PRIMITIVE")
    src = tmp_path / "frame.json"
    src.write_text(json.dumps(vec["frame"]))
    enc = run("encode", "--key-hex", KEY_HEX, str(src))
    assert enc.returncode == 0, enc.stderr
    assert enc.stdout.strip() == vec["hex"]
    dec = run("decode", "--key-hex", KEY_HEX, "-", stdin=enc.stdout)
    assert dec.returncode == 0, dec.stderr
    assert len(dec.stdout.strip().splitlines()) == 1
    out = json.loads(dec.stdout)
    assert out == vec["frame"]
    assert list(out["header"]) == ["type", "src", "dst", "seq", "ack_seq", "flags", "boot_id", "counter"]
    assert list(out["message"]) == ["primitive_id", "flags", "steps"]


def test_key_from_environment_and_from_files(tmp_path):
    vec = VECTORS["valid"][0]
    assert json.loads(run("decode", vec["hex"], env_key=KEY_HEX).stdout) == vec["frame"]
    hex_file = tmp_path / "key.hex"
    hex_file.write_text(KEY_HEX[:30] + "\n  " + KEY_HEX[30:] + "\n")
    raw_file = tmp_path / "key.bin"
    raw_file.write_bytes(bytes.fromhex(KEY_HEX))
    for f in (hex_file, raw_file):
        r = run("decode", "--key-file", str(f), vec["hex"])
        assert r.returncode == 0 and json.loads(r.stdout) == vec["frame"], r.stderr


@pytest.mark.parametrize("vec", [v for v in VECTORS["invalid"] if "preceded_by" not in v][::3],
                         ids=lambda v: v["name"])
def test_decode_errors_print_the_code_and_exit_1(vec):
    args = ["decode", "--key-hex", KEY_HEX, vec["hex"] or "-"]
    if "receiver_table_hash" in vec:
        args[1:1] = ["--table-hash", str(vec["receiver_table_hash"])]
    r = run(*args)
    assert r.returncode == 1
    assert r.stdout == ""
    assert r.stderr.startswith(f"error: {vec['error']}: ") and len(r.stderr.splitlines()) == 1


def test_bad_field_value_names_it():
    frame = {"header": {"type": "ESTOP", "src": 0, "dst": 15}, "message": {"reason": 300}}
    r = run("encode", "--key-hex", KEY_HEX, stdin=json.dumps(frame))
    assert r.returncode == 1 and r.stderr.startswith("error: BAD_FIELD: ") and "reason" in r.stderr


def test_not_json_and_not_hex_are_input_errors():
    r = run("encode", "--key-hex", KEY_HEX, stdin="{oops")
    assert r.returncode == 1 and r.stderr.startswith("error: BAD_FIELD: stdin: not JSON")
    r = run("decode", "--key-hex", KEY_HEX, "zz")
    assert r.returncode == 1 and r.stderr.startswith("error: BAD_FIELD: ")


@pytest.mark.parametrize("args,words", [
    (["decode", VECTORS["valid"][0]["hex"]], "no key"),
    (["decode", "--key-hex", "abcd", "00"], "--key-hex: expected 64 hex characters"),
    (["decode", "--key-file", "/nonexistent/key", "00"], "/nonexistent/key"),
    (["decode", "--key-hex", KEY_HEX, "--table-hash", "banana", "00"], "--table-hash"),
    (["encode", "--key-hex", KEY_HEX, "/nonexistent/frame.json"], "/nonexistent/frame.json"),
])
def test_usage_errors_exit_2(args, words):
    r = run(*args)
    assert r.returncode == 2 and r.stderr.startswith("error: USAGE: ") and words in r.stderr


def test_both_key_options_is_a_usage_error():
    r = run("decode", "--key-hex", KEY_HEX, "--key-file", "x", "00")
    assert r.returncode == 2 and "not allowed with" in r.stderr


def test_keygen_writes_an_owner_only_key_and_refuses_to_overwrite(tmp_path):
    path = tmp_path / "robot.key"
    r = run("keygen", str(path))
    assert r.returncode == 0, r.stderr
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    key_hex = path.read_text().strip()
    assert len(bytes.fromhex(key_hex)) == 32
    fp = run("fingerprint", "--key-file", str(path)).stdout.strip()
    assert len(fp) == 16 and fp in r.stdout and key_hex not in r.stdout
    again = run("keygen", str(path))
    assert again.returncode == 2 and "exists" in again.stderr
    assert path.read_text().strip() == key_hex
    assert run("keygen", "--force", str(path)).returncode == 0
    assert path.read_text().strip() != key_hex


def test_sizes_lists_every_message():
    r = run("sizes", "--json")
    rows = {row["type"]: row for row in json.loads(r.stdout)["messages"]}
    assert rows["TELEMETRY"]["frame_bytes"] == 64
    assert len(rows) == len({v["frame"]["header"]["type"] for v in VECTORS["valid"]})


def test_help_explains_every_option():
    for sub in ("encode", "decode", "keygen", "fingerprint", "sizes"):
        r = run(sub, "--help")
        assert r.returncode == 0
    text = run("decode", "--help").stdout
    for opt in ("--key-hex", "--key-file", "--table-hash", "HEX|-"):
        assert opt in text
