"""Serial-number arithmetic for the 16-bit `seq` (SPEC section 5, RFC 1982)."""
from __future__ import annotations

SEQ_MOD = 1 << 16


def seq_diff(a: int, b: int) -> int:
    """(int16_t)(a - b): positive when `a` is newer than `b`, in -32768..32767."""
    d = (a - b) & 0xFFFF
    return d - SEQ_MOD if d >= 0x8000 else d


def seq_newer(a: int, b: int) -> bool:
    """True when seq `a` is newer than seq `b` (65535 -> 0 is one step forward)."""
    return seq_diff(a, b) > 0


def seq_next(a: int) -> int:
    """The seq after `a`, wrapping 65535 -> 0."""
    return (a + 1) & 0xFFFF
