"""Where rollout gradients mean something: autograd against central differences at three step sizes.

The rollout of the gradient tests (the first roll shape from rest under the tendon PID, loss = mean
squared cap offset from a fixed point) over each --steps horizon: autograd, and central differences at
1e-4, 1e-5 and 1e-6 relative. Where the three differences disagree with each other the loss is rough
at their scale and no difference judges the gradient (docs/sim_validation.md, "Gradients").

    .venv/bin/python sim/bench/gradient_horizons.py --attachment centre_line --dt 0.01 --steps 60,300
    .venv/bin/python sim/bench/gradient_horizons.py --attachment sites --dt 0.0025 --steps 20,40,60,80
"""
from __future__ import annotations

import argparse
import time

import torch
from tensegrity_sim.controller import PidConfig, TendonPid, motor_commands
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import ATTACHMENTS, load_robot, with_attachment
from tensegrity_sim.terrain import Flat

REL_STEPS = (1e-4, 1e-5, 1e-6)
DEFAULT_PARAMS = "friction,restitution,baumgarte,stiffness_passive,damping_actuated"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--attachment", choices=ATTACHMENTS, default="centre_line", help="tendon attachment")
    ap.add_argument("--dt", type=float, default=0.01, help="physics step (s)")
    ap.add_argument("--steps", default="60,300", help="comma-separated horizons in steps")
    ap.add_argument("--params", default=DEFAULT_PARAMS, help="comma-separated parameters (SimParams names)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    model = RobotModel.build(with_attachment(load_robot(), args.attachment))
    params = SimParams.from_robot(model)
    s0 = next(iter(rest_states(model, params, args.dt).values()))
    target = torch.tensor([[200.0, 200.0, 110.0, 200.0, 200.0, 110.0]], dtype=model.dtype)

    def loss(p: SimParams, n: int) -> torch.Tensor:
        pid = TendonPid(PidConfig.from_dict(model.desc.pid), 1, args.dt)
        s = s0
        for _ in range(n):
            u = pid.update(target, tendon_lengths(model, s)[:, :6] * 1000)
            s = step(model, p, s, motor_commands(u, model.dir_flip), Flat(), args.dt)
        return ((end_caps(model, s) - end_caps(model, s0) - 0.05) ** 2).mean()

    print(f"{args.attachment}, dt {args.dt} s; differences at relative steps {REL_STEPS}")
    print(f"{'steps':>5s} {'parameter':18s} {'autograd':>12s} " + " ".join(f"{f'd {r:g}':>12s}" for r in REL_STEPS)
          + f" {'spread':>8s} {'CPU s':>6s}")
    for n in (int(v) for v in args.steps.split(",") if v):
        for name in (v for v in args.params.split(",") if v):
            t0 = time.process_time()
            value = float(getattr(params, name))
            x = torch.tensor(value, dtype=torch.float64, requires_grad=True)
            (g,) = torch.autograd.grad(loss(params.replace(**{name: x}), n), x)
            fds = []
            with torch.no_grad():
                for rel in REL_STEPS:
                    h = abs(value) * rel
                    hi = loss(params.replace(**{name: torch.tensor(value + h, dtype=torch.float64)}), n)
                    lo = loss(params.replace(**{name: torch.tensor(value - h, dtype=torch.float64)}), n)
                    fds.append(float((hi - lo) / (2 * h)))
            top = max(abs(v) for v in fds)
            spread = (max(fds) - min(fds)) / top if top else 0.0
            print(f"{n:5d} {name:18s} {float(g):12.5e} " + " ".join(f"{v:12.5e}" for v in fds)
                  + f" {spread:8.1e} {time.process_time() - t0:6.0f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
