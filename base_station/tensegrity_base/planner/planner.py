"""The planner's API for the command line, the daemon and the benchmarks.

    planner = Planner(library, course, PlannerConfig())
    result = planner.plan()                       # from course.start
    result = planner.replan(measured_pose)        # after each executed primitive

Construction builds everything that does not change while the goal and obstacles stay the same: the
footprint and its disc cover, the clearance grid, the primitive motion table and the obstacle
heuristic. Both calls reuse them; only the search runs again. The first ``plan()`` reports the build
time in ``setup_time_s`` (so a benchmark can count it); later calls report 0.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence

import numpy as np

from tensegrity_base.course import Course
from tensegrity_base.errors import InputError
from tensegrity_base.planner.collision import CollisionChecker, EndpointOnlyChecker
from tensegrity_base.planner.config import PlannerConfig
from tensegrity_base.planner.cspace import PoseSpaceCut, inner_discs
from tensegrity_base.planner.flood import flood
from tensegrity_base.planner.footprint import Footprint, named_footprint
from tensegrity_base.planner.heuristic import EuclideanHeuristic, ObstacleHeuristic, TimeHeuristic
from tensegrity_base.planner.library import DEFAULT_PLATFORM, PrimitiveLibrary
from tensegrity_base.planner.motion import MotionTable, compose
from tensegrity_base.planner.primitive_heuristic import primitive_cost_table
from tensegrity_base.planner.replan import repair
from tensegrity_base.planner.result import FailureReason, PlanResult
from tensegrity_base.planner.search import NO_DISC_PASSAGE, run_search
from tensegrity_base.planner.swept import SweptCovers

_SWEPT_CACHE: dict[tuple, SweptCovers] = {}


def swept_covers(footprint: Footprint, motions: MotionTable, cell: float = 0.015) -> SweptCovers:
    """Swept covers for a footprint and motion table (tight cover of ``cell``-sided squares), built
    once per pair and cached (they depend on the library and footprint only, not on the course)."""
    key = (footprint.name, footprint.polygon.tobytes(), motions.samples.tobytes(), cell)
    if key not in _SWEPT_CACHE:
        if len(_SWEPT_CACHE) > 32:
            _SWEPT_CACHE.clear()
        _SWEPT_CACHE[key] = SweptCovers.build(footprint, motions, cell)
    return _SWEPT_CACHE[key]


def _left(c0: float, budget: float) -> float:
    """CPU seconds of this thread left of ``budget`` since ``c0``."""
    return max(budget - (time.thread_time() - c0), 0.0)


class Planner:
    """Motion-primitive A* planner for one course (goal and obstacles fixed)."""

    def __init__(self, library: PrimitiveLibrary, course: Course, config: PlannerConfig | None = None,
                 footprint: Footprint | None = None) -> None:
        t0 = time.perf_counter()
        self.config = config or PlannerConfig()
        if not library.primitives:
            raise InputError(f"primitive library ({library.platform}): no primitives")
        self.library = library
        self.course = course
        self.footprint = footprint or named_footprint(self.config.footprint, platform=library.platform)
        self.tolerance = (self.config.goal_tolerance_m if self.config.goal_tolerance_m is not None
                          else course.goal_tolerance)
        self.motions = MotionTable.build(library, self.footprint.circumscribed_radius,
                                         self.config.motion_step_m, self.config.turn_penalty_s)
        self.swept = swept_covers(self.footprint, self.motions, self.config.swept_cell_m)
        if self.config.endpoint_check_only:  # the paper's looser check, benchmarks only (collision.py)
            self.checker = EndpointOnlyChecker(course, self.footprint, self.config.collision_resolution_m,
                                               self.config.motion_step_m, float(self.swept.radius.max()),
                                               self.config.extra_margin_m, self.motions.means)
        else:
            self.checker = CollisionChecker(course, self.footprint, self.config.collision_resolution_m,
                                            self.config.motion_step_m, float(self.swept.radius.max()),
                                            self.config.extra_margin_m)
        if self.config.heuristic == "grid":
            self.distance: ObstacleHeuristic | EuclideanHeuristic = ObstacleHeuristic(
                self.checker.grid, course.boundary, course.goal, self.tolerance, self.footprint.inscribed_radius,
                self.config.heuristic_resolution_m, wide_radius=self.footprint.circumscribed_radius + self.checker.margin,
                narrow_factor=self.config.narrow_factor)
        else:
            self.distance = EuclideanHeuristic(course.goal, self.tolerance)
        table = (primitive_cost_table(self.motions.means, self.motions.costs, self.tolerance)
                 if self.config.primitive_heuristic else None)
        self.heuristic = TimeHeuristic(self.distance, self.motions.speed, table)
        self._cut: PoseSpaceCut | None = None  # built on the first failed A* (cspace.py)
        self._fine: Planner | None = None
        self._margined: dict[float, Planner] = {}  # the risk bound's planners with an extra margin
        self._pending_setup_s = time.perf_counter() - t0
        self.last_result: PlanResult | None = None

    def fine_planner(self) -> Planner:
        """A planner for the same course with about a third of this one's collision slack (clearance
        grid and motion samples of 5 mm, swept covers of 7.5 mm squares: about 0.9 cm per side against
        2.3 cm), built on first use and kept. Its plans are collision-free by the same conservative
        test, with thinner margins; the loop asks it only when this planner found no path."""
        if self._fine is None:
            cfg = dataclasses.replace(self.config, collision_resolution_m=0.005, motion_step_m=0.005,
                                      swept_cell_m=0.0075)
            self._fine = Planner(self.library, self.course, cfg, self.footprint)
        return self._fine

    def pose_space_proof(self, start: Sequence[float]) -> str | None:
        """cspace.py's quick proof that no motion at all joins ``start`` to the goal, or None. The
        pose-space components are built once per planner (goal and obstacles fixed)."""
        if self.config.cspace_cell_m <= 0 or self.config.endpoint_check_only:  # a proof for continuous motion
            return None
        if self._cut is None:
            self._cut = PoseSpaceCut(self.checker.grid, self.course.boundary, self.course.goal, self.tolerance,
                                     inner_discs(self.footprint), self.config.cspace_cell_m,
                                     self.config.cspace_heading_bins)
        return self._cut.proof((float(start[0]), float(start[1]), float(start[2])))

    def _take_setup_time(self) -> float:
        t, self._pending_setup_s = self._pending_setup_s, 0.0
        return t

    def plan(self, start_pose: Sequence[float] | None = None, budget_s: float | None = None,
             max_expansions: int | None = None, flood: bool | None = None, exact_start: bool = False) -> PlanResult:
        """Plan from ``start_pose`` (x m, y m, heading rad; default the course's start) to the goal.

        Budget: ``max_expansions`` A* expansions (default ``config.max_expansions``), then, if A* gave
        up, the exhaustive lattice flood (flood.py); ``budget_s`` (default ``config.budget_s``) caps
        the whole call in seconds of this thread's CPU time. With ``config.anytime`` a found plan is
        improved by searches of lower weight while the caps allow. ``flood`` (default
        ``config.flood``) turns the lattice flood after a failed A* on or off for this call.
        ``exact_start`` (the loop's last resort before it stops a run): when the search from the start
        fails, try again from the end of every first motion that exact geometry finds free (after its
        first step, so a measured pose that the conservative footprint grazes can still move away)."""
        start = tuple(float(v) for v in (start_pose if start_pose is not None else self.course.start))
        if len(start) != 3 or not all(math.isfinite(v) for v in start):
            raise InputError(f"plan: start pose must be three finite numbers (x, y, heading), got {start_pose!r}")
        t0, c0 = time.perf_counter(), time.thread_time()
        budget = self.config.budget_s if budget_s is None else budget_s
        expansions = self.config.max_expansions if max_expansions is None else max_expansions
        use_flood = self.config.flood if flood is None else flood
        result = self._search(start, c0, budget, expansions, use_flood)
        if ((exact_start and not result.success and result.detail != NO_DISC_PASSAGE)
                or (result.reason is FailureReason.GOAL_UNREACHABLE and result.states_generated == 0
                    and result.detail != NO_DISC_PASSAGE)):
            result = self._escape(np.asarray(start), result, t0, c0, budget, expansions, use_flood)
        if result.success and self.config.anytime:
            result = self._improve(start, result, c0, budget)
        if result.success:
            self.annotate(result)
            if self.config.risk_bound > 0:
                result = self._bound_risk(start, result, c0, budget, expansions)
        result.time_s = time.perf_counter() - t0
        result.cpu_time_s = time.thread_time() - c0
        result.setup_time_s = self._take_setup_time()
        self.last_result = result
        return result

    def _search(self, start: tuple[float, ...], c0: float, budget: float, expansions: int, use_flood: bool
                ) -> PlanResult:
        """Weighted A* within ``expansions``; if it gave up, the lattice flood (a plan or a proof)."""
        result = run_search(start, self.course.goal, self.tolerance, self.motions, self.swept, self.checker,  # type: ignore[arg-type]
                            self.heuristic.seconds, self.config, _left(c0, budget), expansions)
        if result.success or not use_flood or result.reason is FailureReason.START_IN_COLLISION:
            return result
        if result.detail == NO_DISC_PASSAGE:
            return result
        cut = self.pose_space_proof(start)
        if cut is not None:
            result.reason, result.detail = FailureReason.GOAL_UNREACHABLE, f"{result.detail}; then {cut}"
            return result
        flooded = flood(start, self.course.goal, self.tolerance, self.motions, self.swept, self.checker,  # type: ignore[arg-type]
                        self.config.xy_bin_m, self.config.heading_bins, self.config.flood_max_cells,
                        _left(c0, budget), self.config.flood_fine_factor, self.config.flood_fine_below_m)
        flooded.states_expanded += result.states_expanded
        flooded.states_generated += result.states_generated
        flooded.detail = f"{result.detail}; then {flooded.detail}"
        return flooded

    def _improve(self, start: tuple[float, ...], best: PlanResult, c0: float, budget: float) -> PlanResult:
        """Anytime: searches of lower weight (config.anytime_weights) while the CPU cap allows;
        the cheapest plan wins."""
        tried = []
        for w in self.config.anytime_weights:
            if _left(c0, budget) <= 0:
                break
            cfg = dataclasses.replace(self.config, weight=w)
            r = run_search(start, self.course.goal, self.tolerance, self.motions, self.swept, self.checker,  # type: ignore[arg-type]
                           self.heuristic.seconds, cfg, _left(c0, budget), self.config.anytime_max_expansions)
            best.states_expanded += r.states_expanded
            tried.append(f"w={w:g}: {f'{r.cost_s:.1f} s' if r.success else r.reason.value}")
            if r.success and r.cost_s < best.cost_s - 1e-9:
                r.states_expanded = best.states_expanded
                r.states_generated += best.states_generated
                r.detail = best.detail
                best = r
        best.detail = (best.detail + "; " if best.detail else "") + "anytime " + ", ".join(tried)
        return best

    def annotate(self, result: PlanResult) -> None:
        """Fill in the plan's smallest footprint clearance and its estimated chances of contact."""
        from tensegrity_base.planner.risk import plan_risk

        result.min_clearance_m, result.risk, result.risk_open_loop, result.risk_first = plan_risk(self, result)
        result.margin_m = self.config.extra_margin_m
        if self.config.risk_bound > 0 and result.risk is not None:
            result.risk_bounded = result.risk <= self.config.risk_bound

    def _bound_risk(self, start: tuple[float, ...], best: PlanResult, c0: float, budget: float, expansions: int
                    ) -> PlanResult:
        """The chance constraint (PlannerConfig.risk_bound): while the plan's closed-loop risk is over the
        bound, search again with each extra margin of ``risk_margins_m`` in turn (A* only, twice the first
        plan's expansions, at least 200, within the CPU cap; the first margin that finds no path ends it);
        keep the first plan within the bound, else the one of least risk."""
        bound = self.config.risk_bound
        tried = []
        for m in self.config.risk_margins_m:
            if best.risk is None or best.risk <= bound or _left(c0, budget) <= 0:
                break
            if m not in self._margined:
                cfg = dataclasses.replace(self.config, extra_margin_m=self.config.extra_margin_m + m, risk_bound=0.0,
                                          anytime=False, flood=False)
                self._margined[m] = Planner(self.library, self.course, cfg, self.footprint)
            # about the first plan's effort each (a margin that fails to find a path in it is not worth more:
            # a wider one closes more)
            r = self._margined[m]._search(start, c0, budget, min(expansions, max(200, 2 * best.states_expanded)), False)
            if not r.success:
                tried.append(f"+{m * 100:g} cm: {r.reason.value}")
                break
            self.annotate(r)  # this planner's footprint and bound, the margined planner's margin
            r.margin_m = self._margined[m].config.extra_margin_m
            tried.append(f"+{m * 100:g} cm: risk {r.risk:.3f}")
            if r.risk is not None and r.risk < best.risk:
                r.states_expanded += best.states_expanded
                r.states_generated += best.states_generated
                r.detail = best.detail
                best = r
        if tried:
            best.detail = (best.detail + "; " if best.detail else "") + "risk bound " + ", ".join(tried)
        return best

    def _escape(self, start: np.ndarray, failed: PlanResult, t0: float, c0: float, budget: float,
                expansions: int, use_flood: bool) -> PlanResult:
        """The start is so close to an obstacle that the conservative grid check blocks every motion:
        check the first motion by exact geometry instead (poses 1 cm apart), and search on from the
        end of each motion found free, cheapest first. When the footprint at the start itself touches
        (a measured pose can put the planning footprint, which is larger than the robot, a few mm into
        an obstacle or over the boundary while the robot touches nothing), a first motion is taken if
        its end pose is clear for the planning footprint and the poses on the way are clear for the
        ``caps`` footprint (the end-cap hull, which holds every resting outline of the robot)."""
        order = np.argsort(self.motions.costs)
        last = failed
        grazing = self.course.contains_collision(start, self.footprint)
        way = self.footprint
        if grazing:
            way = named_footprint("caps", platform=self.library.platform or DEFAULT_PLATFORM)
            if self.course.contains_collision(start, way):
                return failed  # the robot's own cap hull touches: no way out that is not a contact
        for k in order.tolist():
            poses = compose(start[None, :], np.concatenate([np.zeros((1, 3)), self.motions.samples[k]]))
            if (self.course.contains_collision(poses[-1], self.footprint)
                    or any(self.course.contains_collision(p, way) for p in poses[:-1])):
                continue
            end = poses[-1]
            rest = self._search(tuple(end), c0, budget, expansions, use_flood)
            if rest.success:
                return self._combined([start, end], [self.motions.names[k]], rest, t0)
            last = rest
            if rest.reason is FailureReason.BUDGET_EXCEEDED:
                return rest
        if last is not failed:
            last.detail = "start hugs an obstacle: first motions checked by exact geometry; " + last.detail
        return last

    def replan(self, measured_pose: Sequence[float], budget_s: float | None = None, executed: int = 1,
               flood: bool | None = None) -> PlanResult:
        """Plan again from a measured pose after ``executed`` primitives of the last plan ran.

        Reuses the grids and the heuristic and (``config.replan_repair``) the last plan itself: the
        measured pose tracks it primitive by primitive, with short bridging searches where tracking
        fails and a search to the goal from the end (replan.py). If that fails, or there is no usable
        last plan, a full search from the measured pose follows within the same budget (``flood``, default
        ``config.flood``: with the lattice flood after A* or not, as in :meth:`plan`)."""
        t0, c0 = time.perf_counter(), time.thread_time()
        budget = self.config.budget_s if budget_s is None else budget_s
        pose = np.asarray(measured_pose, dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise InputError(f"replan: measured pose must be three finite numbers (x, y, heading), got {measured_pose!r}")
        last = self.last_result
        if (self.config.replan_repair and last is not None and last.success
                and 0 <= executed < len(last.primitives)):
            repaired = self._repair(pose, np.asarray(last.poses[executed:], dtype=float), t0, c0, budget)
            if repaired is not None:
                repaired.cpu_time_s = time.thread_time() - c0
                self.annotate(repaired)
                self.last_result = repaired
                return repaired
        result = self.plan(pose, _left(c0, budget), flood=flood)
        result.time_s = time.perf_counter() - t0
        result.cpu_time_s = time.thread_time() - c0
        return result

    def _repair(self, pose: np.ndarray, old: np.ndarray, t0: float, c0: float, budget: float) -> PlanResult | None:
        return repair(self, pose, old, t0, c0, budget)

    def _combined(self, poses: list[np.ndarray], names: list[str], tail: PlanResult | None, t0: float) -> PlanResult:
        index = {n: i for i, n in enumerate(self.motions.names)}
        cost = float(sum(self.motions.costs[index[n]] for n in names))
        out = PlanResult(success=True, reason=FailureReason.NONE,
                         primitives=names + (tail.primitives if tail else []),
                         poses=[tuple(float(v) for v in p) for p in poses] + (tail.poses[1:] if tail else []),
                         cost_s=cost + (tail.cost_s if tail else 0.0),
                         states_expanded=tail.states_expanded if tail else 0,
                         states_generated=tail.states_generated if tail else 0)
        out.time_s = time.perf_counter() - t0
        return out

    def predicted_poses(self, start_pose: Sequence[float], primitive_names: Sequence[str]) -> np.ndarray:
        """Poses (len + 1, 3) reached by applying the named primitives' means from ``start_pose``."""
        poses = [np.asarray(start_pose, dtype=float)]
        for name in primitive_names:
            poses.append(compose(poses[-1], np.asarray(self.library.by_name(name).mean)))
        return np.stack(poses)

    def motion_poses(self, start_pose: Sequence[float], primitive_name: str) -> np.ndarray:
        """The poses (K, 3) at which the search checked the named primitive's motion from a pose."""
        i = self.motions.names.index(primitive_name)
        return compose(np.asarray(start_pose, dtype=float)[None, :], self.motions.samples[i])
