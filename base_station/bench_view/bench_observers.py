#!/usr/bin/env python3
"""CPU cost of watching a run: replays a run folder's log.jsonl into the run.mcap recorder and the
live view's state (the observers every record of a run passes through) and times one live-view
snapshot as sent 12.5 times a second. Prints CPU seconds (time.process_time), not wall clock.

    .venv/bin/python base_station/bench_view/bench_observers.py runs/demo-20261223-120000
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="a run folder (log.jsonl, course.json)")
    ap.add_argument("--snapshots", type=int, default=200, help="live-view snapshots to time (default 200)")
    a = ap.parse_args()
    from tensegrity_base.view.live_state import LiveState
    from tensegrity_base.view.record import FoxgloveRecorder
    from tensegrity_base.view.runs import read_log_lenient

    run = Path(a.run_dir)
    recs, problems = read_log_lenient(run)
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    course_path = run / "course.json"
    course = json.loads(course_path.read_text()) if course_path.is_file() else {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, ob in (("run.mcap recorder", FoxgloveRecorder(Path(tmp))), ("live view state", LiveState())):
            t0 = time.process_time()
            ob.record(recs[0])
            ob.saved("course.json", course)
            for r in recs[1:]:
                ob.record(r)
            ob.close()
            cpu = time.process_time() - t0
            print(f"{name}: {len(recs)} records in {cpu:.3f} s CPU ({1e6 * cpu / len(recs):.0f} us a record); "
                  f"the run lasted {recs[-1]['t']:.0f} s")
        st = LiveState()
        st.saved("course.json", course)
        for r in recs:
            st.record(r)
        t0 = time.process_time()
        for _ in range(a.snapshots):
            text = json.dumps(st.snapshot())
        per = (time.process_time() - t0) / a.snapshots
        print(f"live view snapshot as JSON: {1e3 * per:.2f} ms CPU, {len(text)} bytes "
              f"(x 12.5 a second per browser: {100 * per * 12.5:.2f} % of a core)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
