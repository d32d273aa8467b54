"""Plot a course and a plan (matplotlib, Agg backend, written to a PNG)."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from tensegrity_base.course import Box, Course  # noqa: E402
from tensegrity_base.planner.footprint import Footprint, default_footprint  # noqa: E402
from tensegrity_base.planner.result import PlanResult  # noqa: E402


def plot_plan(course: Course, result: PlanResult | None, path_png: str | Path,
              footprint: Footprint | None = None, title: str | None = None,
              trajectory: list[tuple[float, float, float]] | None = None) -> Path:
    """Draw boundary, obstacles, start and goal region, the planned poses with the footprint at each,
    and (optionally) an executed ``trajectory`` of poses; write ``path_png`` and return its path."""
    fp = footprint or default_footprint()
    b = course.boundary
    w, h = b.size
    fig, ax = plt.subplots(figsize=(min(12.0, 2.0 + 2.5 * w), min(10.0, 1.5 + 2.5 * h) if w / h > 2 else 8.0))
    ax.add_patch(Rectangle((b.xmin, b.ymin), w, h, fill=False, lw=2, ec="black"))
    for o in course.obstacles:
        if isinstance(o, Box):
            ax.add_patch(PolygonPatch(o.corners(), closed=True, fc="0.45", ec="black"))
        else:
            ax.add_patch(CirclePatch(o.center, o.radius, fc="0.45", ec="black"))
    ax.add_patch(CirclePatch(course.goal, course.goal_tolerance, fc="tab:green", alpha=0.3, ec="tab:green"))
    ax.plot(*course.goal, "*", color="tab:green", ms=14, label="goal")
    sx, sy, sth = course.start
    ax.add_patch(PolygonPatch(fp.world_polygon(course.start), closed=True, fill=False, ec="tab:blue", lw=1.5))
    ax.arrow(sx, sy, 0.12 * math.cos(sth), 0.12 * math.sin(sth),
             width=0.01, color="tab:blue")
    ax.plot(sx, sy, "o", color="tab:blue", label="start")
    if result is not None and result.poses:
        xs = [p[0] for p in result.poses]
        ys = [p[1] for p in result.poses]
        for pose in result.poses[1:]:
            ax.add_patch(PolygonPatch(fp.world_polygon(pose), closed=True, fill=False, ec="tab:orange", lw=0.7))
        ax.plot(xs, ys, "-o", color="tab:red", ms=3, lw=1.2, label=f"plan ({len(result.primitives)} primitives)")
    if trajectory:
        ax.plot([p[0] for p in trajectory], [p[1] for p in trajectory], "-", color="tab:purple", lw=1.5,
                label="executed")
    status = "" if result is None else (" success" if result.success else f" failed: {result.reason.value}")
    ax.set_title((title or course.name or "course") + status)
    ax.set_xlim(b.xmin - 0.1, b.xmax + 0.1)
    ax.set_ylim(b.ymin - 0.1, b.ymax + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    out = Path(path_png)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
