"""`tensegrity-sim sysid`, `import-runs` and `synth-runs`."""
from __future__ import annotations

import json
from pathlib import Path

from tensegrity_base.errors import InputError
from tqdm import tqdm

from tensegrity_sim.cli_common import add_common, setup
from tensegrity_sim.dataset import import_authors, load_runs, save_runs
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.sysid import BOUNDS, drop_runs, identify, scan, throw_runs
from tensegrity_sim.sysid_fit import identify_robust
from tensegrity_sim.sysid_windows import shooting_windows


def register(sub) -> None:
    p = sub.add_parser("sysid", help="identify contact (and tendon) parameters from recorded runs",
                       description="Roll out every recorded run from its measured start under its recorded "
                                   "target shapes, take the mean squared end-cap error at the end of each gait "
                                   "cycle, and fit the chosen parameters with bounded Adam (batched over runs). "
                                   "The default method 'robust' first evaluates a coarse-to-fine grid of parameter "
                                   "sets (all rolled out in one batch) and starts Adam from the best few at once. "
                                   "Writes loss_curve.png and identified.json into --report.")
    add_common(p)
    p.add_argument("dataset", help="recorded runs in our format (see `import-runs`)")
    p.add_argument("--fit", default="friction,restitution,baumgarte",
                   help=f"comma-separated parameters to fit, from: {', '.join(BOUNDS)}")
    p.add_argument("--method", choices=("robust", "adam"), default="robust",
                   help="robust: grid (coarse to fine) to initialise, then multi-start Adam on all --fit "
                        "parameters and all runs jointly; adam: Adam from the robot file's values only")
    p.add_argument("--grid-points", type=int, default=7,
                   help="robust: grid values per parameter and level (fewer when more than 3 parameters)")
    p.add_argument("--zooms", type=int, default=4,
                   help="robust: finer grids (a third of the spacing each) around the best --starts points")
    p.add_argument("--starts", type=int, default=4,
                   help="robust: grid centres kept per zoom and Adam runs from the best distinct grid points "
                        "(plus one from the robot file's values)")
    p.add_argument("--iters", type=int, default=None, help="Adam iterations (default 15 robust, 30 adam)")
    p.add_argument("--lr", type=float, default=None,
                   help="Adam learning rate in box-normalised units (default 0.005 robust, 0.05 adam); "
                        "robust decays it to a twentieth (cosine)")
    p.add_argument("--holdout", default="", help="comma-separated run names kept out of the fit for validation "
                                                 "(default: the last run when there are at least two)")
    p.add_argument("--checkpoints", choices=("cycle", "frames"), default="cycle",
                   help="loss at gait-cycle ends (the paper's) or at every frame")
    p.add_argument("--start-velocity", choices=("diff", "zero"), default="diff",
                   help="start velocity from the first two frames, or zero (runs that start at rest)")
    p.add_argument("--scan", default="", help="after Adam, scan this parameter over its bounds (e.g. friction, "
                                              "whose loss is too rough for gradients) with the fitted values held")
    p.add_argument("--scan-runs", default="throw", help="with --scan: runs whose name starts with this prefix are "
                                                       "scanned and the other fit runs go to Adam (default: throw)")
    p.add_argument("--window-s", type=float, default=0.0,
                   help="multiple shooting: cut every run into windows of this many seconds, each restarted "
                        "from the recorded frame at its start, so each rollout is short enough for its loss to "
                        "be smooth (default 0: whole runs; over 3 s the loss is too rough for gradients, but each "
                        "restart from a recorded frame adds its own error: docs/sim_validation.md, \"Multiple "
                        "shooting\")")
    p.add_argument("--report", required=True, help="folder for loss_curve.png and identified.json")
    p.set_defaults(func=run_sysid)

    i = sub.add_parser("import-runs", help="convert the authors' processed runs to our dataset format",
                       description="Read the authors' processed runs (frames with time, rod_01_end_pt1 .. "
                                   "rod_45_end_pt2 in decimetres, target_gaits, controls) into one dataset file.")
    i.add_argument("files", nargs="+", help="the authors' per-run JSON files")
    i.add_argument("--out", required=True, help="dataset JSON to write")
    i.add_argument("--robot", default="open_source_platform", help="robot file name recorded with each run")
    i.add_argument("--ranges", default="100,100", help="RANGE_mm A,B used to turn target_gaits into mm")
    i.set_defaults(func=run_import)

    s = sub.add_parser("synth-runs", help="write synthetic drop-test runs made with given (hidden) parameters",
                       description="Drop the settled robot from the given heights with the motors holding "
                                   "its rest shape and record every step: a dataset to try `sysid` on.")
    add_common(s)
    s.add_argument("--out", required=True, help="dataset JSON to write")
    s.add_argument("--heights", default="0.02,0.03,0.04,0.05", help="drop heights in m, comma-separated")
    s.add_argument("--seconds", type=float, default=0.4, help="recorded time per run (s)")
    s.add_argument("--throws", default="", help="also throw the robot sideways, 'VX,VY;VX,VY;...' in m/s, from "
                                                "--throw-height: sliding runs that carry friction. Then every run "
                                                "is written for --start-velocity diff")
    s.add_argument("--throw-height", type=float, default=0.01, help="release height of the throws (m)")
    s.set_defaults(func=run_synth)


def run_sysid(args) -> int:
    model, params, terrain = setup(args)
    runs = load_runs(args.dataset)
    names = [r.name for r in runs]
    hold = [n for n in args.holdout.split(",") if n] or (names[-1:] if len(runs) > 1 else [])
    missing = [n for n in hold if n not in names]
    if missing:
        raise InputError(f"--holdout: no run named {missing} in {args.dataset}; runs: {names}")
    fit_runs = [r for r in runs if r.name not in hold]
    held = [r for r in runs if r.name in hold]
    if not fit_runs:
        raise InputError("--holdout leaves no run to fit")
    fit = [f for f in args.fit.split(",") if f]
    scan_runs = []
    if args.scan:
        if args.scan not in BOUNDS or args.scan in fit:
            raise InputError(f"--scan: {args.scan!r} must be one of {', '.join(BOUNDS)} and not also in --fit")
        scan_runs = [r for r in fit_runs if r.name.startswith(args.scan_runs)]
        fit_runs = [r for r in fit_runs if not r.name.startswith(args.scan_runs)]
        if not scan_runs or not fit_runs:
            raise InputError(f"--scan-runs {args.scan_runs!r}: need fit runs both with and without that name "
                             f"prefix; runs: {names}")
    if args.window_s:
        fit_runs = shooting_windows(fit_runs, args.window_s)
        held = shooting_windows(held, args.window_s) if held else held
        scan_runs = shooting_windows(scan_runs, args.window_s) if scan_runs else scan_runs
        print(f"multiple shooting: {len(fit_runs)} fit window(s) of about {args.window_s} s")
    if args.method == "robust" and args.scan:
        raise InputError("--scan goes with --method adam (robust already searches every --fit parameter)")
    if args.iters is None:
        args.iters = 15 if args.method == "robust" else 30
    for opt in ("grid_points", "starts", "iters"):
        if getattr(args, opt) < 1 or (opt == "grid_points" and args.grid_points < 2):
            raise InputError(f"--{opt.replace('_', '-')} must be at least {2 if opt == 'grid_points' else 1}, "
                             f"got {getattr(args, opt)}")
    if args.zooms < 0:
        raise InputError(f"--zooms must be 0 or more, got {args.zooms}")
    if args.method == "robust":
        bar = tqdm(total=args.zooms + 1 + args.iters + 1, unit="stage")

        def note(msg: str) -> None:
            bar.set_postfix_str(msg)
            bar.update(1)

        res = identify_robust(model, params, fit_runs, fit, terrain, args.dt, args.grid_points, args.zooms,
                              args.starts, args.iters, args.lr or 0.005, held, args.start_velocity,
                              args.checkpoints, note)
    else:
        bar = tqdm(total=args.iters, unit="iter")

        def tick(loss: float) -> None:
            bar.set_postfix_str(f"loss {loss:.3e} m^2")
            bar.update(1)

        res = identify(model, params, fit_runs, fit, terrain, args.dt, args.iters, args.lr or 0.05, held, tick,
                       args.start_velocity, args.checkpoints)
    bar.close()
    out = Path(args.report)
    out.mkdir(parents=True, exist_ok=True)
    _plot(res, out / "loss_curve.png")
    scanned = None
    if args.scan:
        held_params = params.replace(**{k: model.tensor(v) for k, v in res.final.items()})
        best, values, losses = scan(model, held_params, scan_runs, args.scan, terrain, args.dt,
                                    start_velocity=args.start_velocity, checkpoints=args.checkpoints)
        scanned = {"parameter": args.scan, "runs": [r.name for r in scan_runs], "identified": best,
                   "values": values.tolist(), "loss_m2": losses.tolist()}
        _plot_scan(args.scan, values, losses, out / "scan.png")
        print(f"scan of {args.scan} on {len(scan_runs)} run(s): {best:.4f} (loss {losses.min():.3e} m^2), "
              f"wrote {out / 'scan.png'}")
    report = {"version": 1, "kind": "tensegrity-sysid-report", "robot": model.desc.platform,
              "attachment": model.desc.attachment, "dt_s": args.dt,
              "dataset": str(args.dataset), "fit_runs": [r.name for r in fit_runs], "holdout_runs": hold,
              "checkpoints": args.checkpoints, "window_s": args.window_s, "method": args.method, "initial": res.initial, "identified": res.final,
              "bounds": {n: BOUNDS[n] for n in fit}, "loss_initial_m2": res.losses[0], "loss_best_m2": res.best_loss,
              "loss_curve_m2": res.losses, "loss_curve_stages": res.stages, "holdout_loss_initial_m2": res.holdout_loss_initial,
              "holdout_loss_identified_m2": res.holdout_loss_final, "scan": scanned}
    (out / "identified.json").write_text(json.dumps(report, indent=1))
    print(f"{'parameter':18s} {'initial':>10s} {'identified':>10s}")
    for n in fit:
        print(f"{n:18s} {res.initial[n]:10.4f} {res.final[n]:10.4f}")
    print(f"loss {res.losses[0]:.3e} -> {res.best_loss:.3e} m^2 (fit runs)")
    if held:
        print(f"held-out loss {res.holdout_loss_initial:.3e} -> {res.holdout_loss_final:.3e} m^2 ({', '.join(hold)})")
    print(f"wrote {out / 'identified.json'} and {out / 'loss_curve.png'}")
    return 0


def _plot(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.semilogy(res.losses, marker=".")
    if res.stages:  # robust method: robot file, grid levels, then Adam iterations
        first_adam = res.stages.index("adam") if "adam" in res.stages else len(res.stages)
        a.axvline(first_adam - 0.5, color="grey", lw=0.8)
        a.text(0.02, 0.02, "robot file, grid levels | Adam", transform=a.transAxes, fontsize=8)
        a.axhline(res.best_loss, color="grey", lw=0.8, ls=":")
    a.set_xlabel("iteration")
    a.set_ylabel("loss (mean squared cap error, m$^2$)")
    a.set_title("sysid loss")
    for n in res.names:
        b.plot([h[n] for h in res.history], label=n)
    b.set_xlabel("iteration")
    b.set_title("parameters")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_scan(name: str, values, losses, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(values, losses, marker=".")
    ax.set_xlabel(name)
    ax.set_ylabel("loss (mean squared cap error, m$^2$)")
    ax.set_title(f"sysid scan of {name}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_import(args) -> int:
    try:
        ranges = tuple(int(v) for v in args.ranges.split(","))
        assert len(ranges) == 2
    except (ValueError, AssertionError):
        raise InputError(f"--ranges must be two integers A,B, got {args.ranges!r}") from None
    load_robot(args.robot)  # the robot named in every run must be a robot file that reads (exit 2 if not)
    runs = [import_authors(f, args.robot, ranges) for f in args.files]
    save_runs(runs, args.out)
    print(f"wrote {args.out}: {len(runs)} run(s), {sum(len(r.times) for r in runs)} frames")
    return 0


def run_synth(args) -> int:
    model, params, terrain = setup(args)
    try:
        heights = [float(h) for h in args.heights.split(",")]
    except ValueError:
        raise InputError(f"--heights must be numbers in m, got {args.heights!r}") from None
    throws = []
    for part in (t for t in args.throws.split(";") if t.strip()):
        try:
            vx, vy = (float(v) for v in part.split(","))
        except ValueError:
            raise InputError(f"--throws: each throw is VX,VY in m/s, got {part!r} in {args.throws!r}") from None
        throws.append((vx, vy))
    rests = list(rest_states(model, params, args.dt, terrain).values())
    if throws:
        runs = throw_runs(model, params, rests, heights + [args.throw_height] * len(throws),
                          [(0.0, 0.0)] * len(heights) + throws, terrain, args.dt, args.seconds)
        hint = "; replay them with --start-velocity diff"
    else:
        runs = drop_runs(model, params, rests, heights, terrain, args.dt, args.seconds)
        hint = ""
    save_runs(runs, args.out)
    print(f"wrote {args.out}: {len(heights)} drop and {len(throws)} throw run(s) made with {params.as_dict()}{hint}")
    return 0
