"""Command-line options shared by `tensegrity-base plan` and `tensegrity-base bench-plan`."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

from tensegrity_base.data_files import DEFAULT_PLATFORM, published_library
from tensegrity_base.errors import InputError
from tensegrity_base.planner.config import HEURISTICS, PRUNING_MODES, PlannerConfig, load_config

if TYPE_CHECKING:
    from tensegrity_base.planner.library import PrimitiveLibrary


def default_library_path(platform: str | None = None) -> Path:
    """The packaged published primitive table of ``platform`` (default open_source_platform)."""
    return published_library(platform or DEFAULT_PLATFORM)


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--library", type=Path, default=None,
                        help="primitive library: a file in our format, or the authors' primitive_tables.json "
                             "read through the importer (default: the packaged published table of --platform, "
                             "data/libraries/published_PLATFORM.json)")
    parser.add_argument("--platform", default=None,
                        help=f"robot build (default {DEFAULT_PLATFORM}): picks the default library, the table "
                             "imported from primitive_tables.json and the footprint's robot file; for a file "
                             "in our format it must match the file's")
    parser.add_argument("--primitives", default=None,
                        help="comma-separated subset of primitives, by index in the library (the paper's numbering "
                             "for imported tables: 0-8 rolls, 9 cw, 10 ccw) or by name, e.g. 0,9,10")
    parser.add_argument("--config", type=Path, default=None,
                        help="planner settings file (JSON or YAML, keys of PlannerConfig); options below override it")
    parser.add_argument("--budget-s", type=float, default=None,
                        help="secondary cap per plan in seconds of CPU time (the budget itself is --max-expansions)")
    parser.add_argument("--max-expansions", type=int, default=None,
                        help="A* expansions per search before the exhaustive lattice flood takes over (deterministic)")
    parser.add_argument("--no-flood", action="store_true",
                        help="no lattice flood after A* gives up (A*'s verdict only; 'goal_unreachable' is then no proof)")
    parser.add_argument("--anytime", action="store_true",
                        help="after the first plan, keep improving it with lower weights while the budget lasts")
    parser.add_argument("--weight", type=float, default=None, help="weighted-A* heuristic weight (>= 1)")
    parser.add_argument("--pruning", choices=PRUNING_MODES, default=None,
                        help="near-duplicate rule: bins (x, y, heading hash), radius (paper's rule, heading-aware), "
                             "radius_xy (paper's rule as published, position only)")
    parser.add_argument("--heuristic", choices=HEURISTICS, default=None,
                        help="distance part of the heuristic: grid (obstacle-aware) or euclidean")
    parser.add_argument("--no-primitive-heuristic", action="store_true",
                        help="do not combine the distance heuristic with the library's free-space cost-to-go table")
    parser.add_argument("--footprint", choices=("reference", "caps", "rectangle"), default=None,
                        help="robot footprint: reference (end-cap hull united with the paper's rectangle, default), "
                             "caps (the end-cap hull alone, 0.30 x 0.28 m) or rectangle (paper's 0.33 x 0.15 m)")
    parser.add_argument("--narrow-factor", type=float, default=None,
                        help="cost factor of grid cells too narrow for the circumscribed disc in the heuristic "
                             "(1 = plain distance)")
    parser.add_argument("--batch", type=int, default=None, help="open nodes expanded per vectorised step")
    parser.add_argument("--endpoint-check-only", action="store_true",
                        help="THE PAPER'S LOOSER CHECK, for comparison only: a primitive is free when the footprint "
                             "at its end pose is clear, whatever it sweeps on the way (plans may pass through "
                             "obstacles); the default checks the whole motion")
    parser.add_argument("--risk-bound", type=float, default=None,
                        help="chance constraint: largest estimated closed-loop chance of contact per plan before "
                             "the search is repeated with extra margins (default 0.01; 0 = off)")
    parser.add_argument("--goal-tolerance", type=float, default=None,
                        help="goal tolerance in metres, overriding the course's")


def config_from_args(args: argparse.Namespace) -> PlannerConfig:
    """PlannerConfig from --config plus the individual overrides."""
    base = load_config(args.config) if args.config else PlannerConfig()
    changes: dict[str, object] = {}
    for arg, field in (("budget_s", "budget_s"), ("max_expansions", "max_expansions"), ("weight", "weight"), ("pruning", "pruning"),
                       ("heuristic", "heuristic"), ("footprint", "footprint"), ("batch", "expand_batch"), ("narrow_factor", "narrow_factor"),
                       ("goal_tolerance", "goal_tolerance_m")):
        value = getattr(args, arg, None)
        if value is not None:
            changes[field] = value
    if getattr(args, "endpoint_check_only", False):
        changes["endpoint_check_only"] = True
    if getattr(args, "risk_bound", None) is not None:
        changes["risk_bound"] = args.risk_bound
    if getattr(args, "no_flood", False):
        changes["flood"] = False
    if getattr(args, "anytime", False):
        changes["anytime"] = True
    if getattr(args, "no_primitive_heuristic", False):
        changes["primitive_heuristic"] = False
    return dataclasses.replace(base, **changes)


def library_from_args(args: argparse.Namespace) -> PrimitiveLibrary:
    """Load --library (with --platform) and apply --primitives."""
    from tensegrity_base.planner.library import load_library  # numpy: not needed for --help

    lib = load_library(args.library or default_library_path(args.platform), args.platform)
    if args.primitives:
        selection: list[int | str] = []
        for item in args.primitives.split(","):
            item = item.strip()
            if item.isdigit():
                if int(item) >= len(lib.primitives):
                    raise InputError(f"--primitives: index {item} out of range (library has {len(lib.primitives)})")
                selection.append(int(item))
            elif item:
                selection.append(item)
        lib = lib.subset(selection)
    return lib
