"""`tensegrity-sim rollout`: one primitive from a settled rest face; prints the SE(2) change and
optionally writes the end-cap trajectory (JSON) and a top-view plot (PNG)."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import canonical_face, gait_targets_mm

from tensegrity_sim.cli_common import PRIMITIVES_DT_S, add_common, setup
from tensegrity_sim.physics import end_caps
from tensegrity_sim.rest import face_of, rest_states
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import se2_delta, se2_pose


def register(sub) -> None:
    p = sub.add_parser("rollout", help="simulate one primitive from rest and report its SE(2) change",
                       description="Run PRIMITIVE from the settled rest state on --face and print the SE(2) "
                                   "change in the planner frame; --out writes the cap trajectory and a plot.")
    add_common(p, dt=PRIMITIVES_DT_S,
               dt_help=f"physics time step in s (default {PRIMITIVES_DT_S}, the primitive libraries' step, so a "
                       "rollout shows what `primitives` simulates; the contact values were identified at 0.01 s)")
    p.add_argument("primitive", help="primitive name, e.g. roll_100_100, cw, ccw")
    p.add_argument("--face", default="0,2,5", help="ground face to start on (one of the roll cycle's)")
    p.add_argument("--out", default="", help="folder for trajectory.json and trajectory.png")
    p.add_argument("--json", action="store_true",
                   help="print one JSON line instead: primitive, face, dt_s, dx_m, dy_m, dtheta_rad (the SE(2) "
                        "change in the planner frame), done_time_s, end_face")
    p.set_defaults(func=run_rollout)


def run_rollout(args) -> int:
    model, params, terrain = setup(args)
    face = canonical_face(args.face)
    rest = rest_states(model, params, args.dt, terrain)
    if face not in rest:
        raise InputError(f"--face {args.face}: no settled rest state there; have {', '.join(rest)}")
    s0 = rest[face]
    targets = torch.tensor([gait_targets_mm(args.primitive, face)], dtype=model.dtype, device=model.device)
    tol = torch.tensor(strut_tolerances_mm(args.primitive, face), dtype=model.dtype, device=model.device)
    with torch.no_grad():
        res = run_gait(model, params, s0, targets, tol, terrain, args.dt, record_every=5)
        d = se2_delta(se2_pose(end_caps(model, s0)), se2_pose(end_caps(model, res.state)))[0]
    end_face = face_of(model, res.state)[0]
    if args.json:
        print(json.dumps({"primitive": args.primitive, "face": face, "dt_s": args.dt, "dx_m": float(d[0]),
                          "dy_m": float(d[1]), "dtheta_rad": float(d[2]),
                          "done_time_s": float(res.done_time_s[0]), "end_face": end_face}))
    else:
        print(f"{args.primitive} from {face}: dx {d[0]:+.3f} m, dy {d[1]:+.3f} m, dtheta {math.degrees(d[2]):+.1f} "
              f"deg, done after {float(res.done_time_s[0]):.2f} s, ends on {end_face}")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        caps = res.caps[:, 0].cpu().numpy()
        (out / "trajectory.json").write_text(json.dumps({
            "version": 1, "kind": "tensegrity-sim-trajectory", "primitive": args.primitive, "face": face,
            "times_s": res.times_s.tolist(), "endcaps_m": caps.tolist()}))
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 5))
        for c in range(6):
            ax.plot(caps[:, c, 0], caps[:, c, 1], label=f"cap {c}")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{args.primitive} from face {face} (top view)")
        ax.legend(fontsize=7)
        fig.savefig(out / "trajectory.png", dpi=100)
        plt.close(fig)
        print(f"wrote {out / 'trajectory.json'} and {out / 'trajectory.png'}", file=sys.stderr if args.json else sys.stdout)
    return 0
