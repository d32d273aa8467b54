"""What a plan call returns: the path, search statistics, and a typed reason on failure."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class FailureReason(str, Enum):
    """Why a plan failed (``NONE`` on success). The value is the string used in JSON output."""

    NONE = "none"
    START_IN_COLLISION = "start_in_collision"
    GOAL_UNREACHABLE = "goal_unreachable"
    BUDGET_EXCEEDED = "budget_exceeded"
    EXPANSION_LIMIT = "expansion_limit"

    @classmethod
    def parse(cls, text: str) -> FailureReason:
        """Inverse of ``.value``; raises ValueError naming the known values."""
        for reason in cls:
            if reason.value == text:
                return reason
        raise ValueError(f"unknown failure reason {text!r} (known: {', '.join(r.value for r in cls)})")


@dataclass
class PlanResult:
    """One plan.

    ``primitives``: names in execution order; ``poses``: (len(primitives) + 1) x 3 predicted poses
    (x m, y m, heading rad, world frame) starting with the start pose; ``cost_s``: summed primitive
    cost (execution time, s); ``time_s``: wall time of the search (s); ``setup_time_s``: wall time
    spent building grids and the heuristic for this call (0 when reused, as in a re-plan);
    ``cpu_time_s``: this thread's CPU time of the search; ``detail``: how the plan was found or, on
    failure, what was checked (e.g. how many lattice cells were exhausted); ``risk`` /
    ``risk_open_loop``: estimated chance of contact along the plan executed closed / open loop, and
    ``min_clearance_m``: the smallest footprint clearance at the planned poses (risk.py; filled in by
    Planner when a plan is found); ``risk_first``: the first primitive's share of ``risk`` (what is
    committed before the next measured pose); ``margin_m``: the extra collision margin the plan was
    searched with (the risk bound's, 0 by default); ``risk_bounded``: whether ``risk`` is within
    ``PlannerConfig.risk_bound`` (None when no bound was asked for).
    """

    success: bool
    reason: FailureReason
    primitives: list[str] = field(default_factory=list)
    poses: list[tuple[float, float, float]] = field(default_factory=list)
    cost_s: float = 0.0
    states_expanded: int = 0
    states_generated: int = 0
    time_s: float = 0.0
    setup_time_s: float = 0.0
    expansion_log: list[tuple[float, float, float]] | None = None
    detail: str = ""
    cpu_time_s: float = 0.0
    risk: float | None = None
    risk_open_loop: float | None = None
    min_clearance_m: float | None = None
    risk_first: float | None = None
    margin_m: float = 0.0
    risk_bounded: bool | None = None

    @property
    def total_time_s(self) -> float:
        """Setup plus search wall time (s)."""
        return self.setup_time_s + self.time_s

    def to_dict(self) -> dict[str, Any]:
        return {"success": self.success, "reason": self.reason.value, "primitives": list(self.primitives),
                "poses": [list(p) for p in self.poses], "cost_s": self.cost_s,
                "states_expanded": self.states_expanded, "states_generated": self.states_generated,
                "time_s": self.time_s, "setup_time_s": self.setup_time_s, "cpu_time_s": self.cpu_time_s,
                "detail": self.detail, "risk": self.risk, "risk_open_loop": self.risk_open_loop, "min_clearance_m": self.min_clearance_m,
                "risk_first": self.risk_first, "margin_m": self.margin_m, "risk_bounded": self.risk_bounded}
