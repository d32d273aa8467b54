"""`tensegrity-sim primitives` and `tensegrity-sim validate`."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import torch
from tensegrity_base.errors import InputError
from tensegrity_base.planner.library import load_library, save_library
from tqdm import tqdm

from tensegrity_sim.authors_gait import AUTHORS_SITE_OFFSET_M, AuthorsGaitConfig
from tensegrity_sim.cli_common import PRIMITIVES_DT_S, add_common, setup
from tensegrity_sim.model import RobotModel
from tensegrity_sim.primitives import (
    Perturbation,
    all_primitive_names,
    build_library,
    chain_share,
    simulate_primitive,
)
from tensegrity_sim.rest import FACE_SETS, authors_start, rest_states
from tensegrity_sim.validation import CRITERIA, HEADER, PUBLISHED_TABLES, compare, load_published, summary


def register(sub) -> None:
    p = sub.add_parser("primitives", help="simulate every primitive and write a primitive library",
                       description="Simulate the 11 Table I primitives from settled rest states on each ground "
                                   "face, over perturbed starts and parameters, and write the planner's library "
                                   "format (SE(2) mean and covariance in the planner frame).")
    # 2.5 ms: the strut's 200 Hz PID then ticks every second step, as on the board (at 10 ms it could only
    # run at 100 Hz), the authors' controller keeps its 100 Hz, and halving the step again moves the
    # rolls' mean forward errors by 1-12 points, where going from 10 to 2.5 ms moved them by up to 36
    # (docs/sim_validation.md, "The physics step").
    add_common(p, dt=PRIMITIVES_DT_S,
               dt_help=f"physics time step in s (default {PRIMITIVES_DT_S}: the strut's 200 Hz PID ticks every "
                       "second step; halving it still moves the means by more than 3 mm and 1 deg, docs/sim_validation.md, "
                       "\"Convergence in the physics step\"; the contact values were identified at 0.01 s in the "
                       "authors' engine)")
    p.add_argument("--out", required=True, help="library JSON to write")
    p.add_argument("--samples", type=int, default=8, help="perturbed runs per ground face and primitive")
    p.add_argument("--seed", type=int, default=0, help="seed of the torch.Generator for perturbations")
    p.add_argument("--only", default="", help="comma-separated primitive names (default: all 11)")
    p.add_argument("--start", choices=("settled", "authors"), default="settled",
                   help="settled: rest states settled on the three faces of the roll cycle (pooled); authors: "
                        "the authors' unsettled start caps from the robot file, canonical face only")
    # The default is the firmware's cycle: the library must predict what our struts do with a
    # primitive (the planner plans with it); the authors' execution is for validation against the
    # published library, which their simulator made that way (docs/sim_validation.md, validation).
    p.add_argument("--faces", choices=FACE_SETS, default="cycle",
                   help="settled starts on: cycle = the gait tables' roll cycle 0,2,5; 1,2,4; 0,3,4 (default); "
                        "landing = the faces a forward roll lands on and keeps to, 1,2,5; 1,3,4; 0,3,5 (what "
                        "every primitive after the first starts from; sim/tensegrity_sim/rest.py); both = all six")
    p.add_argument("--chainable", type=float, default=None, metavar="SHARE",
                   help="leave out every primitive of which fewer than SHARE (0-1) of the samples end on a "
                        "face of the rest faces (--faces) without a fault: after it the next primitive would "
                        "start where the library has no prediction (e.g. 0.9; default: keep all)")
    p.add_argument("--controller", choices=("authors", "firmware"), default="firmware",
                   help="gait execution: firmware (default) = the strut firmware's PID and STEP_REACHED cycle "
                        "with the robot file's lengths, i.e. what the robot does; authors = the authors' "
                        "simulator's, which made the published library: a per-tendon PID that stops each motor "
                        "on arrival and never pays out a slack tendon, site-to-site lengths "
                        "(tensegrity_sim.authors_gait)")
    p.add_argument("--no-slack-rule", action="store_true",
                   help="--controller firmware without the strut's slack rule (a tendon paid out at full command "
                        "whose length stops growing keeps being paid out): the firmware before the rule, for "
                        "comparison; the library default has the rule (tensegrity_sim.controller.SlackRule)")
    p.add_argument("--site-offset-m", type=float, default=None,
                   help="tendon attachment inset from each cap centre (m), overriding the robot file's "
                        f"site_offset_m; default: the robot file's for --controller firmware, "
                        f"{AUTHORS_SITE_OFFSET_M} (the authors' geometry) for --controller authors with "
                        "centre-line tendons")
    p.add_argument("--compare", default=str(PUBLISHED_TABLES),
                   help="published primitive_tables.json to compare against ('' to skip)")
    p.set_defaults(func=run_primitives)

    v = sub.add_parser("validate", help="compare a library with the published one",
                       description="Print per-primitive differences between LIBRARY and the authors' published "
                                   "library, against the strict criteria (rolls: 2-D translation error within "
                                   "25 % of the published translation and heading within 6 deg; turns: heading "
                                   "within 30 % of the published turn).")
    v.add_argument("library", help="library JSON in our format")
    v.add_argument("--platform", default=None, help="published build to compare with (default: the library's)")
    v.add_argument("--published", default=str(PUBLISHED_TABLES), help="published primitive_tables.json")
    v.add_argument("--json", action="store_true", help="print the comparison as JSON")
    v.set_defaults(func=run_validate)


def run_primitives(args) -> int:
    model, params, terrain = setup(args)
    sites = model.sites is not None
    if sites and args.site_offset_m:
        raise InputError("--site-offset-m applies to centre-line tendons; with body-fixed sites the sites say "
                         "where each tendon ends")
    site = args.site_offset_m if args.site_offset_m is not None else (
        AUTHORS_SITE_OFFSET_M if args.controller == "authors" and not sites else None)
    if site is not None and not sites:
        if not 0.0 <= site < model.cap_radius + 1e-12:
            raise InputError(f"--site-offset-m must be in [0, cap radius {model.cap_radius} m], got {site}")
        model = RobotModel.build(dataclasses.replace(model.desc, site_offset_m=site), dtype=model.dtype,
                                 device=model.device)
    cfg = AuthorsGaitConfig()
    shape_mm = cfg.min_length_mm["roll"] + 100.0 if args.controller == "authors" else None
    names = [n for n in args.only.split(",") if n] or all_primitive_names()
    unknown = [n for n in names if n not in all_primitive_names()]
    if unknown:
        raise InputError(f"--only: unknown primitive(s) {unknown}; known: {', '.join(all_primitive_names())}")
    if args.chainable is not None and not 0.0 <= args.chainable <= 1.0:
        raise InputError(f"--chainable must be a share between 0 and 1, got {args.chainable}")
    if args.samples < 1:
        raise InputError(f"--samples must be at least 1, got {args.samples}")
    gen = torch.Generator().manual_seed(args.seed)
    pert = Perturbation(samples=args.samples)
    if args.start == "authors":
        print("starting from the robot file's start caps as they are (not settled), face 0,2,5 ...")
        rest = authors_start(model, params)
    else:
        print(f"settling rest states ({model.desc.platform}, dt = {args.dt} s, {terrain.describe()}) ...")
        rest = rest_states(model, params, args.dt, terrain, shape_mm, faces=args.faces)
    print(f"rest faces: {', '.join(rest)}")
    results = []
    with tqdm(total=len(names), unit="primitive") as bar:
        for name in names:
            bar.set_postfix_str(name)
            results.append(simulate_primitive(model, params, rest, name, terrain, args.dt, pert, gen,
                                              controller=args.controller, authors_cfg=cfg,
                                              slack_rule=not args.no_slack_rule))
            bar.update(1)
    setting = {"controller": args.controller, "attachment": model.desc.attachment,
               "site_offset_m": model.site_offset, "start": args.start,
               "start_faces": args.faces if args.start == "settled" else "authors"}
    if args.controller == "firmware":
        setting["slack_rule"] = not args.no_slack_rule
    left_out = {}
    if args.chainable is not None:
        setting["chainable_share"] = args.chainable
        orbit = set(rest)
        for res in results:
            share = chain_share(res, orbit)
            if share < args.chainable:
                left_out[res.name] = (f"{share:.2f} of its samples end on a face of {sorted(orbit)} without a "
                                      f"fault (needs {args.chainable})")
        results = [r for r in results if r.name not in left_out]
        for name, why in left_out.items():
            print(f"left out {name}: {why}")
        if not results:
            raise InputError(f"--chainable {args.chainable}: no primitive is left")
    lib = build_library(model.desc.platform, results, params, args.dt, terrain, pert, setting)
    if left_out:
        lib.source["left_out"] = left_out
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    save_library(lib, args.out)
    print(f"\n{'primitive':13s} {'dx m':>7s} {'dy m':>7s} {'dth deg':>8s} {'sd dx':>6s} {'sd dth':>6s} "
          f"{'dur s':>6s} {'timeouts':>8s} {'excluded':>8s} {'faulted':>7s}")
    excluded, faulted = lib.source["excluded_samples"], lib.source["faulted_samples"]
    for prim, res in zip(lib.primitives, results, strict=True):
        sd = [math.sqrt(max(prim.cov[i][i], 0.0)) for i in range(3)]
        print(f"{prim.name:13s} {prim.mean[0]:+7.3f} {prim.mean[1]:+7.3f} {math.degrees(prim.mean[2]):+8.1f} "
              f"{sd[0]:6.3f} {math.degrees(sd[2]):6.1f} {prim.duration_s:6.2f} {int(res.timed_out.sum()):8d} "
              f"{excluded[prim.name]:8d} {faulted[prim.name]:7d}")
    print(f"wrote {args.out} ({len(lib.primitives)} primitives, {results[0].delta.shape[0]} samples each; "
          f"{sum(excluded.values())} non-physical samples excluded, bounds {lib.source['plausibility']}; "
          f"{sum(faulted.values())} samples with a faulted motor (MOTOR_STALL) or sensor (SENSOR_RANGE, "
          f"{sum(lib.source['sensor_range_samples'].values())}) excluded)")
    if args.compare:
        _print_comparison(lib, load_published(model.desc.platform, Path(args.compare)))
    return 0


def _print_comparison(lib, published) -> list:
    rows = compare(lib, published)
    print(f"\nagainst the published library (planner frame; {CRITERIA}):\n" + HEADER)
    for r in rows:
        print(r.row())
    print(summary(rows))
    return rows


def run_validate(args) -> int:
    lib = load_library(args.library)
    published = load_published(args.platform or lib.platform, Path(args.published))
    if args.json:
        rows = compare(lib, published)
        print(json.dumps([r.as_dict() for r in rows], indent=1))
    else:
        _print_comparison(lib, published)
    return 0
