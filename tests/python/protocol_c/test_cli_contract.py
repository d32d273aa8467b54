"""`tg-proto` follows the shared command-line contract, and agrees with the Python
`tensegrity-proto` on exit status and error code for the same inputs."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

HELLO = {"header": {"type": "HEARTBEAT", "src": 0, "dst": 15, "seq": 3, "ack_seq": 0, "flags": 0,
                    "boot_id": 7, "counter": 2}, "message": {"base_time_ms": 1000}}


def _python_cli(args: list[str], stdin: str, env: dict[str, str] | None = None):
    import os

    full_env = {k: v for k, v in os.environ.items() if k != "TG_KEY_HEX"}
    full_env.update(env or {})
    r = subprocess.run([sys.executable, "-m", "tensegrity_protocol.cli", *args], input=stdin, capture_output=True,
                       text=True, env=full_env, timeout=60)
    code = r.stderr.split(":")[1].strip() if r.stderr.startswith("error:") else None
    return r.returncode, r.stdout, code


def test_key_from_hex_file_raw_file_and_environment(tg_proto, vectors, tmp_path):
    want = tg_proto.encode(HELLO)
    assert want.rc == 0
    hex_file = tmp_path / "key.hex"
    hex_file.write_text(" ".join(vectors["key_hex"][i:i + 8] for i in range(0, 64, 8)) + "\n")
    raw_file = tmp_path / "key.bin"
    raw_file.write_bytes(bytes.fromhex(vectors["key_hex"]))
    for args, env in ((["--key-file", str(hex_file)], None), (["--key-file", str(raw_file)], None),
                      ([], {"TG_KEY_HEX": vectors["key_hex"]}), ([f"--key-hex={vectors['key_hex']}"], None)):
        r = tg_proto.run("encode", *args, "-", stdin=json.dumps(HELLO), env=env)
        assert (r.rc, r.out) == (0, want.out), (args, r.err)


@pytest.mark.parametrize("args, words", [
    ([], "give a command"),
    (["encode"], "no key"),
    (["frobnicate", "--key-hex", "00" * 32], "unknown command"),
    (["encode", "--key-hex", "00" * 31], "64 hex characters"),
    (["encode", "--key-hex", "00" * 32, "--key-file", "/nonexistent"], "only one of"),
    (["decode", "--key-hex", "00" * 32, "--table-hash", "banana"], "--table-hash"),
    (["decode", "--key-hex", "00" * 32, "--table-hash", str(2**32)], "outside"),
    (["encode", "--key-hex", "00" * 32, "/nonexistent/frame.json"], "cannot read"),
    (["decode", "--key-hex", "00" * 32, "--bogus"], "unknown option"),
    (["decode", "--key-file"], "needs a value"),
])
def test_usage_errors_exit_2_with_plain_words(tg_proto, args, words):
    r = tg_proto.run(*args)
    assert r.rc == 2, (args, r.err)
    assert r.err.startswith("error: USAGE: ") and words in r.err, r.err
    assert r.out == ""


def test_help_names_every_option(tg_proto):
    r = tg_proto.run("--help")
    assert r.rc == 0
    for opt in ("encode", "decode", "--key-hex", "--key-file", "--table-hash", "TG_KEY_HEX", "FILE|-", "HEX|-"):
        assert opt in r.out, opt


def test_decode_reads_stdin_and_argument_alike(tg_proto, vectors):
    hx = vectors["valid"][0]["hex"]
    a = tg_proto.run("decode", "--key-hex", vectors["key_hex"], hx)
    b = tg_proto.run("decode", "--key-hex", vectors["key_hex"], stdin=" ".join(hx[i:i + 2] for i in range(0, len(hx), 2)))
    assert a.rc == b.rc == 0 and a.out == b.out
    obj = json.loads(a.out)
    assert list(obj) == ["header", "message"]
    assert list(obj["header"]) == ["type", "src", "dst", "seq", "ack_seq", "flags", "boot_id", "counter"]


@pytest.mark.parametrize("cmd, stdin", [
    ("decode", "zz"),                                             # not hex
    ("decode", "544"),                                            # odd number of digits
    ("decode", ""),                                               # empty datagram: TRUNCATED
    ("encode", "{not json"),                                      # BAD_FIELD
    ("encode", json.dumps({"header": {"type": "NOPE"}})),         # UNKNOWN_TYPE
    ("encode", json.dumps({"header": {"type": "ARM", "flags": 8}})),             # reserved flag bit
    ("encode", json.dumps({"header": {"type": "HEARTBEAT"}, "message": {}})),     # missing field
    ("encode", json.dumps({"header": {"type": "HEARTBEAT"}, "message": {"base_time_ms": -1}})),
    ("encode", json.dumps({"header": {"type": "HEARTBEAT"}, "message": {"base_time_ms": 1.5}})),
    ("encode", json.dumps({"header": {"type": "HEARTBEAT"}, "message": {"base_time_ms": 1, "x": 2}})),
    ("encode", json.dumps({"header": {"type": "HEARTBEAT", "seq": 65536}, "message": {"base_time_ms": 1}})),
    ("encode", json.dumps({"header": {"type": "LOG"}, "message": {"level": 0, "code": 0, "text": "zz"}})),
    ("encode", json.dumps({"header": {"type": "LOG"}, "message": {"level": 0, "code": 0, "text": "00" * 65}})),
    ("encode", json.dumps({"header": {"type": "CONFIG"}, "message": {"op": 0, "entries": [
        {"param": 1, "index": 0, "value": 1e39}]}})),               # does not fit in f32
    ("encode", json.dumps({"header": {"type": "TELEMETRY", "src": 1}, "message": {}})),
    ("encode", json.dumps({"header": {"type": "ARM"}})),           # fine: no fields, no message
])
def test_errors_agree_with_the_python_cli(tg_proto, vectors, cmd, stdin):
    key = vectors["key_hex"]
    r = tg_proto.run(cmd, "--key-hex", key, "-", stdin=stdin)
    py_rc, py_out, py_code = _python_cli([cmd, "--key-hex", key, "-"], stdin)
    assert (r.rc, r.code) == (py_rc, py_code), (r.err, py_code)
    if r.rc == 0:
        assert r.out == py_out
    else:
        assert r.err.startswith(f"error: {r.code}: ")
