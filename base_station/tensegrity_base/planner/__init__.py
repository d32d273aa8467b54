"""Motion-primitive A* planner: library format, footprint, collision grid, heuristic, search.

Public API (see README.md beside this file)::

    from tensegrity_base.planner import Planner, PlannerConfig, load_library
    from tensegrity_base.course import load_course
    planner = Planner(load_library(lib_path), load_course(course_path), PlannerConfig())
    result = planner.plan()          # PlanResult: success, reason, primitives, poses, ...
    result = planner.replan(pose)    # reuses grids and heuristic
"""
from __future__ import annotations

import importlib
from typing import Any

# Names are imported on first use (PEP 562), so that importing one small module of this package
# (config, library) for a command's --help does not pay for scipy and matplotlib.
_HOME = {
    "PlannerConfig": "config", "config_from_dict": "config", "load_config": "config",
    "Footprint": "footprint", "default_footprint": "footprint", "named_footprint": "footprint",
    "Primitive": "library", "PrimitiveLibrary": "library", "load_library": "library", "save_library": "library",
    "Planner": "planner", "plot_plan": "plot", "FailureReason": "result", "PlanResult": "result",
}
__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
