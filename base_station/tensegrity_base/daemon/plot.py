"""Trajectory plot of a run (like the paper's Figures 7 to 9): course boundary, obstacles, start,
goal circle, the planned path of every re-plan (faint) and the executed path (measured poses,
with the SIL ground truth dashed when the log has it). Reads only the run folder."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patches  # noqa: E402
from tensegrity_base.daemon.runlog import read_log  # noqa: E402


def _draw_course(ax: Any, course: dict[str, Any]) -> None:
    b = course.get("boundary", {})
    if b:
        ax.add_patch(patches.Rectangle((b["xmin"], b["ymin"]), b["xmax"] - b["xmin"], b["ymax"] - b["ymin"],
                                       fill=False, lw=1.5, ec="black"))
    for ob in course.get("obstacles", []):
        if ob.get("type") == "circle":
            ax.add_patch(patches.Circle(ob["center"], ob["radius"], fc="0.55", ec="0.2"))
        else:
            w, h = ob["size"]
            yaw = float(ob.get("yaw", 0.0))
            cx, cy = ob["center"]
            c, s = math.cos(yaw), math.sin(yaw)
            corner = (cx - c * w / 2 + s * h / 2, cy - s * w / 2 - c * h / 2)
            ax.add_patch(patches.Rectangle(corner, w, h, angle=math.degrees(yaw), fc="0.55", ec="0.2"))
    goal = course.get("goal", {})
    if goal:
        ax.add_patch(patches.Circle(goal["position"], goal.get("tolerance", 0.33), fill=False, ec="green",
                                    lw=1.5, ls="--"))
        ax.plot(*goal["position"], marker="*", color="green", ms=14, label="goal")


def plan_label(mode: str | None, n_plans: int) -> str:
    """The legend of the planned paths: open loop plans once, so its plan is not "each re-plan"."""
    return "planned (each re-plan)" if mode != "open" and n_plans > 1 else "planned"


def plot_run(run_dir: Path, out: Path | None = None) -> Path:
    """Draw run_dir's trajectory into out (default run_dir/trajectory.png); returns the path."""
    run_dir = Path(run_dir)
    records = read_log(run_dir)
    course_path = run_dir / "course.json"
    course = json.loads(course_path.read_text()) if course_path.is_file() else {}
    fig, ax = plt.subplots(figsize=(10, 5))
    _draw_course(ax, course)
    first = True
    plans = [r for r in records if r["kind"] == "plan" and r.get("success") and r.get("poses")]
    label = plan_label(records[0].get("mode"), len(plans))
    for r in plans:
        xs, ys = zip(*[(p[0], p[1]) for p in r["poses"]], strict=False)
        ax.plot(xs, ys, color="tab:blue", alpha=0.25 if len(plans) > 1 else 0.8, lw=1, label=label if first else None)
        first = False
    measured = [r["pose"] for r in records if r["kind"] == "pose" and r.get("used")]
    if measured:
        xs, ys = zip(*[(p[0], p[1]) for p in measured], strict=False)
        ax.plot(xs, ys, "o-", color="tab:red", ms=3, lw=1.5, label="executed (measured)")
        for p in measured:
            ax.arrow(p[0], p[1], 0.06 * math.cos(p[2]), 0.06 * math.sin(p[2]), width=0.004, color="tab:red",
                     alpha=0.6, length_includes_head=True)
    truth = [r["truth"] for r in records if r["kind"] == "pose" and r.get("used") and r.get("truth")]
    if truth:
        xs, ys = zip(*[(p[0], p[1]) for p in truth], strict=False)
        ax.plot(xs, ys, "--", color="black", lw=1, alpha=0.7, label="executed (SIL truth)")
    for r in records:
        if r["kind"] == "primitive" and r.get("collided") and r.get("truth_after"):
            ax.plot(*r["truth_after"][:2], "x", color="magenta", ms=10, mew=2)
    start = records[0]
    end = next((r for r in reversed(records) if r["kind"] == "end"), None)
    title = f"{start.get('mode', '?')} loop, robot {start.get('robot', '?')}: "
    title += (("SUCCESS" if end.get("success") else "FAILURE") + f" ({end.get('reason')})") if end else "incomplete"
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.autoscale_view()
    ax.legend(loc="best", fontsize=8)
    out = Path(out) if out else run_dir / "trajectory.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
