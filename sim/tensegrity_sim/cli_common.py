"""Options shared by the sub-commands: robot file, time step, dtype, device, threads, terrain."""
from __future__ import annotations

import argparse
import sys

import torch
from tensegrity_base.errors import InputError
from tensegrity_base.physical_checks import PARAM_RANGES, check_param

from tensegrity_sim import physics
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.robot import ATTACHMENTS, load_robot, with_attachment
from tensegrity_sim.terrain import Terrain, parse_terrain
from tensegrity_sim.timestep import PHYSICS_DT_S

#: The physics step (s) that `primitives` generates libraries at and `rollout` simulates one primitive at,
#: which the SIL twin's physics and `Simulator` also step; `sysid` and `synth-runs` default to it too, so
#: parameters are identified at the step they are simulated with: timestep.PHYSICS_DT_S, one value for all.
PRIMITIVES_DT_S = PHYSICS_DT_S
#: The largest step measured stable for robots on body-fixed tendon sites (docs/sim_validation.md).
SITES_DT_S = 0.0025


def _range_text(lo: float | None, hi: float | None) -> str:
    return f">= {lo:g}" if hi is None else f"in [{lo:g}, {hi:g}]"


def add_common(p: argparse.ArgumentParser, dt: float = PRIMITIVES_DT_S, dt_help: str = "") -> None:
    p.add_argument("--robot", default="open_source_platform",
                   help="robot description: a built-in platform name or a path to a robot JSON file")
    p.add_argument("--dt", type=float, default=dt,
                   help=dt_help or f"simulation time step in s (default {dt}, the libraries' and the twin's step; "
                        "the robot files' contact values were identified at 0.01 s in the authors' engine)")
    p.add_argument("--dtype", choices=("float64", "float32"), default="float64", help="tensor precision")
    p.add_argument("--device", default="cpu", help="torch device, e.g. cpu or cuda")
    p.add_argument("--threads", type=int, default=1, help="CPU threads for torch (default 1)")
    p.add_argument("--workers", type=int, default=1,
                   help="threads stepping a large batch's cache-sized chunks side by side (default 1; 2 on a "
                        "2-core machine with --threads 1 is faster from 1,024 robots at float64; same results)")
    p.add_argument("--attachment", choices=ATTACHMENTS, default=None,
                   help="where tendons attach: centre_line = on the line between the cap centres (less "
                        "site_offset_m); sites = at the robot file's body-fixed sites (tendons.sites), which "
                        "also turn a strut about its own axis; default: the robot file's tendons.attachment")
    p.add_argument("--terrain", default="flat",
                   help="flat | incline:DEG[:AZ_DEG] | step:EDGE_X_M:DROP_M | patches:MU_SCALE:X0:X1:Y0:Y1[,...]")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override a physics parameter; repeatable. Names and accepted ranges: "
                        + "; ".join(f"{k} {_range_text(lo, hi)}" for k, (lo, hi) in PARAM_RANGES.items())
                        + " (NaN and inf are refused)")


def setup(args) -> tuple[RobotModel, SimParams, Terrain]:
    if not 0 < args.dt <= 0.05:
        raise InputError(f"--dt must be in (0, 0.05] s, got {args.dt}")
    torch.set_num_threads(max(1, args.threads))
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    physics.set_step_workers(args.workers)
    dtype = torch.float64 if args.dtype == "float64" else torch.float32
    desc = load_robot(args.robot)
    if args.attachment is not None:
        desc = with_attachment(desc, args.attachment)
    if desc.attachment == "sites" and args.dt > SITES_DT_S:
        print(f"warning: --dt {args.dt} s with body-fixed tendon sites: above {SITES_DT_S} s stiff tendons can "
              "spin a strut up about its own axis until the step blows up (docs/sim_validation.md, \"Body-fixed tendon "
              "sites\")", file=sys.stderr)
    model = RobotModel.build(desc, dtype=dtype, device=args.device)
    overrides = {}
    for item in args.param:
        name, _, value = item.partition("=")
        if name not in SimParams.names():
            raise InputError(f"--param {item!r}: unknown parameter {name!r}; known: {', '.join(SimParams.names())}")
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"--param {item!r}: value {value!r} is not a number") from None
        overrides[name] = check_param(name, number, f"--param {name}")
    return model, SimParams.from_robot(model, **overrides), parse_terrain(args.terrain)
