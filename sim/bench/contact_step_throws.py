"""Thrown robots on stepped ground: the contact solve's blow-ups, and what the fallback does about them.

Robots settled on their three faces are set down beside the step's edge (centroid at x = y = 0,
lifted `--lift`), thrown horizontally at `--throw-speed` in a random direction and driven by random
motor commands held for the whole run (seeded: `--seed`). Prints, with the fallback off (the solver
as it was, `contact.FALLBACK = False`) and on: the robots whose rods ever exceed `--limit` m/s, the
fastest rod, how many contact solves the fallback re-did on how many robots, and how many robots the
fallback never fired on end bitwise equal (torch.equal on every step's positions) to the run without it.

A batch shares one live-contact count (the most in any robot, contact.py), so a robot the fallback
changes can change the others' pass systems by rounding, and rollouts are chaotic. `--alone` steps
every robot in a batch of its own, where that cannot happen: there every robot the fallback never
fires on must be bitwise equal. `--save FILE` (with --alone) writes the state before the first step
where each robot without the fallback exceeded `--limit` m/s, for tests/python/sim/data/.

    .venv/bin/python sim/bench/contact_step_throws.py                       # 64 robots, step:0.05:0.2
    .venv/bin/python sim/bench/contact_step_throws.py --terrain flat --steps 100
    .venv/bin/python sim/bench/contact_step_throws.py --alone --save /tmp/step_blowups.json
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import torch
from tensegrity_sim import contact
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import step
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import load_robot
from tensegrity_sim.terrain import parse_terrain
from tqdm import tqdm


def thrown_robots(rests: list[State], n: int, seed: int, throw_speed: float = 0.4,
                  lift: float = 0.01, command_scale: float = 1.0) -> tuple[State, torch.Tensor]:
    """n robots (cycling through the settled `rests`) centred at x = y = 0, lifted by `lift` m and
    moving horizontally at `throw_speed` m/s in a random direction, and random motor commands (n,6)
    uniform in [-command_scale, command_scale]; seeded, float64 like the rests."""
    gen = torch.Generator().manual_seed(seed)
    s = State.cat([rests[i % len(rests)] for i in range(n)])
    dtype = s.pos.dtype
    heading = 2 * math.pi * torch.rand(n, generator=gen, dtype=dtype)
    throw = torch.stack((torch.cos(heading), torch.sin(heading), torch.zeros_like(heading)), -1) * throw_speed
    pos = s.pos - s.pos.mean(1, keepdim=True) * torch.tensor([1.0, 1.0, 0.0], dtype=dtype)
    pos = pos + torch.tensor([0.0, 0.0, lift], dtype=dtype)
    cmd = command_scale * (2 * torch.rand(n, 6, generator=gen, dtype=dtype) - 1)
    return State(pos, s.quat, s.vel + throw.unsqueeze(1), s.omega, s.rest), cmd


class FallbackCounter:
    """Counts the fallback's firings (solves and robots) by wrapping `contact.implausible`."""

    def __init__(self) -> None:
        self.solves = self.robot_solves = 0
        self.fired = None
        self._real = contact.implausible

    def __enter__(self) -> FallbackCounter:
        def counting(*args):
            bad = self._real(*args)
            n = int(bad.sum())
            self.solves += n > 0
            self.robot_solves += n
            self.last = bad
            return bad
        contact.implausible = counting
        return self

    def __exit__(self, *exc) -> None:
        contact.implausible = self._real


def rollout(model, params, state, cmd, terrain, dt, steps, fallback: bool, desc: str):
    """Positions (B,T,3,3), max rod speed per robot (B,), pre-step states (list of T states), robots
    the fallback fired on (B,) bool, and the FallbackCounter."""
    contact.FALLBACK = fallback
    fired = torch.zeros(state.batch, dtype=torch.bool)
    pos, pre, top = [], [], torch.zeros(state.batch, dtype=state.pos.dtype)
    try:
        with FallbackCounter() as count, torch.no_grad():
            for _ in tqdm(range(steps), desc=desc, leave=False, file=sys.stderr):
                pre.append(state)
                count.last = None
                state = step(model, params, state, cmd, terrain, dt)
                if count.last is not None and count.last.shape[0] == state.batch:
                    fired |= count.last
                speed = torch.linalg.vector_norm(state.vel, dim=-1).amax(-1)
                top = torch.maximum(top, torch.nan_to_num(speed, nan=math.inf))
                pos.append(state.pos)
    finally:
        contact.FALLBACK = True
    return torch.stack(pos, 1), top, pre, fired, count


def _speed(state: State) -> float:
    """Fastest rod centre of a one-robot state, m/s (inf if not finite)."""
    return float(torch.nan_to_num(torch.linalg.vector_norm(state.vel, dim=-1).max(), nan=math.inf))


def _case(state: State, cmd: torch.Tensor, params: SimParams, dt: float, what: str, terrain: str) -> dict:
    tensors = {k: getattr(state, k)[0].tolist() for k in ("pos", "quat", "vel", "omega", "rest")}
    return {"what": what, "terrain": terrain, "state": tensors, "motor_cmd": cmd[0].tolist(),
            "params": params.as_dict(), "dt_s": dt}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=64, help="number of thrown robots (default 64)")
    ap.add_argument("--steps", type=int, default=300, help="steps per run (default 300)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the throw directions and motor commands")
    ap.add_argument("--terrain", default="step:0.05:0.2", help="terrain spec (default step:0.05:0.2)")
    ap.add_argument("--throw-speed", type=float, default=0.4, help="horizontal throw speed, m/s (default 0.4)")
    ap.add_argument("--command-scale", type=float, default=1.0,
                    help="random motor commands are uniform in +-this PWM fraction (default 1; the strut limits PWM to 0.7)")
    ap.add_argument("--lift", type=float, default=0.01, help="release height above the rest state, m")
    ap.add_argument("--dt", type=float, default=0.01, help="step, s (default 0.01)")
    ap.add_argument("--limit", type=float, default=5.0, help="rod speed counted as a blow-up, m/s (default 5)")
    ap.add_argument("--alone", action="store_true", help="step every robot in a batch of its own (slower)")
    ap.add_argument("--save", help="with --alone: write the pre-step states of the blow-ups to this JSON file")
    args = ap.parse_args()
    if args.save and not args.alone:
        ap.error("--save needs --alone (a saved state must blow up when stepped by itself)")
    torch.set_num_threads(1)
    model = RobotModel.build(load_robot("open_source_platform"), dtype=torch.float64)
    params = SimParams.from_robot(model)
    terrain = parse_terrain(args.terrain)
    rests = list(rest_states(model, params, args.dt).values())
    state, cmd = thrown_robots(rests, args.robots, args.seed, args.throw_speed, args.lift, args.command_scale)
    groups = [slice(i, i + 1) for i in range(args.robots)] if args.alone else [slice(0, args.robots)]
    res = {}
    for fallback in (False, True):
        parts = [rollout(model, params, state.index(g), cmd[g], terrain, args.dt, args.steps, fallback,
                         f"{'with' if fallback else 'without'} fallback") for g in groups]
        res[fallback] = parts
    cases = []
    for name, fallback in (("without fallback", False), ("with fallback", True)):
        top = torch.cat([p[1] for p in res[fallback]])
        fired = torch.cat([p[3] for p in res[fallback]])
        solves = sum(p[4].solves for p in res[fallback])
        robot_solves = sum(p[4].robot_solves for p in res[fallback])
        over = (top > args.limit).nonzero().flatten().tolist()
        print(f"{name}: {len(over)} of {args.robots} robots over {args.limit} m/s {over}; fastest rod "
              f"{float(top.max()):.3g} m/s; fallback re-solved {robot_solves} robot-solves in {solves} steps "
              f"on {int(fired.sum())} robots")
    same = []
    for (p0, _, _, _, _), (p1, _, _, fired, _) in zip(res[False], res[True], strict=True):
        for i in range(p0.shape[0]):
            if not bool(fired[i]):
                same.append(torch.equal(p0[i], p1[i]))
    print(f"robots the fallback never fired on: {len(same)}, bitwise equal to the run without it: {sum(same)}"
          + ("" if args.alone else " (one batch: see the module doc)"))
    if args.save:
        for i, (_, top, pre0, _, _) in enumerate(res[False]):
            if float(top[0]) <= args.limit:
                continue
            # The first step whose rods leave it faster than the limit (stepped again, without the fallback).
            contact.FALLBACK = False
            try:
                with torch.no_grad():
                    k = next(j for j, s in enumerate(pre0) if _speed(step(model, params, s, cmd[i:i + 1], terrain,
                                                                            args.dt)) > args.limit)
            finally:
                contact.FALLBACK = True
            before = float(torch.linalg.vector_norm(pre0[k].vel, dim=-1).max())
            cases.append(_case(pre0[k], cmd[i:i + 1], params, args.dt,
                               f"robot {i} of `sim/bench/contact_step_throws.py --alone --seed {args.seed}` "
                               f"({args.robots} robots), state before step {k} (fastest rod {before:.3f} m/s)",
                               args.terrain))
        Path(args.save).write_text(json.dumps({"version": 1, "cases": cases}, indent=1))
        print(f"wrote {len(cases)} pre-blow-up states to {args.save}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
