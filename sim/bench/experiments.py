"""The paper's experiments on the physics twin, into docs/experiments/ (tables.md, results.json, success.png).

    .venv/bin/python sim/bench/experiments.py --experiments loop,platforms,disturbances \
        --courses 30 --seeds 0 [--workers 1 | --ray ADDRESS] [--out docs/experiments] [--runs DIR] [-- TWIN OPTIONS]

Each trial (one course, one seed, one row: a loop mode, a platform's robot file or a disturbance) is
one `tensegrity-sim twin` run (sim/tensegrity_sim/experiments/grid.py lists them). They run on a
local process pool of --workers (default 1: a twin run keeps two cores busy), or, with --ray ADDRESS,
as one Ray task each on that cluster ("auto" for the one this machine belongs to, "local" to start
one here); the table is made the same way from the results either way. The full grid (3 loop x
platform x disturbance experiments, 10 rows, 30 courses) is 300 twin runs, about 16-60 s each.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    from tensegrity_sim.experiments import grid, runner, tables

    argv = sys.argv[1:] if argv is None else argv
    extra = tuple(argv[argv.index("--") + 1:]) if "--" in argv else ()
    argv = argv[:argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiments", default="loop",
                    help=f"comma-separated, of {', '.join(grid.EXPERIMENTS)} (default loop)")
    ap.add_argument("--courses", type=int, default=30,
                    help=f"how many courses of {grid.COURSE_SET} (paper_as_drawn.json) each row runs (default 30)")
    ap.add_argument("--seeds", default="0", help="seeds per course, e.g. 0 or 0-2 or 1,5 (default 0)")
    ap.add_argument("--workers", type=int, default=1, help="local trials at once (default 1)")
    ap.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run each trial as a Ray task on the cluster at ADDRESS (auto, ray://HOST:10001, or local)")
    ap.add_argument("--cpus-per-trial", type=float, default=2.0, help="CPUs a Ray task reserves (default 2)")
    ap.add_argument("--out", default=str(REPO / "docs" / "experiments"), help="folder for the tables and plot")
    ap.add_argument("--runs", default=str(REPO / "runs" / "experiments"), help="folder for the trials' run folders")
    args = ap.parse_args(argv)
    try:
        seeds: list[int] = []
        for part in args.seeds.split(","):
            a, _, b = part.partition("-")
            seeds += list(range(int(a), int(b) + 1)) if b else [int(a)]
        trials = grid.trials([e for e in args.experiments.split(",") if e], args.courses, seeds, extra)
    except ValueError as e:
        print(f"experiments: {e}", file=sys.stderr)
        return 2
    if args.workers < 1 or args.courses < 1:
        print("experiments: --workers and --courses must be at least 1", file=sys.stderr)
        return 2
    print(f"{len(trials)} trials ({args.experiments}; {args.courses} courses x seeds {seeds}) "
          f"{'on Ray at ' + args.ray if args.ray else f'on {args.workers} local worker(s)'}")
    t0 = time.monotonic()

    done: list[dict] = []
    where = f"ray {args.ray}" if args.ray else f"local, {args.workers} worker(s)"

    def progress(r: dict) -> None:
        print(f"  {r['experiment']:12} {r['row']:20} {r['course']:18} seed {r['seed']}: "
              f"{'success' if r['success'] else 'failure'}: {r['reason']} ({r['primitives']} primitives, "
              f"rtf {r['real_time_factor']}, {r['wall_s']} s)", flush=True)
        # the tables so far, after every trial: a run stopped early keeps what finished (in list order)
        done.append(r)
        tables.write(done, Path(args.out), {
            "command": "sim/bench/experiments.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "where": where, "finished": f"{len(done)} of {len(trials)} trials",
            "wall_s": round(time.monotonic() - t0, 1)})

    if args.ray:
        results = runner.run_ray(trials, args.runs, args.ray, args.cpus_per_trial, progress)
    else:
        results = runner.run_local(trials, args.runs, args.workers, progress)
    doc = tables.write(results, Path(args.out), {
        "command": "sim/bench/experiments.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "where": where, "finished": f"{len(results)} of {len(trials)} trials",
        "wall_s": round(time.monotonic() - t0, 1)})
    print(tables.markdown(doc["success"], doc["primitive_errors"]))
    print(f"wrote {args.out}/tables.md, results.json, success.png ({doc['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
