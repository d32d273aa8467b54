"""One primitive's samples, one line each, as `tensegrity-sim primitives` makes them (the library's mean
is their average; a primitive with two outcomes shows here as two clusters).

    .venv/bin/python sim/bench/primitive_samples.py roll_140_140 [--faces landing] [--samples 8] [--seed 0]

Prints, for the library's perturbation (friction, restitution, Baumgarte, stiffness, 2 mm cap jitter)
and again at the nominal parameters (cap jitter only): start face, end face, dx, dy (m) and dtheta
(deg) in the planner frame, then the mean and standard deviation over the kept samples.
"""

from __future__ import annotations

import argparse
import math
import sys

import torch
from tensegrity_sim.cli import build_parser
from tensegrity_sim.cli_common import setup
from tensegrity_sim.primitives import Perturbation, all_primitive_names, kept, simulate_primitive
from tensegrity_sim.rest import rest_states


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("primitive", help="primitive name, e.g. roll_140_140")
    ap.add_argument("--faces", choices=("cycle", "landing", "both"), default="landing",
                    help="rest faces the samples start on (as tensegrity-sim primitives --faces; default landing)")
    ap.add_argument("--samples", type=int, default=8, help="samples per start face (default 8, the library's)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the perturbations (default 0)")
    args = ap.parse_args(argv)
    if args.primitive not in all_primitive_names():
        print(f"primitive_samples: unknown primitive {args.primitive!r}; known: {', '.join(all_primitive_names())}",
              file=sys.stderr)
        return 2
    if args.samples < 1:
        print(f"primitive_samples: --samples must be at least 1, got {args.samples}", file=sys.stderr)
        return 2
    sim_args = build_parser().parse_args(["primitives", "--out", "unused.json", "--faces", args.faces])
    model, params, terrain = setup(sim_args)
    rest = rest_states(model, params, sim_args.dt, terrain, None, faces=args.faces)
    nominal = Perturbation(samples=args.samples, rel_friction=0.0, abs_restitution=0.0, rel_baumgarte=0.0,
                           rel_stiffness=0.0)
    for label, pert in (("library perturbation", Perturbation(samples=args.samples)),
                        ("nominal parameters, cap jitter only", nominal)):
        s = simulate_primitive(model, params, rest, args.primitive, terrain, sim_args.dt, pert,
                               torch.Generator().manual_seed(args.seed))
        keep = kept(s)
        print(f"{args.primitive}, {label}: {int(keep.sum())} of {len(keep)} samples kept")
        for i in range(len(keep)):
            dx, dy, dth = s.delta[i]
            print(f"  {s.start_faces[i]} -> {s.end_faces[i]}  dx {dx:+.3f}  dy {dy:+.3f}  dth {math.degrees(dth):+6.1f} deg"
                  + ("" if keep[i] else "  (not kept)"))
        d = s.delta[keep]
        print(f"  mean dx {d[:, 0].mean():.3f} dy {d[:, 1].mean():.3f} dth {math.degrees(d[:, 2].mean()):+.1f} deg;"
              f" sd dx {d[:, 0].std():.3f} dth {math.degrees(d[:, 2].std()):.1f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
