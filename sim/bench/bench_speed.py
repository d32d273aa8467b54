"""Speed benchmark of the physics step: steps per second for one robot and for a batch of 1,024.

Prints one line per (device, dtype, batch): ms per step, steps/s, robot-steps/s and the real-time
factor at the step size, for float64 and float32 on the CPU (and CUDA when present). A benchmark
script, not a test: run it on an idle machine, and compare numbers taken in one run.

Scenarios: `rest` (default; the issue's case) starts every robot settled on flat ground with its
motors holding (3 live contacts each); `gait` perturbs each robot's velocities and drives random
motor commands (seeded), so contact sets differ across the batch and more active-set passes run.

`--baseline FILE` also times the `step` of another physics.py (e.g. the one before a change:
`git show HEAD:sim/tensegrity_sim/physics.py > /tmp/physics_before.py`), interleaved with ours so
both see the same machine load; the minimum over `--repeats` rounds is kept. `--profile` prints
torch.profiler's table of where the time goes for each batch configuration. `--keep-freed-memory`
tells glibc's malloc to keep freed blocks (mallopt: no trimming, mmap only above 32 MB), so the
step's megabyte-sized temporaries do not page-fault afresh every step (0-15 % at B = 1,024 float64;
the same as exporting MALLOC_TRIM_THRESHOLD_=4294967296 MALLOC_MMAP_THRESHOLD_=33554432).
`--clock cpu` times by this process's CPU time instead of the wall clock (on a machine shared with other
jobs the wall clock also counts the time slices they take).

    .venv/bin/python sim/bench/bench_speed.py --threads 1 [--scenario gait] [--out results.json]
"""
from __future__ import annotations

import argparse
import ctypes
import importlib.util
import json
import time

import torch
from tensegrity_sim import physics
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import ATTACHMENTS, load_robot, with_attachment
from tensegrity_sim.terrain import Flat


def _load(path: str):
    spec = importlib.util.spec_from_file_location("baseline_physics", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def keep_freed_memory() -> bool:
    """glibc only: keep freed heap memory for reuse (see the module doc); False where unavailable."""
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(libc.mallopt(m_trim_threshold, 2 ** 32 - 1) and libc.mallopt(m_mmap_threshold, 32 * 2 ** 20))


def _start(rest64: State, dtype: torch.dtype, device: str, batch: int, scenario: str):
    state = rest64.to(dtype).repeat(batch)
    state = State(*(getattr(state, f).to(device) for f in ("pos", "quat", "vel", "omega", "rest")))
    cmd = torch.zeros(batch, 6, dtype=dtype, device=device)
    if scenario == "gait":
        gen = torch.Generator().manual_seed(0)
        kick = [0.05 * torch.randn(batch, 3, 3, generator=gen, dtype=torch.float64) for _ in range(2)]
        state = State(state.pos, state.quat, state.vel + kick[0].to(dtype=dtype, device=device),
                      state.omega + 10 * kick[1].to(dtype=dtype, device=device), state.rest)
        cmd = (0.7 * (2 * torch.rand(batch, 6, generator=gen, dtype=torch.float64) - 1)).to(dtype=dtype, device=device)
    return state, cmd


def time_steps(step_fn, model, params, state, cmd, steps: int, sync, clock=time.perf_counter) -> float:
    """Seconds per step over `steps` steps after 5 warm-up steps (from the same start each time), by `clock`."""
    terrain = Flat()
    with torch.inference_mode():
        s = state
        for _ in range(5):
            s = step_fn(model, params, s, cmd, terrain, 0.01)
        sync()
        t0 = clock()
        for _ in range(steps):
            s = step_fn(model, params, s, cmd, terrain, 0.01)
        sync()
        sec = (clock() - t0) / steps
    if not bool(torch.isfinite(s.pos).all()):
        raise RuntimeError("the benchmark state became non-finite")
    return sec


def _profile(model, params, state, cmd, rows: int = 18) -> None:
    from torch.profiler import ProfilerActivity, profile

    with torch.inference_mode(), profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
        s = state
        for _ in range(10):
            s = physics.step(model, params, s, cmd, Flat(), 0.01)
    print(prof.key_averages(group_by_input_shape=True).table(
        sort_by="self_cpu_time_total", row_limit=rows, max_name_column_width=30, max_shapes_column_width=70))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", default="1,1024", help="comma-separated batch sizes")
    ap.add_argument("--steps", type=int, default=200, help="timed steps per configuration (a fifth at B >= 256)")
    ap.add_argument("--dt", type=float, default=0.01, help="step size (s), for the real-time factor")
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: leave torch's default)")
    ap.add_argument("--workers", type=int, default=1,
                    help="threads stepping a large batch's chunks side by side (physics.set_step_workers); "
                         "with 2, also pass --threads 1")
    ap.add_argument("--devices", default="auto", help="comma-separated devices; auto = cpu (+ cuda if present)")
    ap.add_argument("--attachment", choices=ATTACHMENTS, default="centre_line",
                    help="tendon attachment: centre_line (the robot file's default) or the body-fixed sites")
    ap.add_argument("--scenario", choices=("rest", "gait"), default="rest",
                    help="rest: settled robots holding still; gait: perturbed robots under random commands")
    ap.add_argument("--repeats", type=int, default=3, help="timing rounds per configuration; the fastest is kept")
    ap.add_argument("--baseline", default="", help="another physics.py whose step() is timed alongside ours")
    ap.add_argument("--profile", action="store_true", help="print a torch.profiler table per batch configuration")
    ap.add_argument("--keep-freed-memory", action="store_true",
                    help="glibc malloc keeps freed memory (no page faults on the step's temporaries)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall: elapsed time; cpu: this process's CPU time (user + system, page faults included), "
                         "which time slices lost to other jobs on a shared machine do not inflate (CPU only)")
    ap.add_argument("--out", default="", help="also write the rows as JSON here")
    args = ap.parse_args()
    if args.keep_freed_memory and not keep_freed_memory():
        raise SystemExit("--keep-freed-memory: mallopt is not available here (glibc only)")
    if args.threads:
        torch.set_num_threads(args.threads)
    physics.set_step_workers(args.workers)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else []) if args.devices == "auto" \
        else args.devices.split(",")
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    impls = {"ours": physics.step}
    if args.baseline:
        impls["baseline"] = _load(args.baseline).step
    desc = with_attachment(load_robot(), args.attachment)
    m64 = RobotModel.build(desc)
    rest = next(iter(rest_states(m64, SimParams.from_robot(m64), args.dt).values()))
    rows = []
    print(f"scenario {args.scenario}, torch {torch.__version__}, {torch.get_num_threads()} thread(s), "
          f"{args.workers} step worker(s), "
          f"malloc {'keeps freed memory' if args.keep_freed_memory else 'default'}, {args.clock} clock")
    print(f"{'impl':8s} {'device':6s} {'dtype':8s} {'batch':>6s} {'ms/step':>9s} {'steps/s':>9s} "
          f"{'robot-steps/s':>14s} {'x real time':>11s}")
    for dev in devices:
        sync = torch.cuda.synchronize if dev.startswith("cuda") else (lambda: None)
        for dtype in (torch.float64, torch.float32):
            model = RobotModel.build(desc, dtype=dtype, device=dev)
            params = SimParams.from_robot(model)
            for b in (int(x) for x in args.batches.split(",")):
                state, cmd = _start(rest, dtype, dev, b, args.scenario)
                steps = args.steps if b < 256 else max(20, args.steps // 5)
                best = {name: float("inf") for name in impls}
                for _ in range(max(1, args.repeats)):  # interleaved: every implementation sees the same load
                    for name, fn in impls.items():
                        best[name] = min(best[name], time_steps(fn, model, params, state, cmd, steps, sync, clock))
                for name, sec in best.items():
                    r = {"impl": name, "device": dev, "dtype": str(dtype).replace("torch.", ""), "batch": b,
                         "scenario": args.scenario, "s_per_step": sec, "steps_per_s": 1 / sec,
                         "robot_steps_per_s": b / sec, "realtime_factor": args.dt / sec,
                         "threads": torch.get_num_threads(), "workers": args.workers,
                         "keep_freed_memory": args.keep_freed_memory,
                         "clock": args.clock}
                    rows.append(r)
                    print(f"{name:8s} {dev:6s} {r['dtype']:8s} {b:6d} {1e3 * sec:9.3f} {1 / sec:9.0f} "
                          f"{b / sec:14.0f} {args.dt / sec:11.1f}", flush=True)
                if args.profile:
                    _profile(model, params, state, cmd)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"torch": torch.__version__, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
