"""Creep under the regularised friction law: the robot at rest, held, its caps sliding below v_eps.

A regularised law (contact.FRICTION_MODEL "regularised", friction_regularised.py) has no true sticking: a
cap held by a tangential load f_t < mu f_n slides at v_eps r / sqrt(1 - r^2), r = f_t / (mu f_n). On the
robot at rest the load is the tendons' pretension. Each roll-cycle face's rest state (settled under the
default Coulomb law and --contact) is held with every motor at 0 for --seconds, once under the Coulomb law
and once under the regularised law at each --veps; the cap's horizontal speed over the last quarter (after
the transient of switching the law) is printed per law, as the mean and the largest over the six caps.

    .venv/bin/python sim/bench/friction_creep.py --veps 0.001,0.005,0.01 --seconds 4 --dt 0.0025
"""
from __future__ import annotations

import argparse
import math
import sys

import torch
from tensegrity_sim import contact, physics
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.physics import end_caps, step
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.terrain import Flat


def hold(model: RobotModel, params: SimParams, state, dt: float, seconds: float) -> torch.Tensor:
    """Horizontal speed (m/s) of each of the six caps over the last quarter of a hold of `seconds`."""
    cmd = torch.zeros(state.batch, 6, dtype=state.pos.dtype)
    n = max(2, round(seconds / dt))
    mid = None
    for i in range(n):
        state = step(model, params, state, cmd, Flat(), dt)
        if i == n - n // 4 - 1:
            mid = end_caps(model, state)
    moved = (end_caps(model, state) - mid)[..., :2].norm(dim=-1)
    return moved.view(-1) / ((n // 4) * dt)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--veps", default="0.001,0.005,0.01", help="comma-separated v_eps of the regularised law, m/s")
    ap.add_argument("--seconds", type=float, default=1.0, help="length of each hold, s (default 1)")
    ap.add_argument("--dt", type=float, default=0.0025, help="physics step, s (default 0.0025)")
    ap.add_argument("--contact", choices=("per_step", "spring"), default="spring",
                    help="physics.CONTACT_MODEL, the normal law (default spring: its time scale is physical)")
    ap.add_argument("--faces", default="0,2,5", help="roll-cycle faces to hold, ';'-separated (default 0,2,5; "
                    "the other two are its mirror images)")
    ap.add_argument("--robot", default="open_source_platform", help="robot file name or path")
    args = ap.parse_args(argv)
    try:
        veps = [float(v) for v in args.veps.split(",") if v.strip()]
    except ValueError:
        print(f"--veps must be velocities in m/s, got {args.veps!r}", file=sys.stderr)
        return 2
    if not veps or any(not (math.isfinite(v) and v > 0) for v in veps):
        print(f"--veps must be velocities > 0 m/s, got {args.veps!r}", file=sys.stderr)
        return 2
    if not (math.isfinite(args.seconds) and args.seconds > 0) or not (math.isfinite(args.dt) and 0 < args.dt <= 0.05):
        print("--seconds must be > 0 and --dt in (0, 0.05] s", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    physics.CONTACT_MODEL = args.contact
    model = RobotModel.build(load_robot(args.robot))
    params = SimParams.from_robot(model)
    rest = rest_states(model, params, args.dt)
    print(f"{args.robot}, contact {args.contact}, dt {args.dt} s, hold {args.seconds} s, friction "
          f"{float(params.friction.reshape(-1)[0]):g}; cap speed over the hold's last quarter, mm/s")
    print("| face | law | mean | max |\n| --- | --- | ---: | ---: |")
    laws = [("coulomb", None)] + [("regularised", v) for v in veps]
    faces = [f for f in args.faces.split(";") if f]
    unknown = [f for f in faces if f not in rest]
    if unknown:
        print(f"--faces: not a roll-cycle face {unknown}; there are {list(rest)}", file=sys.stderr)
        return 2
    for face in faces:
        state = rest[face]
        for law, v in laws:
            contact.FRICTION_MODEL = law
            if v is not None:
                contact.FRICTION_VEPS_MPS = v
            speed = hold(model, params, state, args.dt, args.seconds) * 1e3
            name = law if v is None else f"{law}, v_eps {1e3 * v:g} mm/s"
            print(f"| {face} | {name} | {float(speed.mean()):.4f} | {float(speed.max()):.4f} |", flush=True)
    contact.FRICTION_MODEL = "coulomb"
    return 0


if __name__ == "__main__":
    sys.exit(main())
