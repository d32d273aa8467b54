"""Fixtures of the C-vs-Python cross-checks: the C tools built by CMake, the golden vectors, the key.

The C binaries live at build/host/protocol/c/ (scripts/test.sh builds them before pytest runs).
When one is missing these tests FAIL under CI=true and are skipped elsewhere (build first:
`cmake -S . -B build/host -G Ninja && cmake --build build/host -j2`).
"""
from __future__ import annotations

import json
import math
import os
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[3]
C_BUILD = REPO / "build" / "host" / "protocol" / "c"
VECTORS = REPO / "protocol" / "vectors" / "vectors.json"
MESSAGES = REPO / "protocol" / "messages.json"


def _binary(name: str) -> Path:
    path = C_BUILD / name
    if path.is_file() and os.access(path, os.X_OK):
        return path
    msg = f"{path.relative_to(REPO)} is not built (cmake -S . -B build/host -G Ninja && cmake --build build/host)"
    if os.environ.get("CI") == "true":
        pytest.fail(msg)
    pytest.skip(msg)


@dataclass
class Result:
    """Outcome of one tg-proto run."""

    rc: int
    out: str
    err: str

    @property
    def code(self) -> str | None:
        """The CODE_NAME of `error: <CODE_NAME>: ...` on stderr, or None."""
        first = self.err.strip().splitlines()[0] if self.err.strip() else ""
        return first.split(":")[1].strip() if first.startswith("error:") else None


class TgProto:
    """Runs the C command line `tg-proto`."""

    def __init__(self, path: Path, key_hex: str) -> None:
        self.path = path
        self.key_hex = key_hex

    def run(self, *args: str, stdin: str = "", env: dict[str, str] | None = None) -> Result:
        full_env = {k: v for k, v in os.environ.items() if k != "TG_KEY_HEX"}
        full_env.update(env or {})
        r = subprocess.run([str(self.path), *args], input=stdin, capture_output=True, text=True, env=full_env,
                           timeout=30)
        return Result(r.returncode, r.stdout, r.stderr)

    def decode(self, hex_text: str, table_hash: int | None = None) -> Result:
        extra = [] if table_hash is None else ["--table-hash", str(table_hash)]
        return self.run("decode", "--key-hex", self.key_hex, *extra, "-", stdin=hex_text)

    def encode(self, frame_json: dict) -> Result:
        return self.run("encode", "--key-hex", self.key_hex, "-", stdin=json.dumps(frame_json))


@pytest.fixture(scope="session")
def vectors() -> dict:
    return json.loads(VECTORS.read_text())


@pytest.fixture(scope="session")
def key(vectors: dict) -> bytes:
    return bytes.fromhex(vectors["key_hex"])


@pytest.fixture(scope="session")
def tg_proto(vectors: dict) -> TgProto:
    return TgProto(_binary("tg-proto"), vectors["key_hex"])


@pytest.fixture(scope="session")
def tg_blake2s() -> Path:
    return _binary("tg-blake2s")


@pytest.fixture(scope="session")
def table() -> dict:
    return json.loads(MESSAGES.read_text())


# ---- comparison of two FRAME_JSON values: exact for integers and strings, numerically for f32.
# The C CLI prints f32 with "%.9g" and the Python codec the shortest repr; both must denote the
# same binary32 (NaN matches NaN).


def f32_bits(x: float) -> bytes:
    return struct.pack("<f", x)


def same_frame_json(a: Any, b: Any, where: str = "frame") -> str | None:
    """None when a and b are the same FRAME_JSON value, else where and how they differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return f"{where}: keys {list(a)} != {list(b)}"
        for k in a:
            d = same_frame_json(a[k], b[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = same_frame_json(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, bool) or isinstance(b, bool):
        return None if a is b else f"{where}: {a!r} != {b!r}"
    if isinstance(a, int) and isinstance(b, int):
        return None if a == b else f"{where}: {a} != {b}"
    if isinstance(a, int | float) and isinstance(b, int | float):
        fa, fb = float(a), float(b)
        if math.isnan(fa) and math.isnan(fb):
            return None
        return None if f32_bits(fa) == f32_bits(fb) else f"{where}: {a!r} != {b!r} (as f32)"
    return None if a == b else f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="session")
def same_json():
    """same_frame_json(a, b) -> None when equal, else a description of the first difference."""
    return same_frame_json
