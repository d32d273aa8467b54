#!/usr/bin/env bash
# Runs the codec's libFuzzer harness (fuzz_decode.c) for a bounded time and prints how many
# inputs it executed. Used by ctest (protocol_fuzz_decode, ~20 s) and by run_long.sh.
#   run_fuzz.sh --fuzzer PATH [--seconds N] [--work DIR]
#     --fuzzer PATH  the fuzz_decode binary (CMake builds it at build/host/protocol/c/fuzz/fuzz_decode)
#     --seconds N    total fuzzing time (default 20)
#     --work DIR     corpus, seeds and crash artifacts (default build/fuzz); the corpus grows
#                    across runs, seeds are rewritten from protocol/vectors/vectors.json each run
# Exit 0 when no invariant broke; non-zero (libFuzzer's status) with the crashing input saved
# under DIR/artifacts/ otherwise. Reproduce a crash: PATH DIR/artifacts/crash-...
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
fuzzer="" seconds=20 work="$root/build/fuzz"
while [ $# -gt 0 ]; do
  case "$1" in
    --fuzzer) fuzzer="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "run_fuzz.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
if [ -z "$fuzzer" ] || [ ! -x "$fuzzer" ]; then
  echo "run_fuzz.sh: --fuzzer '$fuzzer' is not an executable (build it: cmake --build build/host --target fuzz_decode)" >&2
  exit 2
fi
case "$seconds" in ''|*[!0-9]*) echo "run_fuzz.sh: --seconds '$seconds' is not a whole number" >&2; exit 2 ;; esac
mkdir -p "$work/corpus" "$work/artifacts"
rm -rf "$work/seeds"
python3 "$here/make_seeds.py" "$work/seeds"
log="$work/last_run.log"
set +e
"$fuzzer" -max_total_time="$seconds" -timeout=10 -print_final_stats=1 -max_len=2048 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" "$work/seeds" >"$log" 2>&1
rc=$?
set -e
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
cov=$(grep -Eo 'cov: [0-9]+' "$log" | tail -1 || true)
echo "fuzz_decode: ${execs:-?} inputs executed (limit ${seconds} s) (${cov:-cov: ?}), exit $rc, log $log"
if [ $rc -ne 0 ]; then
  grep -E 'ERROR|SUMMARY|Test unit written|deadly signal' "$log" | head -20 || true
fi
exit $rc
