"""The C BLAKE2s (protocol/c/src/tg_blake2s.c, via the test driver tg-blake2s) against Python's
hashlib.blake2s: every digest length 1..32, key lengths 0..32, messages around the 64-byte
block boundaries and random ones; plus the frame MAC's shape (digest 8, 32-byte key)."""
from __future__ import annotations

import hashlib
import random
import subprocess


def _c_digests(binary, cases: list[tuple[int, bytes, bytes]]) -> list[str]:
    lines = "".join(f"{d} {k.hex() or '-'} {m.hex() or '-'}\n" for d, k, m in cases)
    r = subprocess.run([str(binary)], input=lines, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_blake2s_matches_hashlib(tg_blake2s):
    rng = random.Random(7693)
    cases: list[tuple[int, bytes, bytes]] = []
    for d in range(1, 33):
        for klen in (0, 1, 16, 31, 32):
            cases.append((d, rng.randbytes(klen), rng.randbytes(rng.randint(0, 200))))
    for mlen in (0, 1, 55, 56, 63, 64, 65, 127, 128, 129, 191, 192, 193, 255, 256, 257, 1000):
        for klen in (0, 32):
            cases.append((32, rng.randbytes(klen), rng.randbytes(mlen)))
    for _ in range(200):  # the MAC's shape: digest 8, the 32-byte robot key, 26..256-byte inputs
        cases.append((8, rng.randbytes(32), rng.randbytes(rng.randint(26, 256))))
    got = _c_digests(tg_blake2s, cases)
    assert len(got) == len(cases)
    for (d, k, m), g in zip(cases, got, strict=True):
        assert g == hashlib.blake2s(m, digest_size=d, key=k).hexdigest(), (d, k.hex(), m.hex())


def test_blake2s_driver_refuses_bad_lengths(tg_blake2s):
    for line in ("0 - 00\n", "33 - 00\n", f"32 {'00' * 33} 00\n"):
        r = subprocess.run([str(tg_blake2s)], input=line, capture_output=True, text=True, timeout=30)
        assert r.returncode == 1 and "out of range" in r.stderr, line
