#!/usr/bin/env bash
# The longer fuzzing run of the codec's decoder and replay guard (default 10 minutes): builds the
# libFuzzer harness if needed, then runs protocol/fuzz/run_fuzz.sh and prints the execution count.
#   protocol/fuzz/run_long.sh [SECONDS]      (default 600; corpus kept in build/fuzz/)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
seconds="${1:-600}"
case "$seconds" in -h|--help) sed -n '2,4p' "$0"; exit 0 ;; esac
cd "$root"
if [ ! -f build/host/build.ninja ] && [ ! -f build/host/Makefile ]; then
  cmake -S . -B build/host -G Ninja >/dev/null
fi
cmake --build build/host --target fuzz_decode -j2
exec bash protocol/fuzz/run_fuzz.sh --fuzzer build/host/protocol/c/fuzz/fuzz_decode --seconds "$seconds" \
  --work build/fuzz
