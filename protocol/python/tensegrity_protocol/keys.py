"""The robot key: parsing, generation and a fingerprint that names a key without revealing it.

A key is 32 bytes (SPEC section 11). On disk it is 64 hex characters (whitespace ignored) or the
32 raw bytes; `write_new_key` creates a 0600 file of hex.
"""
from __future__ import annotations

import hashlib
import os
import secrets
import string
from pathlib import Path

KEY_BYTES = 32
_HEX = set(string.hexdigits)
FINGERPRINT_CONTEXT = b"tensegrity key fingerprint v1"


class KeyFileError(ValueError):
    """A key that cannot be used; the message names where it came from."""


def parse_key_hex(text: str, where: str) -> bytes:
    """32 bytes from 64 hex characters (whitespace anywhere ignored)."""
    clean = "".join(text.split())
    if len(clean) != 2 * KEY_BYTES or not set(clean) <= _HEX:
        raise KeyFileError(f"{where}: expected {2 * KEY_BYTES} hex characters, got {len(clean)} characters"
                        + ("" if set(clean) <= _HEX else " including non-hex ones"))
    return bytes.fromhex(clean)


def read_key_file(path: Path | str) -> bytes:
    """A key file: exactly 32 raw bytes, or 64 hex characters with any whitespace."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise KeyFileError(f"{p}: cannot read the key file ({exc.strerror})") from None
    if len(data) == KEY_BYTES:
        return data
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise KeyFileError(f"{p}: {len(data)} bytes that are neither 32 raw bytes nor 64 hex characters") from None
    return parse_key_hex(text, str(p))


def fingerprint(key: bytes) -> str:
    """16 hex characters naming `key`: BLAKE2s-64 keyed with it over a fixed context string.

    Safe to print and log: two key files can be compared by their fingerprints without showing
    either key.
    """
    return hashlib.blake2s(FINGERPRINT_CONTEXT, digest_size=8, key=key).hexdigest()


def write_new_key(path: Path | str, force: bool = False) -> bytes:
    """Generate a key with `secrets` and write it as hex to a new file readable only by its owner."""
    p = Path(path)
    key = secrets.token_bytes(KEY_BYTES)
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if force else os.O_EXCL)
    try:
        fd = os.open(p, flags, 0o600)
    except FileExistsError:
        raise KeyFileError(f"{p}: exists; use --force to replace the key (then re-provision every strut)") from None
    except OSError as exc:
        raise KeyFileError(f"{p}: cannot create the key file ({exc.strerror})") from None
    with os.fdopen(fd, "w") as fh:
        os.fchmod(fh.fileno(), 0o600)
        fh.write(key.hex() + "\n")
    return key
