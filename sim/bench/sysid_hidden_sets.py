"""System identification on synthetic runs with hidden contact parameters: the table in docs/sim_validation.md.

For each hidden (mu, epsilon, beta): `sysid.identification_runs` simulates 4 drops (2-5 cm) and 4
throws (0.3-0.4 m/s) with the hidden values, 3 + 3 train and 1 + 1 are held out, and `sysid_fit.identify_robust` (the
`tensegrity-sim sysid` default) fits all three from the robot file's values. Prints one markdown row
per set: identified values, the training and held-out loss cuts, and the wall time. A benchmark
script, not a test (tests/python/sim/test_sysid_robust.py asserts three of these sets).

    .venv/bin/python sim/bench/sysid_hidden_sets.py [--sets "0.8,-0.5,0.25;1.25,0.2,0.8"]
"""
from __future__ import annotations

import argparse
import time

import torch
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.sysid import identification_runs
from tensegrity_sim.sysid_fit import CONTACT, identify_robust
from tensegrity_sim.terrain import Flat

DT = 0.01
DEFAULT_SETS = "0.8,-0.5,0.25;1.0,-0.1,0.4;0.5,-0.35,0.15;0.35,-0.7,0.6;0.95,-0.3,0.3;0.6,-0.6,0.1;1.25,0.2,0.8"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default=DEFAULT_SETS, help="hidden 'mu,epsilon,beta' sets separated by ';'")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    model = RobotModel.build(load_robot("open_source_platform"))
    params = SimParams.from_robot(model)
    rests = list(rest_states(model, params, DT).values())
    print("| hidden (mu, eps, beta) | identified | loss cut (train) | held-out loss cut | wall |")
    print("| --- | --- | --- | --- | --- |")
    for item in args.sets.split(";"):
        mu, eps, beta = (float(v) for v in item.split(","))
        hidden = SimParams.from_robot(model, friction=mu, restitution=eps, baumgarte=beta)
        train, holdout = identification_runs(model, hidden, rests, Flat(), DT)
        t0 = time.time()
        res = identify_robust(model, params, train, list(CONTACT), Flat(), DT, holdout=holdout)
        f = res.final
        print(f"| ({mu}, {eps}, {beta}) | ({f['friction']:.3f}, {f['restitution']:.3f}, {f['baumgarte']:.3f}) | "
              f"{res.losses[0] / res.best_loss:.0f}x | {res.holdout_loss_initial / res.holdout_loss_final:.0f}x | "
              f"{time.time() - t0:.0f} s |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
