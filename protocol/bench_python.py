#!/usr/bin/env python3
"""Time the Python codec on one TELEMETRY frame: decode + MAC verify (+ replay guard), and encode.

    .venv/bin/python protocol/bench_python.py [--frames N]

Prints microseconds per frame (best of 5 repeats of N frames each).
"""
from __future__ import annotations

import argparse
import json
import timeit
from pathlib import Path

from tensegrity_protocol import Frame, ReplayGuard, decode, encode

VECTORS = Path(__file__).resolve().parent / "vectors" / "vectors.json"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=20000, help="frames per repeat (default 20000)")
    args = p.parse_args()
    doc = json.loads(VECTORS.read_text())
    key = bytes.fromhex(doc["key_hex"])
    vec = next(v for v in doc["valid"] if v["frame"]["header"]["type"] == "TELEMETRY")
    wire = bytes.fromhex(vec["hex"])
    frame = Frame.from_json(vec["frame"])
    frames = [encode(Frame.from_json({**vec["frame"], "header": {**vec["frame"]["header"], "counter": i + 1}}), key)
              for i in range(args.frames)]

    def with_guard() -> None:
        g = ReplayGuard()
        for w in frames:
            decode(w, key, guard=g)

    n = args.frames
    rows = {
        "decode + verify": min(timeit.repeat(lambda: decode(wire, key), number=n, repeat=5)) / n,
        "decode + verify + replay guard": min(timeit.repeat(with_guard, number=1, repeat=5)) / n,
        "encode (with MAC)": min(timeit.repeat(lambda: encode(frame, key), number=n, repeat=5)) / n,
    }
    print(f"TELEMETRY frame, {len(wire)} bytes, {n} frames per repeat, best of 5")
    for name, sec in rows.items():
        print(f"  {name:<32} {sec * 1e6:7.2f} us/frame  ({1 / sec:,.0f} frames/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
