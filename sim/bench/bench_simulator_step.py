"""Speed of the SIL stepping API: `Simulator.step` for one robot while it runs a real gait.

A step's cost depends on the contact state (sliding contacts need more active-set passes), so this
times the calls of whole primitives driven the way the SIL twin drives them: the tendon PID (numpy
here, as on the firmware) turns target shapes into motor commands, one `Simulator.step` per 10 ms.
Prints per-call milliseconds (median, mean, 95th percentile) and the real-time factor at dt, over
all rounds and for the best round.

    .venv/bin/python sim/bench/bench_simulator_step.py [--primitives roll_100_100,cw] [--threads 1] [--rounds 3] [--clock cpu]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.gaits import gait_targets_mm
from tensegrity_sim.robot import load_robot
from tensegrity_sim.simulator import Simulator


def run(sim: Simulator, name: str, kp_per_mm: float, max_pwm: float, flips: np.ndarray,
        clock=time.perf_counter) -> list[float]:
    """Drive primitive `name` from rest with a proportional tendon controller; seconds per step call."""
    out = sim.reset(face="0,2,5")
    shapes = np.asarray(gait_targets_mm(name, "0,2,5"))
    tol = np.asarray(strut_tolerances_mm(name))
    times, k, held = [], 0, 0
    while k < len(shapes) and held < 800:
        err = shapes[k] - 1000.0 * out.tendon_lengths_m[:6]
        if np.all(np.abs(err) <= tol):
            k, held = k + 1, 0
            continue
        cmd = np.clip(kp_per_mm * err, -max_pwm, max_pwm) * flips
        t0 = clock()
        out = sim.step(cmd)
        times.append(clock() - t0)
        held += 1
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--primitives", default="roll_100_100,roll_140_140,cw", help="comma-separated primitives to run")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    ap.add_argument("--dt", type=float, default=0.01, help="step (s)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="times every primitive is run after one warm-up run (default 3); the best round is "
                         "reported beside the whole, since other jobs on a shared machine only ever slow a round down")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time by the wall clock (default) or by this process's CPU time, which leaves out the "
                         "time slices other jobs on a shared machine take (not their effect on the caches)")
    args = ap.parse_args()
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    torch.set_num_threads(args.threads)
    desc = load_robot("open_source_platform")
    sim = Simulator(desc, dt=args.dt, substeps=1)  # one physics step of --dt per call
    sim.reset()
    flips = np.asarray(desc.dir_flip, dtype=float)
    pid = desc.pid
    names = args.primitives.split(",")
    for name in names:  # warm-up: rest states, caches, lazily made constants
        run(sim, name, pid["kp_per_mm"], pid["max_pwm"], flips, clock)
    times: list[float] = []
    round_means = []
    for r in range(args.rounds):
        this: list[float] = []
        for name in names:
            t = run(sim, name, pid["kp_per_mm"], pid["max_pwm"], flips, clock)
            this += t
            print(f"round {r + 1} {name:13s} {len(t):5d} steps  median {1e3 * np.median(t):.3f} ms", flush=True)
        times += this
        round_means.append(1e3 * float(np.mean(this)))
    ms = 1e3 * np.asarray(times)
    best = min(round_means)
    print(f"all           {ms.size:5d} steps  median {np.median(ms):.3f} ms  mean {ms.mean():.3f} ms  "
          f"p95 {np.percentile(ms, 95):.3f} ms  real-time factor (mean) {1e3 * args.dt / ms.mean():.1f}")
    print(f"best round    mean {best:.3f} ms  real-time factor {1e3 * args.dt / best:.1f}  "
          f"(round means {', '.join(f'{m:.3f}' for m in round_means)} ms)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
