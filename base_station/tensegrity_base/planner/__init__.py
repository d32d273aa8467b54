"""Motion-primitive A* planner: library format, footprint, collision grid, heuristic, search.

Public API (see README.md beside this file)::

    from tensegrity_base.planner import Planner, PlannerConfig, load_library
    from tensegrity_base.course import load_course
    planner = Planner(load_library(lib_path), load_course(course_path), PlannerConfig())
    result = planner.plan()          # PlanResult: success, reason, primitives, poses, ...
    result = planner.replan(pose)    # reuses grids and heuristic
"""
from tensegrity_base.planner.config import PlannerConfig, config_from_dict, load_config
from tensegrity_base.planner.footprint import Footprint, default_footprint, named_footprint
from tensegrity_base.planner.library import Primitive, PrimitiveLibrary, load_library, save_library
from tensegrity_base.planner.planner import Planner
from tensegrity_base.planner.plot import plot_plan
from tensegrity_base.planner.result import FailureReason, PlanResult

__all__ = ["FailureReason", "Footprint", "PlanResult", "Planner", "PlannerConfig", "Primitive",
           "PrimitiveLibrary", "config_from_dict", "default_footprint", "load_config", "load_library",
           "named_footprint", "plot_plan", "save_library"]
