"""Multiple shooting with free start states (`tensegrity_sim.sysid_shooting`) on a consistent synthetic run.

A roll_120_120 recording (frames every --frame-dt s) is re-simulated by exactly the rollout sysID fits
(`resimulated_runs`: tendon PIDs under the recorded targets) with hidden contact parameters, plus
Gaussian cap noise. Printed per seed:

1. the continuity gaps between windows at the hidden parameters, with the nodes where a restart from
   the recorded frames puts them and after --node-iters Adam iterations on the nodes alone (how far
   the nodes can be made to join up);
2. with --fit, the parameters identified by multiple shooting (`identify_shooting`, from the robot
   file's values), by the restart-from-frames windows and by the whole run (`identify_robust`, grid
   then multi-start Adam), against the hidden ones, with their CPU times.

    .venv/bin/python sim/bench/sysid_shooting_nodes.py --seeds 0 --noise-mm 1
    .venv/bin/python sim/bench/sysid_shooting_nodes.py --seeds 0,1 --noise-mm 1 --fit
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.sysid import BOUNDS, synthetic_runs
from tensegrity_sim.sysid_fit import identify_robust
from tensegrity_sim.sysid_shooting import (
    identify_shooting,
    initial_nodes,
    layout,
    resimulated_runs,
    shooting_loss,
)
from tensegrity_sim.sysid_windows import shooting_windows
from tensegrity_sim.terrain import Flat

NAMES = ["friction", "restitution", "baumgarte"]


def hidden_values(seed: int) -> dict[str, float]:
    """Hidden parameters of one seed, drawn inside the identified robot's neighbourhood."""
    rng = np.random.default_rng(1000 + seed)
    return {"friction": float(rng.uniform(0.6, 1.0)), "restitution": float(rng.uniform(-0.6, -0.2)),
            "baumgarte": float(rng.uniform(0.15, 0.4))}


def box_error(found: dict[str, float], hidden: dict[str, float]) -> str:
    return " ".join(f"{abs(found[n] - hidden[n]) / (BOUNDS[n][1] - BOUNDS[n][0]):.3f}" for n in NAMES)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (hidden values and noise)")
    ap.add_argument("--noise-mm", type=float, default=1.0, help="cap noise, standard deviation in mm")
    ap.add_argument("--dt", type=float, default=0.01, help="physics step (s)")
    ap.add_argument("--frame-dt", type=float, default=0.05, help="recording interval (s)")
    ap.add_argument("--window-s", type=float, default=0.2, help="shooting window length (s)")
    ap.add_argument("--node-iters", type=int, default=20, help="Adam iterations on the nodes alone")
    ap.add_argument("--fit", action="store_true", help="also fit the parameters three ways")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    model = RobotModel.build(load_robot())
    base = SimParams.from_robot(model)
    for seed in (int(s) for s in args.seeds.split(",")):
        hid = hidden_values(seed)
        hidden = SimParams.from_robot(model, **hid)
        start = next(iter(rest_states(model, hidden, args.dt).values()))
        recorded = synthetic_runs(model, hidden, start, ["roll_120_120"], Flat(), args.dt, frame_dt=args.frame_dt)
        runs = resimulated_runs(model, hidden, recorded, Flat(), args.dt, args.noise_mm / 1000, seed)
        lay = layout(runs, args.window_s, args.dt)
        nodes = initial_nodes(model, hidden, lay)
        parts: dict = {}
        with torch.enable_grad():
            data, cont = (v.detach() for v in shooting_loss(model, hidden, nodes, lay, Flat(), args.dt, parts=parts))
        print(f"seed {seed}: hidden {', '.join(f'{n} {v:.3f}' for n, v in hid.items())}; {len(lay.windows)} windows")
        print(f"  at the hidden values, nodes at the frames: data {float(data):.3e} m^2, continuity {float(cont):.3e} "
              f"m^2 ({', '.join(f'{k} {v:.1e}' for k, v in parts.items())})", flush=True)
        res = identify_shooting(model, hidden, runs, [], Flat(), args.dt, args.window_s, iters=args.node_iters,
                                node_iters=args.node_iters)
        print(f"  after {args.node_iters} Adam iterations on the nodes alone: {res.stages[-1]}", flush=True)
        if not args.fit:
            continue
        print(f"  {'method':26s} box errors ({', '.join(NAMES)})  CPU s")
        fits = {"multiple shooting": lambda rs: identify_shooting(model, base, rs, NAMES, Flat(), args.dt, args.window_s),
                "restart from frames": lambda rs: identify_robust(model, base, shooting_windows(rs, args.window_s),
                                                                  NAMES, Flat(), args.dt, 5, 2, 4, 10, 0.005, None,
                                                                  "diff", "frames"),
                "whole run": lambda rs: identify_robust(model, base, rs, NAMES, Flat(), args.dt, 5, 2, 4, 10, 0.005,
                                                        None, "zero", "frames")}
        for label, fit in fits.items():
            t0 = time.process_time()
            r = fit(runs)
            print(f"  {label:26s} {box_error(r.final, hid)}  {time.process_time() - t0:6.0f}  "
                  f"({', '.join(f'{n} {r.final[n]:.3f}' for n in NAMES)})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
