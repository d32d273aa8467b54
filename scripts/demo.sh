#!/usr/bin/env bash
# The README's main job: set the machine up (scripts/setup.sh), build the strut firmware for the
# host (strut-sil), and run the closed-loop SIL demo on the default course
# (base_station/tensegrity_base/data/default_course.yaml): three strut-sil processes on loopback,
# the primitive-level plant, the synthetic camera + pose estimator, A* re-planning after every
# primitive. Leaves a run folder runs/demo-<date-time>/ with log.jsonl, run.mcap, trajectory.png
# and the report. Under 3 minutes on a 2-core machine once setup is done.
# Options are passed to `tensegrity-base run` (e.g. `bash scripts/demo.sh --mode open`, or
# `bash scripts/demo.sh --view` to watch it live at http://127.0.0.1:8750/).
# DEMO_RUN=DIR writes the run folder there instead (CI: .ci/run). Exit 0 only when the goal is reached.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h|--help) sed -n '2,10p' "$0"; exit 0 ;; esac
bash scripts/setup.sh
if [ ! -x build/host/firmware/strut-sil ] || [ -n "$(find firmware protocol/c -newer build/host/firmware/strut-sil -name '*.[ch]*' 2>/dev/null | head -1)" ]; then
  echo "demo: building strut-sil (build/host)"
  mkdir -p build
  cmake -S . -B build/host -G Ninja -DCMAKE_BUILD_TYPE=Debug >build/demo-cmake.log 2>&1 \
    || { tail -30 build/demo-cmake.log; exit 1; }
  cmake --build build/host -j2 --target strut-sil >>build/demo-cmake.log 2>&1 \
    || { tail -30 build/demo-cmake.log; exit 1; }
fi
RUN=${DEMO_RUN:-runs/demo-$(date +%Y%m%d-%H%M%S)}
echo "demo: closed-loop SIL run on the default course -> $RUN"
status=0
.venv/bin/tensegrity-base run --robot sil --camera sim --tendon-speed 3 --log "$RUN" "$@" || status=$?
.venv/bin/tensegrity-base report "$RUN"
echo "demo: run folder $RUN (log.jsonl, run.mcap, trajectory.png, summary.json)"
exit $status
