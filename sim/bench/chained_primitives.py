"""Chained primitives against rest-state starts: which start state does a primitive library need?

For each first primitive Q (run from the canonical rest state on 0,2,5) and each second primitive P
(run from where Q left the robot, with the gait tables' re-mapping for the face it landed on), it
prints P's SE(2) change and its distance from P run from a settled rest state on the roll cycle's
faces (0,2,5; 1,2,4; 0,3,4: what the libraries were made from until 24 Dec) and on the landing
faces (1,2,5; 1,3,4; 0,3,5: the ones a forward roll lands on), each the rest state of the orbit the
landed face belongs to. Nominal parameters, one rollout each (no perturbation), firmware cycle.

    .venv/bin/python sim/bench/chained_primitives.py [--first roll_100_100,cw] [--second ...] [--dt 0.0025]
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.gaits import PRIMITIVE_NAMES, canonical_face, execution_targets_mm
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps
from tensegrity_sim.rest import LANDING_FACES, ROLL_CYCLE_FACES, face_of, rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import se2_delta, se2_pose
from tensegrity_sim.terrain import Flat


def run_batch(model, params, dt, names, faces, states):
    """Run primitive names[i] with the re-mapping of faces[i] from states[i] (each B = 1), batched:
    (SE(2) changes (N,3), end faces, end state)."""
    rows = [execution_targets_mm(n, f) for n, f in zip(names, faces, strict=True)]
    steps = max(len(r) for r in rows)
    kw = {"dtype": model.dtype, "device": model.device}
    targets = torch.tensor([r + [r[-1]] * (steps - len(r)) for r in rows], **kw)
    tol = torch.tensor([strut_tolerances_mm(n, f) for n, f in zip(names, faces, strict=True)], **kw)
    start = State.cat(states)
    res = run_gait(model, params, start, targets, tol, Flat(), dt, settle_s=1.0)
    d = se2_delta(se2_pose(end_caps(model, start)), se2_pose(end_caps(model, res.state))).cpu().numpy()
    return d, face_of(model, res.state), res.state


def pick(state: State, i: int) -> State:
    return State(state.pos[i:i + 1], state.quat[i:i + 1], state.vel[i:i + 1], state.omega[i:i + 1],
                 state.rest[i:i + 1])


def error(a, b) -> tuple[float, float]:
    """(translation m, |heading| deg) between two SE(2) changes."""
    e = np.asarray(a) - np.asarray(b)
    return float(math.hypot(e[0], e[1])), abs(math.degrees(math.atan2(math.sin(e[2]), math.cos(e[2]))))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--first", default="roll_100_100,roll_140_140,roll_120_140,cw",
                   help="comma-separated first primitives, run from the canonical rest on 0,2,5")
    p.add_argument("--second", default=",".join(PRIMITIVE_NAMES), help="comma-separated second primitives")
    p.add_argument("--dt", type=float, default=0.0025, help="physics step, s (default 0.0025, the libraries')")
    p.add_argument("--robot", default="open_source_platform", help="robot file or platform name")
    args = p.parse_args()
    torch.set_num_threads(1)
    cpu0 = time.process_time()
    model = RobotModel.build(load_robot(args.robot), dtype=torch.float64)
    params = SimParams.from_robot(model)
    rest = rest_states(model, params, args.dt, faces="both")
    first, second = args.first.split(","), args.second.split(",")
    # reference: every second primitive from the canonical rest of each orbit (0,2,5 and 0,3,5, which
    # the gait tables map alike; by the 3-fold symmetry the other faces of an orbit do the same)
    ref_faces = {"cycle": ROLL_CYCLE_FACES[0], "landing": LANDING_FACES[2]}
    ref = {}
    for orbit, f in ref_faces.items():
        d, _, _ = run_batch(model, params, args.dt, second, [f] * len(second), [rest[f]] * len(second))
        ref[orbit] = dict(zip(second, d, strict=True))
    d1, f1, s1 = run_batch(model, params, args.dt, first, [ROLL_CYCLE_FACES[0]] * len(first),
                           [rest[ROLL_CYCLE_FACES[0]]] * len(first))
    names, faces, states, tags = [], [], [], []
    for i, q in enumerate(first):
        try:
            f = canonical_face(f1[i])
        except ValueError:
            print(f"{q} from 0,2,5 ends on {f1[i]}, which the gait tables do not know: no primitive after it")
            continue
        for s in second:
            names.append(s), faces.append(f), states.append(pick(s1, i)), tags.append((q, f))
    d2, f2, _ = run_batch(model, params, args.dt, names, faces, states)
    print(f"{'after':13s} {'on':6s} {'primitive':13s} {'dx':>7s} {'dy':>7s} {'dth deg':>8s} | "
          f"{'vs cycle rest':>16s} | {'vs landing rest':>16s}")
    summary: dict[str, list] = {}
    for (q, f), n, d in zip(tags, names, d2, strict=True):
        orbit = "landing" if f in LANDING_FACES else "cycle" if f in ROLL_CYCLE_FACES else "other"
        ec, el = error(d, ref["cycle"][n]), error(d, ref["landing"][n])
        summary.setdefault(orbit, []).append((ec, el))
        print(f"{q:13s} {f:6s} {n:13s} {d[0]:+7.3f} {d[1]:+7.3f} {math.degrees(d[2]):+8.1f} | "
              f"{ec[0]:6.3f} m {ec[1]:5.1f} deg | {el[0]:6.3f} m {el[1]:5.1f} deg")
    print("\nmean error of the chained primitive (translation m, heading deg):")
    for orbit, rows in summary.items():
        a = np.array(rows)
        print(f"  landed on a {orbit} face ({len(rows)} chains): vs cycle rest {a[:, 0, 0].mean():.3f} m "
              f"{a[:, 0, 1].mean():.1f} deg; vs landing rest {a[:, 1, 0].mean():.3f} m {a[:, 1, 1].mean():.1f} deg")
    print(f"CPU {time.process_time() - cpu0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
