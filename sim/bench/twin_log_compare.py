"""Compare twin run folders: the pose the loop used against the plant's truth, per run and per primitive.

    .venv/bin/python sim/bench/twin_log_compare.py RUN_DIR [RUN_DIR ...] [--primitives] [--json]

For each run folder (a `tensegrity-sim twin` --log DIR, e.g. OUT/closed_seed3 of twin_trials.py) it
reads log.jsonl and prints:
- the outcome and the primitive count;
- the estimate against the truth at each used pose reading (position mean/max in mm, heading mean and
  largest |error| in deg: a bias shows in the mean);
- how often the estimator's ground face differs from the plant's at the next primitive's start;
- the frame's age: how far the plant moved between the frame the loop used and the primitive's start
  (a stale frame shows here);
- the plans' estimated risk (median) and how many re-plans switched to a fresh plan;
- with --primitives, one line per primitive: its name, start face, the estimate's offset from truth at
  its start, and the primitive's outcome against the library's prediction (truth_error).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def read_log(run: Path) -> list[dict]:
    path = run / "log.jsonl"
    if not path.is_file():
        raise SystemExit(f"twin_log_compare: {path}: no log.jsonl in this run folder")
    out = []
    for i, line in enumerate(path.read_text().splitlines(), 1):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise SystemExit(f"twin_log_compare: {path} line {i}: not JSON ({e})") from e
    return out


def compare(run: Path) -> dict:
    recs = read_log(run)
    end = next((r for r in recs if r.get("kind") == "end"), None)
    poses = [r for r in recs if r.get("kind") == "pose" and r.get("valid") and r.get("used") and r.get("truth")]
    if not poses:
        raise SystemExit(f"twin_log_compare: {run / 'log.jsonl'}: no used pose reading with a truth field "
                         "(not a twin run?)")
    pos_mm = [1000 * math.hypot(p["pose"][0] - p["truth"][0], p["pose"][1] - p["truth"][1]) for p in poses]
    head_deg = [math.degrees(wrap(p["pose"][2] - p["truth"][2])) for p in poses]
    prims, face_mismatch, moved_mm, moved_deg = [], 0, [], []
    for r in recs:
        if r.get("kind") != "primitive" or "truth_before" not in r:
            continue
        start_t = r["t"] - r.get("exec_s", 0.0) + 1e-6
        used = [p for p in poses if p["t"] <= start_t]
        if not used:
            continue
        p, tb, pb, te = used[-1], r["truth_before"], r["pose_before"], r.get("truth_error") or [0, 0, 0]
        if p.get("face") != r.get("face_before"):
            face_mismatch += 1
        moved_mm.append(1000 * math.hypot(p["truth"][0] - tb[0], p["truth"][1] - tb[1]))
        moved_deg.append(abs(math.degrees(wrap(p["truth"][2] - tb[2]))))
        prims.append({"t": r["t"], "name": r["name"], "face": r.get("face_before"), "collided": r.get("collided"),
                      "estimate_off_mm": 1000 * math.hypot(pb[0] - tb[0], pb[1] - tb[1]),
                      "estimate_off_deg": math.degrees(wrap(pb[2] - tb[2])),
                      "outcome_off_mm": 1000 * math.hypot(te[0], te[1]), "outcome_off_deg": math.degrees(te[2])})
    plans = [r for r in recs if r.get("kind") == "plan" and r.get("success") and r.get("risk") is not None]
    commits = [r for r in recs if r.get("kind") == "commit"]
    return {"run": str(run), "success": bool(end and end.get("success")), "reason": end.get("reason") if end else "no end",
            "primitives": len(prims),
            "pose_error_mm": {"mean": statistics.mean(pos_mm), "max": max(pos_mm)},
            "heading_error_deg": {"mean": statistics.mean(head_deg), "max_abs": max(map(abs, head_deg))},
            "face_mismatches": face_mismatch,
            "frame_to_start_moved": {"max_mm": max(moved_mm, default=0.0), "max_deg": max(moved_deg, default=0.0)},
            "plan_risk_median": statistics.median(p["risk"] for p in plans) if plans else None,
            "replans_switched": sum(1 for c in commits if not c.get("kept")), "replans": len(commits),
            "per_primitive": prims}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="twin run folders (each with a log.jsonl)")
    ap.add_argument("--primitives", action="store_true", help="also print one line per primitive")
    ap.add_argument("--json", action="store_true", help="print the comparison as JSON instead")
    args = ap.parse_args(argv)
    try:
        rows = [compare(r) for r in args.runs]
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    for c in rows:
        print(f"{c['run']}: {'success' if c['success'] else 'failure'}: {c['reason']} ({c['primitives']} primitives)")
        print(f"  estimate - truth: position mean {c['pose_error_mm']['mean']:.2f} mm, max {c['pose_error_mm']['max']:.2f} mm;"
              f" heading mean {c['heading_error_deg']['mean']:+.2f} deg, max |.| {c['heading_error_deg']['max_abs']:.2f} deg")
        print(f"  face differs from the plant's: {c['face_mismatches']} of {c['primitives']};"
              f" plant moved between frame and primitive start: max {c['frame_to_start_moved']['max_mm']:.2f} mm,"
              f" {c['frame_to_start_moved']['max_deg']:.3f} deg")
        risk = c["plan_risk_median"]
        print(f"  plans' estimated risk median {risk:.2f}; re-plans that switched to a fresh plan"
              f" {c['replans_switched']} of {c['replans']}" if risk is not None else "  no plan risk logged")
        if args.primitives:
            for p in c["per_primitive"]:
                print(f"    {p['t']:7.1f} {p['name']:<13} face {p['face']} estimate off {p['estimate_off_mm']:4.1f} mm"
                      f" {p['estimate_off_deg']:+5.2f} deg; outcome off the library {p['outcome_off_mm']:5.0f} mm"
                      f" {p['outcome_off_deg']:+6.1f} deg{'  CONTACT' if p['collided'] else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
