"""Speed benchmark of the physics step: steps per second for one robot and for a batch.

Prints one line per (device, dtype, batch): seconds per step, steps/s, robot-steps/s and the real-
time factor at the step size. Robots start settled on flat ground (all contacts live), motors
holding. A benchmark script, not a test: run it on an idle machine.

    .venv/bin/python sim/bench/bench_speed.py [--batches 1,1024] [--steps 200] [--out bench.json]
"""
from __future__ import annotations

import argparse
import json
import time

import torch
from tensegrity_sim.model import RobotModel, SimParams
from tensegrity_sim.physics import step
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.terrain import Flat


def bench(device: str, dtype: torch.dtype, batch: int, steps: int, dt: float, rest64) -> dict:
    model = RobotModel.build(load_robot(), dtype=dtype, device=device)
    params = SimParams.from_robot(model)
    state = rest64.to(dtype).repeat(batch)
    state = type(state)(*(getattr(state, f).to(device) for f in ("pos", "quat", "vel", "omega", "rest")))
    cmd = torch.zeros(batch, 6, dtype=dtype, device=device)
    terrain = Flat()
    with torch.inference_mode():
        for _ in range(10):
            state = step(model, params, state, cmd, terrain, dt)
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        t0 = time.perf_counter()
        for _ in range(steps):
            state = step(model, params, state, cmd, terrain, dt)
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        sec = (time.perf_counter() - t0) / steps
    ok = bool(torch.isfinite(state.pos).all())
    return {"device": device, "dtype": str(dtype).replace("torch.", ""), "batch": batch, "s_per_step": sec,
            "steps_per_s": 1 / sec, "robot_steps_per_s": batch / sec, "realtime_factor": dt / sec,
            "threads": torch.get_num_threads(), "finite": ok}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", default="1,1024", help="comma-separated batch sizes")
    ap.add_argument("--steps", type=int, default=200, help="timed steps per configuration")
    ap.add_argument("--dt", type=float, default=0.01, help="step size (s), for the real-time factor")
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: leave torch's default)")
    ap.add_argument("--devices", default="auto", help="comma-separated devices; auto = cpu (+ cuda if present)")
    ap.add_argument("--out", default="", help="also write the rows as JSON here")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else []) if args.devices == "auto" \
        else args.devices.split(",")
    m64 = RobotModel.build(load_robot())
    rest = next(iter(rest_states(m64, SimParams.from_robot(m64), args.dt).values()))
    rows = []
    print(f"{'device':6s} {'dtype':8s} {'batch':>6s} {'ms/step':>9s} {'steps/s':>9s} {'robot-steps/s':>14s} {'x real time':>11s}")
    for dev in devices:
        for dtype in (torch.float64, torch.float32):
            for b in (int(x) for x in args.batches.split(",")):
                r = bench(dev, dtype, b, args.steps if b < 256 else max(20, args.steps // 5), args.dt, rest)
                rows.append(r)
                print(f"{dev:6s} {r['dtype']:8s} {b:6d} {1e3 * r['s_per_step']:9.3f} {r['steps_per_s']:9.0f} "
                      f"{r['robot_steps_per_s']:14.0f} {r['realtime_factor']:11.1f}", flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"torch": torch.__version__, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
