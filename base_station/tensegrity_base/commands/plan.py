"""`tensegrity-base plan COURSE --library LIB`: one motion-primitive A* plan."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tensegrity_base.planner.cli_args import add_planner_arguments, config_from_args, library_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("plan", help="plan a path on a course with the motion-primitive A* planner",
                              description="Plan from the course's start to its goal. Exit status 0 when a plan "
                                          "was found, 1 when not (the reason is printed), 2 on bad input.")
    p.add_argument("course", type=Path, help="course file (JSON or YAML, format in docs/file_formats.md)")
    add_planner_arguments(p)
    p.add_argument("--json", action="store_true",
                   help="print the result as JSON (success, reason, primitives, poses, states_expanded, time_s, ...)")
    p.add_argument("--plot", type=Path, default=None, help="write a PNG of the course and the plan here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tensegrity_base.course import load_course

    course = load_course(args.course)  # input errors stop here, before the planner (scipy) is imported
    library = library_from_args(args)
    config = config_from_args(args)
    from tensegrity_base.planner.planner import Planner

    planner = Planner(library, course, config)
    result = planner.plan()
    if args.json:
        out = result.to_dict()
        out.update({"course": str(args.course), "platform": library.platform, "goal_tolerance_m": planner.tolerance})
        print(json.dumps(out))
    else:
        if result.success:
            print(f"plan found: {len(result.primitives)} primitives, {result.cost_s:.1f} s to execute, "
                  f"{result.states_expanded} states expanded, search {1000 * result.time_s:.1f} ms "
                  f"(+ {1000 * result.setup_time_s:.1f} ms setup)")
            print(f"smallest clearance at the planned poses {100 * result.min_clearance_m:.1f} cm; estimated chance "
                  f"of contact {100 * result.risk:.1f} % closed loop, {100 * result.risk_open_loop:.1f} % open loop")
            print(" ".join(result.primitives))
        else:
            print(f"no plan: {result.reason.value} after {result.states_expanded} states expanded, "
                  f"{1000 * result.time_s:.1f} ms ({1000 * result.cpu_time_s:.1f} ms CPU)", file=sys.stderr)
            if result.detail:
                print(result.detail, file=sys.stderr)
    if args.plot:
        from tensegrity_base.planner.plot import plot_plan  # matplotlib only when asked for

        plot_plan(course, result, args.plot, planner.footprint)
    return 0 if result.success else 1
