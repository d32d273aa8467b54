"""Console progress of a run: one line per primitive on stderr (stdout keeps the end line or the
--json record for scripts). `run --quiet` leaves it out.

    [  3] roll_100_120   pose (0.623, 0.921,  18.6 deg)  to goal 2.41 m  plan 12 ms  faults -
"""
from __future__ import annotations

import math
import sys
from typing import Any, TextIO

from tensegrity_base.view.faults import cause_name


class ConsoleProgress:
    """RunLog observer printing the progress lines to `out` (default stderr)."""

    def __init__(self, out: TextIO | None = None):
        self.out = out or sys.stderr
        self.goal: tuple[float, float] | None = None
        self.n = 0
        self.plan_s: float | None = None
        self.faults: list[str] = []

    def saved(self, name: str, data: Any) -> None:
        if name == "course.json" and isinstance(data, dict) and data.get("goal"):
            g = data["goal"]["position"]
            self.goal = (float(g[0]), float(g[1]))

    def record(self, rec: dict[str, Any]) -> None:
        kind = rec.get("kind")
        if kind == "plan":
            self.plan_s = rec.get("time_s")
        elif kind == "strut_fault":
            msg = rec.get("message") or {}
            self.faults.append(f"strut {rec.get('strut')} {cause_name(msg.get('cause'))}")
        elif kind == "primitive":
            self._line(rec)
        elif kind == "end":
            verdict = "SUCCESS" if rec.get("success") else "FAILURE"
            print(f"[end] {verdict}: {rec.get('reason')}", file=self.out, flush=True)

    def _line(self, rec: dict[str, Any]) -> None:
        self.n += 1
        name = str(rec.get("name"))
        pose = rec.get("pose_after")
        if pose:
            where = f"pose ({pose[0]:.3f}, {pose[1]:.3f}, {math.degrees(pose[2]):6.1f} deg)"
            if self.goal is not None:
                where += f"  to goal {math.hypot(pose[0] - self.goal[0], pose[1] - self.goal[1]):.2f} m"
        else:
            where = "pose -" if rec.get("completed") else f"NOT COMPLETED ({rec.get('status')}: {rec.get('detail')})"
        plan = f"plan {self.plan_s * 1e3:.0f} ms" if self.plan_s is not None else "plan -"
        faults = ", ".join(dict.fromkeys(self.faults)) or "-"
        extra = "  COLLIDED" if rec.get("collided") else ""
        print(f"[{self.n:3d}] {name:<14} {where}  {plan}  faults {faults}{extra}", file=self.out, flush=True)
        self.faults = []
        self.plan_s = None
