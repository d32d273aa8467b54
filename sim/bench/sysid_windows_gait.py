"""SysID on a synthetic gait run, over the whole run and over multiple-shooting windows.

A roll recorded every --frame-dt s with hidden contact parameters (seeded, deterministic) is fitted by
the robust method (grid, then multi-start Adam; `tensegrity-sim sysid --method robust`) once over the
whole run and once over windows of each --windows length (`sysid --window-s`). Prints, per setting, the
identified values against the hidden ones, the loss cut and the CPU time.

    .venv/bin/python sim/bench/sysid_windows_gait.py --windows 0.1,0.2 [--primitive roll_120_120]
    .venv/bin/python sim/bench/sysid_windows_gait.py --windows 0.1,0.2,0.5 --gradients
"""
from __future__ import annotations

import argparse
import time

import torch
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.sysid import rollout_loss, synthetic_runs
from tensegrity_sim.sysid_fit import identify_robust
from tensegrity_sim.sysid_windows import shooting_windows
from tensegrity_sim.terrain import Flat

HIDDEN = {"friction": 0.8, "restitution": -0.5, "baumgarte": 0.25}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--primitive", default="roll_120_120", help="the recorded gait")
    ap.add_argument("--windows", default="0.1,0.2", help="comma-separated window lengths (s); the whole run always")
    ap.add_argument("--dt", type=float, default=0.01, help="physics step (s) of the recording and the fit")
    ap.add_argument("--frame-dt", type=float, default=0.05, help="recording interval (s)")
    ap.add_argument("--grid-points", type=int, default=5, help="grid values per parameter and level")
    ap.add_argument("--zooms", type=int, default=2, help="finer grid levels")
    ap.add_argument("--iters", type=int, default=10, help="Adam iterations")
    ap.add_argument("--gradients", action="store_true",
                    help="instead of fitting, print autograd and central differences (1e-4, 1e-5, 1e-6 relative) of "
                         "each setting's loss at friction 0.9, restitution -0.4, baumgarte 0.3")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    model = RobotModel.build(load_robot())
    hidden = SimParams.from_robot(model, **HIDDEN)
    start = next(iter(rest_states(model, hidden, args.dt).values()))
    runs = synthetic_runs(model, hidden, start, [args.primitive], Flat(), args.dt, frame_dt=args.frame_dt)
    print(f"{args.primitive}: {runs[0].times[-1]:.2f} s recorded every {args.frame_dt} s at dt {args.dt} s; "
          f"hidden {HIDDEN}; fit from the robot file's values")
    base = SimParams.from_robot(model)
    settings = [("whole run", runs)] + [(f"windows {w} s", shooting_windows(runs, w))
                                         for w in (float(v) for v in args.windows.split(",") if v)]
    if args.gradients:
        at = {"friction": 0.9, "restitution": -0.4, "baumgarte": 0.3}
        for label, rs in settings:
            for name, value in at.items():
                def loss(x, name=name, rs=rs):
                    return rollout_loss(model, base.replace(**{name: x}), rs, Flat(), args.dt, "diff", "frames")
                x = torch.tensor(value, dtype=torch.float64, requires_grad=True)
                (g,) = torch.autograd.grad(loss(x), x)
                fds = []
                with torch.no_grad():
                    for rel in (1e-4, 1e-5, 1e-6):
                        h = abs(value) * rel
                        fds.append(float((loss(torch.tensor(value + h, dtype=torch.float64))
                                          - loss(torch.tensor(value - h, dtype=torch.float64))) / (2 * h)))
                print(f"{label:14s} {name:12s} autograd {float(g):+.5e}  differences "
                      + " ".join(f"{v:+.5e}" for v in fds), flush=True)
        return 0
    print(f"{'setting':14s} {'rollouts':>8s} " + " ".join(f"{n:>12s}" for n in HIDDEN)
          + f" {'loss cut':>9s} {'CPU s':>6s}")
    for label, rs in settings:
        t0 = time.process_time()
        res = identify_robust(model, base, rs, list(HIDDEN), Flat(), args.dt, args.grid_points, args.zooms, 4,
                              args.iters, 0.005, None, "diff", "frames")
        cut = res.losses[0] / res.best_loss if res.best_loss > 0 else float("inf")
        print(f"{label:14s} {len(rs):8d} " + " ".join(f"{res.final[n]:12.4f}" for n in HIDDEN)
              + f" {cut:8.1f}x {time.process_time() - t0:6.0f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
