"""Real-time factor of each part of finished twin runs, from their run folders.

    .venv/bin/python sim/bench/twin_rtf_parts.py RUN_DIR [RUN_DIR ...]

For each part: its cost per simulated second and the real-time factor it alone would allow
(simulated seconds / its seconds). physics, plant loop, struts, daemon: CPU seconds
(summary.json real_time_factor_parts); struts exchange and daemon wait: wall seconds the plant spent
waiting for the struts' M lines and for the daemon's idle at each tick (the OS handing the other
processes a core included); rendering and estimation: the pose records' `sim_s` (drawing the frame)
and `compute_s` (the estimator) (0 with --camera truth); planner: the plan records' `time_s`
(process CPU of each search). A run folder without summary.json is skipped with a note.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path


def parts(run: Path) -> dict[str, float] | None:
    summary = run / "summary.json"
    if not summary.is_file():
        return None
    p = json.loads(summary.read_text()).get("real_time_factor_parts")
    if not p:
        return None
    render = estimate = plan = 0.0
    for line in (run / "log.jsonl").read_text().splitlines():
        r = json.loads(line)
        if r.get("kind") == "pose":
            render += float(r.get("sim_s") or 0.0)
            estimate += float(r.get("compute_s") or 0.0)
        elif r.get("kind") == "plan":
            plan += float(r.get("time_s") or 0.0)
    return {"sim_s": p["sim_s"], "wall_s": p["wall_s"], "physics": p["physics_cpu_s"],
            "plant loop": p["plant_loop_cpu_s"], "struts (3 strut-sil, CPU)": p["struts_cpu_s"],
            "struts exchange (wall)": p["struts_exchange_wall_s"], "daemon (CPU)": p["daemon_cpu_s"],
            "daemon wait (wall)": p["daemon_wait_wall_s"], "rendering": render, "estimation": estimate,
            "planner": plan}


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    total: dict[str, float] = {}
    n = 0
    for d in argv:
        got = parts(Path(d))
        if got is None:
            print(f"{d}: no summary.json with real_time_factor_parts, skipped", file=sys.stderr)
            continue
        n += 1
        for k, v in got.items():
            total[k] = total.get(k, 0.0) + v
    if not n:
        print("twin_rtf_parts: no finished run among the folders given", file=sys.stderr)
        return 2
    sim = total.pop("sim_s")
    wall = total.pop("wall_s")
    print(f"{n} runs, {sim:.1f} simulated s in {wall:.1f} wall s of the plant loop: real-time factor {sim / wall:.2f}")
    print(f"{'part':28s} {'s per sim s':>11s} {'alone: x real time':>18s}")
    for k, v in total.items():
        print(f"{k:28s} {v / sim:11.4f} {(sim / v if v > 0 else float('inf')):18.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
