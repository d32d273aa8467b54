"""The robot key and the base station's boot id (protocol SPEC section 4).

Key file: the robot's 32-byte key as 64 hexadecimal digits (whitespace ignored), the same file
the struts (or strut-sil --key-file) read; parsing is tensegrity_protocol.keys'. Boot id: strictly increasing across base
station restarts: max(Unix time in seconds, last persisted + 1), persisted in a small state file.
"""
from __future__ import annotations

import os
import secrets
import time
from pathlib import Path

from tensegrity_protocol.keys import KeyFileError, read_key_file

from tensegrity_base.errors import InputError

KEY_BYTES = 32


def load_key(path: Path | str) -> bytes:
    """Read a key file (64 hex digits, or 32 raw bytes) with the protocol package's reader;
    InputError names the file and what is wrong."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: key file not found (copy the robot's key here; the struts hold the same key)")
    try:
        return read_key_file(p)
    except KeyFileError as exc:
        raise InputError(str(exc)) from None


def write_key(path: Path | str, key: bytes | None = None) -> bytes:
    """Write `key` (default: a fresh random one) to `path` as hex, readable by the owner only.

    The file is created with mode 0600 (os.open with the mode: never a moment when others may
    read it, whatever the umask) under a temporary name beside it and renamed over `path`, so an
    existing key file with looser permissions is replaced, not rewritten in place."""
    key = secrets.token_bytes(KEY_BYTES) if key is None else key
    if len(key) != KEY_BYTES:
        raise ValueError(f"key must be {KEY_BYTES} bytes")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        os.fchmod(fd, 0o600)  # the umask can only remove bits; this states the intent
        os.write(fd, (key.hex() + "\n").encode("ascii"))
        os.fsync(fd)
    except BaseException:
        os.close(fd)
        tmp.unlink(missing_ok=True)
        raise
    os.close(fd)
    os.replace(tmp, p)
    return key


def default_state_dir() -> Path:
    """Where the base station keeps its boot counter ($TG_BASE_STATE or ~/.local/state/tensegrity-base)."""
    env = os.environ.get("TG_BASE_STATE")
    return Path(env) if env else Path.home() / ".local" / "state" / "tensegrity-base"


def next_boot_id(state_dir: Path | None = None) -> int:
    """A boot id greater than every earlier one from this state dir (u32)."""
    d = state_dir or default_state_dir()
    d.mkdir(parents=True, exist_ok=True)
    f = d / "boot_id"
    last = 0
    if f.is_file():
        try:
            last = int(f.read_text().strip() or 0)
        except ValueError:
            last = 0
    boot = max(int(time.time()), last + 1) & 0xFFFFFFFF
    tmp = f.with_suffix(".tmp")
    tmp.write_text(str(boot))
    tmp.replace(f)
    return boot
