"""Per-primitive validation table for each way of running the primitives we tried (issue 5).

Each configuration changes one documented difference between our simulator's setting and the
authors' (docs/sim_validation.md, "validation"): gait execution (the firmware's STEP_REACHED cycle with its
slack rule, `ours`, or without it, `ours-payout`, or the authors' controller, `tensegrity_sim.authors_gait`), where tendon lengths are measured (cap centres
or attachment sites on the cap surface, `site_offset_m`), the passive stiffness, and the start
(settled rest states on three faces, or the authors' unsettled start on 0,2,5). It prints, per
configuration, the comparison with the published library, the runs with a timed-out step and with a
faulted motor (MOTOR_STALL), and how many primitives meet the criteria.

    .venv/bin/python sim/bench/authors_settings.py --samples 2 --start authors
    .venv/bin/python sim/bench/authors_settings.py --configs ours,authors --samples 4 --start settled

Slow: each configuration runs 11 primitives (about 1-3 min per configuration at 2 samples).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import torch
from tensegrity_sim.authors_gait import AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.primitives import (
    Perturbation,
    all_primitive_names,
    build_library,
    faulted,
    simulate_primitive,
)
from tensegrity_sim.rest import FLIP, authors_start, relabel, rest_states
from tensegrity_sim.robot import load_robot, with_attachment
from tensegrity_sim.terrain import Flat
from tensegrity_sim.validation import HEADER, compare, load_published

#: name -> (controller, site (a site_offset_m, "sites" for the body-fixed sites, or None for the robot
#: file's setting), AuthorsGaitConfig or None, param overrides)
CONFIGS: dict[str, tuple[str, float | str | None, AuthorsGaitConfig | None, dict]] = {
    "ours": ("firmware", None, None, {}),
    "ours-payout": ("firmware-payout", None, None, {}),    # the firmware cycle without the slack rule
    "authors-controller": ("authors", None, AuthorsGaitConfig(min_length_mm={"roll": 100.0, "cw": 100.0,
                                                                             "ccw": 100.0},
                                                              range_override_mm={}), {}),
    "authors": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(), {}),
    "authors-0.7pwm": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(max_u=0.7), {}),
    "authors-k2000": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(), {"stiffness_passive": 2000.0}),
    "authors-payout": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(no_slack_payout=False), {}),
    "authors-no-latch": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(latch=False), {}),
    "ours-sites": ("firmware", AUTHORS_SITE_OFFSET_M, None, {}),
    # The authors' engine in SI (docs/sim_validation.md, "Their engine's units"): its gravity, 9.81 dm/s^2, alone,
    # and with its tendon constants, which are in g/s^2 and g/s (k 1e5 / 1e4, c 1000 there).
    "authors-their-gravity": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(gravity_mps2=0.981), {}),
    "authors-their-units": ("authors", AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig(gravity_mps2=0.981),
                            {"stiffness_actuated": 100.0, "stiffness_passive": 10.0, "damping_actuated": 1.0,
                             "damping_passive": 1.0}),
    # Body-fixed tendon sites (the robot file's `tendons.sites`, attachment 'sites'), in SI and with the
    # authors' engine's units.
    "ours-body-sites": ("firmware", "sites", None, {}),
    "authors-body-sites": ("authors", "sites", AuthorsGaitConfig(), {}),
    "authors-body-sites-their-units": ("authors", "sites", AuthorsGaitConfig(gravity_mps2=0.981),
                                       {"stiffness_actuated": 100.0, "stiffness_passive": 10.0,
                                        "damping_actuated": 1.0, "damping_passive": 1.0}),
}


STARTS = ("authors", "authors-landing", "settled", "settled-landing")


def run_config(name: str, start: str, samples: int, seed: int, only: list[str], dt: float) -> list:
    controller, site, cfg, overrides = CONFIGS[name]
    slack_rule = controller != "firmware-payout"
    controller = "firmware" if controller == "firmware-payout" else controller
    desc = load_robot("open_source_platform")
    if site == "sites":
        desc = with_attachment(desc, "sites")
    elif site is not None:
        desc = dataclasses.replace(desc, site_offset_m=site)
    model = RobotModel.build(desc, dtype=torch.float64)
    params = SimParams.from_robot(model, **overrides)
    shape = None if cfg is None else cfg.min_length_mm["roll"] + 100.0   # the authors' all-ones shape
    if start == "authors":
        rest = authors_start(model, params)
    elif start == "authors-landing":  # the same unsettled shape under the landing face's names (FLIP)
        rest = {"1,2,5": relabel(model, authors_start(model, params)["0,2,5"], 1, FLIP)}
    else:
        rest = rest_states(model, params, dt, Flat(), shape, "landing" if start == "settled-landing" else "cycle")
    gen = torch.Generator().manual_seed(seed)
    pert = Perturbation(samples=samples)
    results = [simulate_primitive(model, params, rest, n, Flat(), dt, pert, gen, controller=controller,
                                  authors_cfg=cfg, slack_rule=slack_rule) for n in only]
    lib = build_library(desc.platform, results, params, dt, Flat(), pert)
    rows = compare(lib, load_published(desc.platform))
    return [(r, int(res.timed_out.sum()), len(res.timed_out), int(faulted(res).sum()))
            for r, res in zip(rows, results, strict=True)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configs", default="ours,authors-controller,authors",
                    help=f"comma-separated configurations, of: {', '.join(CONFIGS)}")
    ap.add_argument("--start", choices=STARTS, default="authors",
                    help="authors: their unsettled start on 0,2,5; authors-landing: that start renamed by the "
                         "2-fold turn (FLIP) onto the landing face 1,2,5; settled: our rest states on the three "
                         "cycle faces; settled-landing: on the three landing faces (the twin's library)")
    ap.add_argument("--samples", type=int, default=2, help="perturbed runs per face and primitive")
    ap.add_argument("--seed", type=int, default=0, help="perturbation seed")
    ap.add_argument("--only", default="", help="comma-separated primitives (default: all 11)")
    ap.add_argument("--dt", type=float, default=0.01, help="time step in s")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    only = [n for n in args.only.split(",") if n] or all_primitive_names()
    for name in args.configs.split(","):
        if name not in CONFIGS:
            print(f"unknown configuration {name!r}; known: {', '.join(CONFIGS)}", file=sys.stderr)
            return 2
        t0 = time.time()
        rows = run_config(name, args.start, args.samples, args.seed, only, args.dt)
        print(f"\n== {name} (start {args.start}, {args.samples} samples per face, seed {args.seed}, "
              f"{time.time() - t0:.0f} s)\n{HEADER}  timeouts  faulted")
        for r, to, n, nf in rows:
            print(f"{r.row()}  {to}/{n}  {nf}/{n}")
        print(f"{name}: {sum(r.passed for r, *_ in rows)} of {len(rows)} within the strict criteria", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
