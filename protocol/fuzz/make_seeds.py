#!/usr/bin/env python3
"""Writes the fuzzer's seed corpus from the golden vectors (protocol/vectors/vectors.json).

Seed format (see fuzz_decode.c): one mode byte (bit 0: re-sign every datagram's MAC), then
datagrams, each a little-endian u16 length and its bytes. Seeds: every valid and invalid vector
alone in both modes, each REPLAY vector after its preceded_by frames, and runs of valid frames.
Standard library only.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def seed(mode: int, datagrams: list[bytes]) -> bytes:
    return bytes([mode]) + b"".join(len(d).to_bytes(2, "little") + d for d in datagrams)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path, help="directory to write the seed files into (created)")
    ap.add_argument("--vectors", type=Path, default=ROOT / "protocol" / "vectors" / "vectors.json",
                    help="golden vectors file (default: protocol/vectors/vectors.json)")
    args = ap.parse_args()
    try:
        vec = json.loads(args.vectors.read_text())
    except (OSError, json.JSONDecodeError) as e:
        print(f"make_seeds: {args.vectors}: cannot read the vectors ({e})", file=sys.stderr)
        return 2
    if vec.get("version") != 1:
        print(f"make_seeds: {args.vectors}: field 'version' is {vec.get('version')!r}, expected 1", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = []
    valid = [bytes.fromhex(v["hex"]) for v in vec["valid"]]
    for d in valid + [bytes.fromhex(v["hex"]) for v in vec["invalid"]]:
        seeds += [seed(0, [d]), seed(1, [d])]
    for v in vec["invalid"]:
        if v.get("preceded_by"):
            seeds.append(seed(0, [bytes.fromhex(h) for h in v["preceded_by"]] + [bytes.fromhex(v["hex"])]))
    for i in range(0, len(valid), 8):
        seeds.append(seed(0, valid[i:i + 8]))
    for i, s in enumerate(seeds):
        (args.out / f"seed_{i:03d}").write_bytes(s)
    print(f"make_seeds: wrote {len(seeds)} seeds to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
