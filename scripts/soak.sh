#!/usr/bin/env bash
# Fault soak of the SIL twin (not run in CI): 30 minutes of closed-loop navigation over random
# courses with 20 % datagram loss each way, reordering, duplication and 0-50 ms jitter, then a
# summary (frames lost and recovered, faults, primitives, complete records, no motor without a
# heartbeat, step skew). Options go to scripts/soak.py (`bash scripts/soak.sh --help`), e.g.
#   bash scripts/soak.sh --minutes 5 --out runs/soak.json
# Needs strut-sil: cmake -S . -B build/host -G Ninja && cmake --build build/host
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
[ -x "$PY" ] || PY=python3
exec "$PY" scripts/soak.py "$@"
