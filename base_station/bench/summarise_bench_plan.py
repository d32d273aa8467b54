#!/usr/bin/env python3
"""Print a Markdown table of one or more `tensegrity-base bench-plan` result files.

    .venv/bin/python base_station/bench/summarise_bench_plan.py runs/rect.json runs/rect6_busy.json

One row per set and file: courses, busy loops beside the run, success overall, courses proven
unreachable (lattice exhausted or no passage for the inscribed disc), budget failures, success over
the courses not proven unreachable, median CPU time (all, successes, proofs), p95 CPU, median wall
time, mean primitives, plan cost against weight-1 A* with 10x the budget (when run with
--compare-w1), median estimated risk (closed loop), the share of plans within the risk bound,
the median extra margin the bound chose, the median first-primitive risk and the median smallest
clearance. "check": the whole motion (ours) or the paper's end points only (--endpoint-check-only).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

HEADER = ("| file | set | check | courses | busy loops | success | proven unreachable | budget failures | success of the rest | "
          "median CPU ms | median CPU ms, plans | median CPU ms, proofs | p95 CPU ms | median wall ms | primitives | "
          "cost / w1 (median, max) | median risk | within risk bound | median margin cm | median first-primitive risk | "
          "median clearance cm |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
          "--- | --- |")


def _ms(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{1000 * v:.1f}"


def _f(v: float, fmt: str = ".2f") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _cm(v: float | None) -> str:
    return "-" if v is None or math.isnan(v) else f"{100 * v:.1f}"


def rows(path: Path) -> list[str]:
    doc = json.loads(path.read_text())
    out = []
    cfg = doc.get("config", {})
    check = "end points only (paper's)" if cfg.get("endpoint_check_only") else "whole motion"
    if cfg.get("anytime"):
        check += ", anytime"
    bound = cfg.get("risk_bound")
    for name, s in doc["sets"].items():
        share = s.get("risk_bounded_share")
        out.append(
            f"| {path.name} | {name} | {check} | {s['courses']} | {doc.get('busy_loops', 0)} | {s['success_rate']:.2f} | "
            f"{s.get('proven_unreachable', '-')} | {s.get('budget_failures', '-')} | "
            f"{_f(s.get('success_rate_not_proven_unreachable'))} | {_ms(s['median_cpu_time_s'])} | "
            f"{_ms(s.get('median_cpu_time_success_s'))} | {_ms(s.get('median_cpu_time_proof_s'))} | "
            f"{_ms(s['p95_cpu_time_s'])} | {_ms(s['median_time_s'])} | {_f(s['mean_primitives'], '.1f')} | "
            f"{_f(s.get('median_cost_over_w1'), '.3f')}, {_f(s.get('max_cost_over_w1'), '.3f')} | "
            f"{_f(s.get('median_risk'), '.3f')} | "
            f"{'-' if not bound or share is None else f'{share:.2f} (<= {bound:g})'} | {_cm(s.get('median_margin_m'))} | "
            f"{_f(s.get('median_risk_first'), '.4f')} | {_cm(s.get('median_min_clearance_m'))} |")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="+", type=Path, help="bench-plan --out JSON files")
    args = ap.parse_args()
    lines = [HEADER]
    for p in args.results:
        try:
            lines += rows(p)
        except (OSError, json.JSONDecodeError, KeyError) as exc:
            print(f"{p}: not a bench-plan result file ({exc})", file=sys.stderr)
            return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
