"""Planner tunables (one dataclass with defaults) and reading them from a mapping or file."""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from tensegrity_base.errors import InputError

PRUNING_MODES = ("bins", "radius", "radius_xy")
HEURISTICS = ("grid", "euclidean")


@dataclass(frozen=True)
class PlannerConfig:
    """Tunables of the motion-primitive A* planner (SI units).

    pruning: how near-duplicate poses are merged. ``radius`` (default): the paper's rule done properly,
    a new pose is dropped when an expanded pose lies within ``xy_bin_m`` and ``prune_heading_rad``
    (spatial hash, incremental). ``bins``: hashed (x, y, heading) bins of ``xy_bin_m`` and
    ``heading_bins`` (like Nav2 Smac / SBPL lattices; keeps the cheapest arrival per bin); measured a
    little faster at the median, slower in the tail and for re-plans. ``radius_xy``: the paper's rule
    as published (position only, heading ignored), for comparison.
    heuristic: ``grid`` (obstacle-aware Dijkstra distance) or ``euclidean``, in seconds at the fastest
    primitive's speed; primitive_heuristic: also take the larger of that and the library's free-space
    cost-to-go along the path direction (turns, drift; see primitive_heuristic.py).
    narrow_factor: grid cells where the circumscribed disc does not fit cost this much more to cross in
    the grid heuristic (1 = plain distance, admissible).
    weight: weighted A* inflation of the heuristic (1 = optimal A* for an admissible heuristic).
    clearance_cost_s / preferred_clearance_m: extra cost of ending a primitive with the footprint's
    circumscribed disc closer than ``preferred_clearance_m`` to an obstacle (linear, full cost at
    contact), so plans keep a margin where there is room; 0 disables it. Costs only grow, so the
    heuristic stays a lower bound.
    expand_batch: how many of the best open nodes are expanded per vectorised step (1 = textbook A*).
    early_goal_test: end the search as soon as a generated successor is inside the goal region
    (False: only when popped, as textbook A*).
    budget (deterministic): ``max_expansions`` A* expansions per search; when A* stops there (or its
    pruned open list runs empty) and ``flood`` is on, the reachable lattice (``xy_bin_m`` x
    ``heading_bins``) is flooded breadth-first (flood.py) up to ``flood_max_cells`` cells: a plan, or a
    proof that none reaches the goal region (``goal_unreachable``), or ``budget_exceeded`` when the space
    is too large to exhaust. Where a pose's clearance is below ``flood_fine_below_m`` the flood's cells are
    ``flood_fine_factor`` times smaller in x and y (a narrow passage needs precise poses: with one pose
    per 4 cm cell, whether a gap is found depended on sub-millimetre changes of the start). ``budget_s`` is a secondary cap in seconds of the planning thread's CPU time
    (not wall clock), so a busy machine does not change the verdict unless the cap is reached.
    collision_resolution_m, motion_step_m, swept_cell_m: the collision check's clearance grid, the
    spacing of the poses checked along a motion, and the squares of the swept areas' tight disc covers;
    together they set its slack (grid error + half a step + cover overshoot, about 2.3 cm per side at
    the defaults): a plan is collision-free by exact geometry, and passages narrower than the robot
    plus twice the slack are closed.
    cspace_cell_m / cspace_heading_bins: before the flood, the quick pose-space proof (cspace.py) on
    cells of that size (a whole number of ``collision_resolution_m``; 0 turns it off): when no chain of
    free pose cells joins start and goal, ``goal_unreachable`` at once, for any primitives.
    risk_bound / risk_margins_m: the chance constraint. When a found plan's estimated closed-loop chance
    of contact (risk.py) exceeds ``risk_bound``, the same search runs again (A* only, twice the first
    plan's expansions, within the CPU cap) with each extra collision margin of ``risk_margins_m`` in
    turn until one finds no path, and the first plan within the bound is kept, else the plan of least risk, marked
    ``risk_bounded = False``; 0 turns the bound off. ``extra_margin_m``: clearance the collision check
    demands on top of its own slack (what those searches set).
    endpoint_check_only: the paper's looser collision check (only each primitive's end pose, not what it
    sweeps on the way; data/reference/README.md, "Known defects"), for benchmarks that compare with the
    paper: its plans may pass through obstacles between end poses. Never the default; the pose-space
    proof (for continuous motion) is off with it.
    anytime: after the first plan, search again with each of ``anytime_weights`` (up to
    ``anytime_max_expansions`` each, within the CPU cap) and keep the cheapest plan.
    replan_repair, replan_heading_weight_m_per_rad, replan_max_error_m: re-plans track the last plan
    from the measured pose, primitive by primitive, and search only from where tracking stops
    (see Planner.replan); replan_pruning: the pruning rule of those short searches.
    """

    footprint: str = "reference"
    collision_resolution_m: float = 0.01
    motion_step_m: float = 0.01
    swept_cell_m: float = 0.015
    heuristic: str = "grid"
    heuristic_resolution_m: float = 0.05
    primitive_heuristic: bool = True
    narrow_factor: float = 10.0
    pruning: str = "radius"
    xy_bin_m: float = 0.04
    heading_bins: int = 32
    prune_heading_rad: float = math.pi / 16
    weight: float = 3.0
    expand_batch: int = 8
    early_goal_test: bool = True
    turn_penalty_s: float = 0.0
    clearance_cost_s: float = 2.0
    preferred_clearance_m: float = 0.05
    budget_s: float = 5.0
    max_expansions: int = 2000
    flood: bool = True
    flood_max_cells: int = 3_000_000
    flood_fine_factor: int = 2
    flood_fine_below_m: float = 0.25
    cspace_cell_m: float = 0.02
    cspace_heading_bins: int = 32
    risk_bound: float = 0.01
    risk_margins_m: tuple[float, ...] = (0.01, 0.02)
    extra_margin_m: float = 0.0
    endpoint_check_only: bool = False
    anytime: bool = False
    anytime_weights: tuple[float, ...] = (2.0, 1.5, 1.0)
    anytime_max_expansions: int = 20_000
    check_every: int = 16
    goal_tolerance_m: float | None = None
    replan_repair: bool = True
    replan_pruning: str = "radius"
    replan_heading_weight_m_per_rad: float = 0.3
    replan_max_error_m: float = 0.25
    log_expansions: bool = False

    def __post_init__(self) -> None:
        if self.pruning not in PRUNING_MODES:
            raise InputError(f"planner config: pruning: unknown mode {self.pruning!r} (known: {', '.join(PRUNING_MODES)})")
        if self.replan_pruning not in PRUNING_MODES:
            raise InputError(f"planner config: replan_pruning: unknown mode {self.replan_pruning!r} "
                             f"(known: {', '.join(PRUNING_MODES)})")
        if self.heuristic not in HEURISTICS:
            raise InputError(f"planner config: heuristic: unknown {self.heuristic!r} (known: {', '.join(HEURISTICS)})")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise InputError(f"planner config: {f.name}: must be a finite number, got {v}")
        for name in ("collision_resolution_m", "motion_step_m", "swept_cell_m", "heuristic_resolution_m", "xy_bin_m", "budget_s",
                     "preferred_clearance_m"):
            if not getattr(self, name) > 0:
                raise InputError(f"planner config: {name}: must be positive, got {getattr(self, name)}")
        if self.max_expansions < 1 or self.flood_max_cells < 1 or self.anytime_max_expansions < 1:
            raise InputError("planner config: max_expansions, flood_max_cells and anytime_max_expansions must be at "
                             f"least 1, got {self.max_expansions}, {self.flood_max_cells}, {self.anytime_max_expansions}")
        if not 0.0 <= self.risk_bound <= 1.0:
            raise InputError(f"planner config: risk_bound: must be a chance between 0 and 1, got {self.risk_bound}")
        if self.extra_margin_m < 0 or any(not (m > 0 and math.isfinite(m)) for m in self.risk_margins_m):
            raise InputError("planner config: extra_margin_m must be >= 0 and each of risk_margins_m positive, got "
                             f"{self.extra_margin_m}, {self.risk_margins_m}")
        if any(not w >= 1.0 for w in self.anytime_weights):
            raise InputError(f"planner config: anytime_weights: each must be at least 1, got {self.anytime_weights}")
        if self.narrow_factor < 1.0:
            raise InputError(f"planner config: narrow_factor: must be at least 1, got {self.narrow_factor}")
        if self.weight < 1.0:
            raise InputError(f"planner config: weight: must be at least 1, got {self.weight}")
        if self.expand_batch < 1:
            raise InputError(f"planner config: expand_batch: must be at least 1, got {self.expand_batch}")
        if self.heading_bins < 1:
            raise InputError(f"planner config: heading_bins: must be at least 1, got {self.heading_bins}")
        if self.cspace_heading_bins < 1:
            raise InputError(f"planner config: cspace_heading_bins: must be at least 1, got {self.cspace_heading_bins}")
        ratio = self.cspace_cell_m / self.collision_resolution_m
        if self.cspace_cell_m < 0 or (self.cspace_cell_m > 0 and (ratio < 0.999 or abs(ratio - round(ratio)) > 1e-6)):
            raise InputError(f"planner config: cspace_cell_m: must be 0 (off) or a whole number of "
                             f"collision_resolution_m ({self.collision_resolution_m} m), got {self.cspace_cell_m}")


def config_from_dict(data: dict[str, Any], source: str = "<memory>") -> PlannerConfig:
    """Build a config from a mapping; unknown keys are an error naming the key."""
    known = {f.name for f in dataclasses.fields(PlannerConfig)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"{source}: unknown planner setting(s) {unknown} (known: {sorted(known)})")
    for key in ("anytime_weights", "risk_margins_m"):
        if isinstance(data.get(key), list):
            data = {**data, key: tuple(data[key])}
    try:
        return PlannerConfig(**data)
    except TypeError as exc:
        raise InputError(f"{source}: {exc}") from exc


def load_config(path: str | Path) -> PlannerConfig:
    """Read a planner config from a JSON or YAML file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from exc
    data = json.loads(text) if p.suffix.lower() == ".json" else yaml.safe_load(text)
    if not isinstance(data, dict):
        raise InputError(f"{p}: expected a mapping of planner settings")
    return config_from_dict(data, str(p))
