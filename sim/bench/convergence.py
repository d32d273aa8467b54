"""Convergence in the physics step: each primitive's mean SE(2) change over an ensemble, at dt, dt/2, ...

For every primitive (all 11 unless --only) the robot runs the primitive under --controller from
--samples starts per roll-cycle face (0,2,5; 1,2,4; 0,3,4), at each step size of --dts. The starts are
the libraries' execution noise (`primitives.perturbed_starts`, as `tensegrity-sim primitives` draws
them: a random yaw and every cap jittered by 2 mm; sample 0 of each face unperturbed), drawn once and
used at every step size, so each step size runs the same ensemble. `--params perturbed` also perturbs
the physics parameters per sample as the libraries do (friction, restitution, Baumgarte, stiffness).
The primitive's mean SE(2) change (planner frame; heading averaged on the circle) comes with its
standard error, sd / sqrt(N). Then, per halving of the step, the change of each mean against the
criterion of issue 17 (at most 3 mm of 2-D translation and 1 deg of heading) with the standard error
of that change, paired over the samples (the same starts at both steps):

* ok: the change plus two standard errors is within the criterion;
* NO: the change minus two standard errors is beyond it;
* ?: the standard error is too large to tell (more --samples would).

A gait amplifies rounding (sim/bench/rounding_sensitivity.py), so single unperturbed runs compared at
two steps partly measure that chaos; the ensemble mean and its standard error separate the two.
Rolls share one target-shape count and the turns another, so each group runs as one batch (the fused
step, sim/tensegrity_sim/fused, where it applies).

--start shared (default) settles the rest states once, at the finest step, and starts every step size
from them, so the table measures the integration alone; --start resettled settles them again at each
step size (what `primitives` and `rollout` do), which adds the start's own dependence on the step.

    .venv/bin/python sim/bench/convergence.py --dts 0.005,0.0025,0.00125,0.000625 --samples 16 \\
        [--markdown] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from itertools import pairwise

import numpy as np
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.gaits import gait_targets_mm
from tensegrity_sim import contact, physics
from tensegrity_sim.authors_gait import AuthorsGaitConfig, authors_targets, run_gait_authors
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps
from tensegrity_sim.primitives import (
    Perturbation,
    all_primitive_names,
    perturbed_params,
    perturbed_starts,
    primitive_info,
)
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import ATTACHMENTS, load_robot, with_attachment
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import se2_delta, se2_pose
from tensegrity_sim.terrain import Flat
from tqdm import tqdm

TRANSLATION_CRITERION_M = 0.003
HEADING_CRITERION_DEG = 1.0
#: A verdict needs the change to clear the criterion by this many standard errors either way.
SE_MARGIN = 2.0


def _targets(name: str, face: str, controller: str) -> tuple:
    if controller == "authors":
        cfg = AuthorsGaitConfig()
        tg, rng = authors_targets(name, face, cfg)
        return tg, rng, cfg.min_length_mm.get(primitive_info(name).gait, 100.0)
    return gait_targets_mm(name, face), strut_tolerances_mm(name, face), None


def groups_of(names: list[str], faces: list[str], controller: str) -> list[list[str]]:
    """The primitives cut into groups that share a target-shape count (one batch each)."""
    by_len: dict[int, list[str]] = {}
    for name in names:
        by_len.setdefault(len(_targets(name, faces[0], controller)[0]), []).append(name)
    return list(by_len.values())


def run_group(model: RobotModel, params: SimParams, starts: State, names: list[str], faces: list[str], n: int,
              dt: float, controller: str, progress=None) -> dict[str, np.ndarray]:
    """(faces x n, 3) SE(2) changes per primitive of `names`, all run in one batch from `starts`
    (the same ensemble, faces x n robots, repeated per primitive) at step dt. `params` is shared or has
    one row per robot of the batch."""
    kw = {"dtype": model.dtype, "device": model.device}
    rows = [(name, f) for name in names for f in faces for _ in range(n)]
    per = {(name, f): _targets(name, f, controller) for name in names for f in faces}
    batch = State.cat([starts] * len(names))
    targets = torch.tensor([per[r][0] for r in rows], **kw)
    with torch.no_grad():
        if controller == "authors":
            ranges = torch.tensor([per[r][1] for r in rows], **kw)
            lo = torch.tensor([per[r][2] for r in rows], **kw)
            res = run_gait_authors(model, params, batch, targets, ranges, lo, Flat(), dt, AuthorsGaitConfig(),
                                   progress=progress)
        else:
            tol = torch.tensor([per[r][1] for r in rows], **kw)
            res = run_gait(model, params, batch, targets, tol, Flat(), dt, progress=progress)
        d = se2_delta(se2_pose(end_caps(model, batch)), se2_pose(end_caps(model, res.state))).cpu().numpy()
    m = len(faces) * n
    return {name: d[i * m:(i + 1) * m] for i, name in enumerate(names)}


def circ_mean(th: np.ndarray) -> float:
    return math.atan2(float(np.sin(th).mean()), float(np.cos(th).mean()))


def wrap(th):
    return np.arctan2(np.sin(th), np.cos(th))


def mean_se(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (dx, dy, dtheta) (heading on the circle) and standard errors sd / sqrt(N) (N = 1: zeros)."""
    th = circ_mean(d[:, 2])
    x = np.column_stack((d[:, 0], d[:, 1], th + wrap(d[:, 2] - th)))
    n = len(x)
    se = x.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.zeros(3)
    return np.array([x[:, 0].mean(), x[:, 1].mean(), th]), se


def halving_change(da: np.ndarray, db: np.ndarray) -> dict:
    """The change of the mean from step a to step b, with standard errors paired over the samples."""
    ma, _ = mean_se(da)
    mb, _ = mean_se(db)
    diff = np.column_stack((db[:, 0] - da[:, 0], db[:, 1] - da[:, 1], wrap(db[:, 2] - da[:, 2])))
    n = len(diff)
    se = diff.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.zeros(3)
    trans = math.hypot(mb[0] - ma[0], mb[1] - ma[1])
    head = abs(math.degrees(float(wrap(mb[2] - ma[2]))))
    se_trans, se_head = math.hypot(se[0], se[1]), math.degrees(se[2])
    lo_t, hi_t = trans - SE_MARGIN * se_trans, trans + SE_MARGIN * se_trans
    lo_h, hi_h = head - SE_MARGIN * se_head, head + SE_MARGIN * se_head
    if hi_t <= TRANSLATION_CRITERION_M and hi_h <= HEADING_CRITERION_DEG:
        verdict = "ok"
    elif lo_t > TRANSLATION_CRITERION_M or lo_h > HEADING_CRITERION_DEG:
        verdict = "NO"
    else:
        verdict = "?"
    return {"translation_m": trans, "se_translation_m": se_trans, "heading_deg": head, "se_heading_deg": se_head,
            "verdict": verdict}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    ap.add_argument("--dts", default="0.005,0.0025,0.00125,0.000625",
                    help="comma-separated step sizes (s), any order (default 0.005,0.0025,0.00125,0.000625)")
    ap.add_argument("--only", default="", help="comma-separated primitives (default: all 11)")
    ap.add_argument("--samples", type=int, default=16,
                    help="starts per roll-cycle face (default 16, i.e. 48 per primitive); 1: the unperturbed "
                         "rest state alone on each face (no standard error)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the ensemble's torch.Generator (default 0)")
    ap.add_argument("--params", choices=("nominal", "perturbed"), default="nominal",
                    help="nominal: the robot file's physics parameters for every sample (default); perturbed: "
                         "per sample as the libraries draw them (primitives.Perturbation)")
    ap.add_argument("--controller", choices=("firmware", "authors"), default="firmware",
                    help="gait execution, as `tensegrity-sim primitives --controller` (default firmware)")
    ap.add_argument("--robot", default="open_source_platform", help="robot file name or path")
    ap.add_argument("--attachment", choices=ATTACHMENTS, default=None, help="tendon attachment (default: the file's)")
    ap.add_argument("--start", choices=("shared", "resettled"), default="shared",
                    help="shared: rest states settled once at the finest step; resettled: at each step size")
    ap.add_argument("--baumgarte-per-time", action="store_true",
                    help="an experiment: scale Baumgarte's beta (a fraction of the penetration removed per step) by "
                         "dt / contact.identified_at_dt_s, so the penetration is removed at the same rate in time "
                         "at every step size")
    ap.add_argument("--contact", choices=("per_step", "spring"), default=physics.CONTACT_MODEL,
                    help="the contact's normal law (physics.CONTACT_MODEL, contact_rates.py): per_step applies the "
                         "robot file's restitution and Baumgarte terms as given at every step; spring is the implicit "
                         "spring-damper they give at contact.identified_at_dt_s, the same in time at every step "
                         f"(default: {physics.CONTACT_MODEL})")
    ap.add_argument("--friction-passes", type=int, default=None,
                    help="contact.FRICTION_PASSES: passes turning kinetic friction against the slip the impulses "
                         "leave (default: the module's)")
    ap.add_argument("--friction", choices=("coulomb", "regularised"), default=contact.FRICTION_MODEL,
                    help="contact.FRICTION_MODEL: coulomb, the per-step cone; regularised, the velocity-continuous "
                         "law f_t = -mu f_n v_t / sqrt(v_t^2 + v_eps^2) solved implicitly (friction_regularised.py; "
                         f"torch step only) (default: {contact.FRICTION_MODEL})")
    ap.add_argument("--friction-veps", type=float, default=contact.FRICTION_VEPS_MPS,
                    help=f"v_eps of the regularised law, m/s (default {contact.FRICTION_VEPS_MPS})")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="override a physics parameter of the robot file (SimParams names, e.g. friction=5), "
                         "repeatable: a diagnostic (friction=5 keeps every cap sticking)")
    ap.add_argument("--markdown", action="store_true", help="print the halving table as a markdown table too")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (on stderr)")
    ap.add_argument("--json", default="", help="also write every sample's SE(2) change per step size here")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    physics.CONTACT_MODEL = args.contact
    if args.friction_passes is not None:
        contact.FRICTION_PASSES = args.friction_passes
    if not (math.isfinite(args.friction_veps) and args.friction_veps > 0):
        print(f"--friction-veps must be a velocity > 0 m/s, got {args.friction_veps}", file=sys.stderr)
        return 2
    contact.FRICTION_MODEL = args.friction
    contact.FRICTION_VEPS_MPS = args.friction_veps
    try:
        dts = sorted({float(v) for v in args.dts.split(",") if v.strip()}, reverse=True)
    except ValueError:
        print(f"--dts must be numbers in s, got {args.dts!r}", file=sys.stderr)
        return 2
    if not dts or any(not 0 < d <= 0.05 for d in dts):
        print(f"--dts must be step sizes in (0, 0.05] s, got {args.dts!r}", file=sys.stderr)
        return 2
    if args.samples < 1:
        print(f"--samples must be at least 1, got {args.samples}", file=sys.stderr)
        return 2
    names = [n for n in args.only.split(",") if n] or all_primitive_names()
    unknown = [n for n in names if n not in all_primitive_names()]
    if unknown:
        print(f"--only: unknown primitive(s) {unknown}", file=sys.stderr)
        return 2
    desc = load_robot(args.robot)
    if args.attachment:
        desc = with_attachment(desc, args.attachment)
    model = RobotModel.build(desc)

    overrides = {}
    for item in args.param:
        key, _, value = item.partition("=")
        try:
            overrides[key.strip()] = float(value)
            SimParams.from_robot(model, **overrides)
        except (ValueError, KeyError) as exc:
            print(f"--param {item!r}: {exc}", file=sys.stderr)
            return 2

    def params_at(dt: float) -> SimParams:
        if not args.baumgarte_per_time:
            return SimParams.from_robot(model, **overrides)
        scale = dt / float(desc.contact["identified_at_dt_s"])
        return SimParams.from_robot(model, **{"baumgarte": float(desc.contact["baumgarte"]) * scale, **overrides})

    pert = Perturbation(samples=args.samples)
    n = args.samples
    shared = rest_states(model, params_at(dts[-1]), dts[-1]) if args.start == "shared" else None
    faces = list(shared) if shared is not None else ["0,2,5", "1,2,4", "0,3,4"]
    groups = groups_of(names, faces, args.controller)
    print(f"{desc.platform}, {desc.attachment}, controller {args.controller}, start {args.start}, "
          f"{'Baumgarte per time, ' if args.baumgarte_per_time else ''}contact {args.contact}, "
          f"friction passes {contact.FRICTION_PASSES}, friction law {contact.FRICTION_MODEL}"
          f"{f' (v_eps {contact.FRICTION_VEPS_MPS:g} m/s)' if contact.FRICTION_MODEL != 'coulomb' else ''}, params {args.params} {overrides or ''}, {n} starts per face x {len(faces)} faces = {n * len(faces)} per primitive "
          f"(yaw, cap jitter {1e3 * pert.cap_jitter_m:g} mm), seed {args.seed}, torch {torch.__version__}")
    deltas: dict[float, dict[str, np.ndarray]] = {}
    cpu: dict[float, float] = {}
    bar = None if args.no_progress else tqdm(total=len(dts) * len(groups), unit="batch", file=sys.stderr)
    for dt in dts:
        params = params_at(dt)
        rest = shared if shared is not None else rest_states(model, params, dt)
        gen = torch.Generator().manual_seed(args.seed)  # the same ensemble at every step size
        starts = State.cat([perturbed_starts(model, rest[f], n, pert, gen) for f in faces])
        t0 = time.process_time()
        deltas[dt] = {}
        for group in groups:
            p = params
            if args.params == "perturbed":
                g2 = torch.Generator().manual_seed(args.seed + 1)
                one = perturbed_params(params, n * len(faces), pert, g2)
                p = one.replace(**{f: getattr(one, f).repeat(len(group)) for f in SimParams.names()})
            if bar is not None:
                bar.set_postfix_str(f"dt {1e3 * dt:g} ms, {len(group)} primitives x {n * len(faces)}")
                steps = [0]
                label = f"{len(group)} primitives x {n * len(faces)}"

                def progress(k, steps=steps, dt=dt, label=label):
                    steps[0] += k
                    if steps[0] % 200 == 0:
                        bar.set_postfix_str(f"dt {1e3 * dt:g} ms, {label}, t = {steps[0] * dt:.1f} s")
            else:
                progress = None
            deltas[dt].update(run_group(model, p, starts, group, faces, n, dt, args.controller, progress))
            if bar is not None:
                bar.update(1)
        cpu[dt] = time.process_time() - t0
    if bar is not None:
        bar.close()
    for dt in dts:
        print(f"\ndt {1e3 * dt:g} ms ({cpu[dt]:.0f} s CPU): mean dx, dy m, dtheta deg +- standard error")
        for name in names:
            m, se = mean_se(deltas[dt][name])
            print(f"  {name:13s} {m[0]:+.4f} +- {se[0]:.4f}  {m[1]:+.4f} +- {se[1]:.4f}  "
                  f"{math.degrees(m[2]):+7.2f} +- {math.degrees(se[2]):.2f} deg", flush=True)
    changes = {name: [halving_change(deltas[a][name], deltas[b][name]) for a, b in pairwise(dts)] for name in names}
    print(f"\nchange of each mean when the step is halved, +- its paired standard error (criterion: <= "
          f"{1e3 * TRANSLATION_CRITERION_M:g} mm and <= {HEADING_CRITERION_DEG:g} deg; ok / NO: within / beyond "
          f"by {SE_MARGIN:g} standard errors, ?: cannot tell)")
    print(f"{'primitive':13s} " + " ".join(f"{f'{1e3 * a:g}->{1e3 * b:g} ms':>30s}" for a, b in pairwise(dts)))

    def cell(c: dict) -> str:
        return (f"{1e3 * c['translation_m']:.1f}+-{1e3 * c['se_translation_m']:.1f} mm "
                f"{c['heading_deg']:.2f}+-{c['se_heading_deg']:.2f} deg {c['verdict']}")

    for name in names:
        print(f"{name:13s} " + " ".join(f"{cell(c):>30s}" for c in changes[name]))
    tally = []
    for i, (a, b) in enumerate(pairwise(dts)):
        v = [changes[name][i]["verdict"] for name in names]
        tally.append(f"{1e3 * a:g}->{1e3 * b:g} ms: {v.count('ok')} ok, {v.count('NO')} NO, {v.count('?')} ? "
                     f"of {len(names)}")
    print("verdicts: " + "; ".join(tally))
    if args.markdown:
        print("\n| primitive | " + " | ".join(f"{1e3 * a:g} -> {1e3 * b:g} ms" for a, b in pairwise(dts)) + " |")
        print("| --- |" + " --- |" * (len(dts) - 1))
        for name in names:
            print(f"| {name} | " + " | ".join(
                f"{1e3 * c['translation_m']:.1f} ± {1e3 * c['se_translation_m']:.1f} mm, "
                f"{c['heading_deg']:.2f} ± {c['se_heading_deg']:.2f}°, {c['verdict']}" for c in changes[name]) + " |")
        print("| **verdicts** | " + " | ".join(t.split(": ", 1)[1] for t in tally) + " |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"dts_s": dts, "controller": args.controller, "start": args.start, "contact": args.contact,
                       "params": args.params, "samples_per_face": n, "faces": faces, "seed": args.seed,
                       "torch": torch.__version__, "cpu_s": {str(k): v for k, v in cpu.items()},
                       "deltas": {str(dt): {k: v.tolist() for k, v in d.items()} for dt, d in deltas.items()},
                       "changes": changes}, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
