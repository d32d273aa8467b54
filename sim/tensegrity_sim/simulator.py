"""Stepping API for the SIL twin: motor commands in, end caps and tendon lengths out.

    sim = Simulator("open_source_platform")      # 10 ms per step call, as 4 physics steps of 2.5 ms
    out = sim.reset(face="0,2,5", pose=(1.0, 0.5, 0.0))
    out = sim.step([0.3, 0, 0, 0, 0, -0.3])      # signed PWM fraction per actuated tendon motor
    out.endcaps_m   # (6, 3) world frame, m
    out.tendon_lengths_m  # (9,)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import canonical_face, tables

from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps, step, tendon_lengths
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import RobotDescription, load_robot
from tensegrity_sim.states import move_se2, se2_pose, state_from_caps
from tensegrity_sim.terrain import Flat, Terrain
from tensegrity_sim.timestep import PHYSICS_DT_S, substeps_for


@dataclass(frozen=True)
class SimOutput:
    """What the plant shows after a step: time (s), end caps (6,3) m, tendon lengths (9,) m, ground face."""

    time_s: float
    endcaps_m: np.ndarray
    tendon_lengths_m: np.ndarray
    ground_face: str
    pose: np.ndarray  # (x, y, heading) planner frame


class Simulator:
    """One robot (B = 1) stepped dt seconds per call as `substeps` physics steps.

    By default (substeps None) each call runs as many physics steps as keep them at most
    timestep.PHYSICS_DT_S, the step the libraries are made at (10 ms: four of 2.5 ms), so the twin and
    the planner's libraries simulate the same physics."""

    def __init__(self, robot: str | RobotDescription = "open_source_platform", params: SimParams | dict | None = None,
                 dt: float = 0.01, terrain: Terrain | None = None, dtype: torch.dtype = torch.float64,
                 substeps: int | None = None, rest_faces: str = "cycle") -> None:
        desc = load_robot(robot) if isinstance(robot, str) else robot
        self.model = RobotModel.build(desc, dtype=dtype)
        if params is None:
            params = SimParams.from_robot(self.model)
        elif isinstance(params, dict):
            params = SimParams.from_robot(self.model, **params)
        self.params = params
        self.dt = float(dt)
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise InputError(f"Simulator: dt must be a positive number of seconds, got {dt!r}")
        self.substeps = substeps_for(self.dt, PHYSICS_DT_S) if substeps is None else int(substeps)
        if self.substeps < 1:
            raise InputError(f"Simulator: substeps must be at least 1, got {substeps!r}")
        self.terrain = terrain or Flat()
        self._rest: dict[str, State] | None = None
        self._rest_face_set = rest_faces  # rest.FACE_SETS: which faces reset() can start on
        self.state: State | None = None
        self.time_s = 0.0
        self._half_length = float(self.model.half_length)
        # The motor commands go in through one numpy buffer that a torch tensor shares (torch.tensor on
        # a fresh list cost about 24 us per step here).
        self._cmd = torch.zeros(1, 6, dtype=dtype)
        self._cmd_buffer = self._cmd.numpy()
        self._pairs = [tuple(p) for p in self.model.desc.tendon_pairs]

    @property
    def physics_dt_s(self) -> float:
        """The physics step (s): each `step` call of dt seconds runs `substeps` of them."""
        return self.dt / self.substeps

    def rest_faces(self) -> dict[str, State]:
        if self._rest is None:  # settled at the physics step (dt / substeps), the step they are run at
            self._rest = rest_states(self.model, self.params, self.physics_dt_s, faces=self._rest_face_set)
        return self._rest

    def reset(self, face: str | None = None, pose: tuple[float, float, float] | None = None,
              endcaps_m=None) -> SimOutput:
        """Start at rest on `face` (default: the start face), moved to planner `pose` if given,
        or exactly at end caps `endcaps_m` (6,3) m (then face and pose are ignored)."""
        self.time_s = 0.0
        if endcaps_m is not None:
            caps = torch.as_tensor(np.asarray(endcaps_m, dtype=float), dtype=self.model.dtype).view(1, 6, 3)
            self.state = state_from_caps(self.model, caps)
            return self._output()
        rest = self.rest_faces()
        if face is None:
            state = next(iter(rest.values()))
        else:
            key = canonical_face(face)
            # that face's own rest state, else one the gait tables map alike (1,2,5 as 1,2,4)
            matches = [rest[key]] if key in rest else [
                s for f, s in rest.items() if tables.FACE_MAPPING.get(f) == tables.FACE_MAPPING[key]]
            if not matches:
                raise InputError(f"reset: no rest state for ground face {face!r}; have {', '.join(rest)}")
            state = matches[0]
        if pose is not None:
            x, y, heading = (float(v) for v in pose)
            now = se2_pose(end_caps(self.model, state))[0]
            t = lambda v: torch.tensor([v], dtype=self.model.dtype)  # noqa: E731
            dyaw = math.atan2(math.sin(heading - float(now[2])), math.cos(heading - float(now[2])))
            state = move_se2(state, t(0.0), t(0.0), t(dyaw), about=now[:2].view(1, 2))
            state = move_se2(state, t(x - float(now[0])), t(y - float(now[1])), t(0.0))
        self.state = state
        return self._output()

    def step(self, motor_commands) -> SimOutput:
        """Advance dt seconds with motor commands (6,) in [-1, 1] (signed PWM fraction, as driven)."""
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        # Checked in plain Python, like the read-out: numpy calls are slow on the caches a step leaves.
        seq = motor_commands.ravel().tolist() if isinstance(motor_commands, np.ndarray) else motor_commands
        try:
            values = [float(v) for v in seq]
        except (TypeError, ValueError):
            values = []
        if len(values) != 6 or not all(map(math.isfinite, values)):
            raise InputError(f"step: motor commands must be 6 finite numbers, got {motor_commands!r}")
        self._cmd_buffer[0] = values  # the step reads it and keeps nothing of it
        cmd = self._cmd
        h = self.physics_dt_s
        with torch.inference_mode():
            for _ in range(self.substeps):
                self.state = step(self.model, self.params, self.state, cmd, self.terrain, h)
        self.time_s += self.dt
        return self._output()

    def _output(self) -> SimOutput:
        # Read-out in plain Python floats: physics.end_caps, tendon_lengths and states.se2_pose written
        # out (test_simulator_api checks them against those). Right after a step has filled the caches
        # with torch's code, each numpy call on these 6 x 3 arrays cost 5-40 us, and a numpy read-out
        # took 150-180 us of a 1.3 ms step; this one takes about 40 us.
        h, pairs, site = self._half_length, self._pairs, 2 * self.model.site_offset
        caps = []
        for (px, py, pz), (w, x, y, z) in zip(self.state.pos[0].tolist(), self.state.quat[0].tolist(), strict=True):
            ax, ay, az = h * (2 * (x * z + w * y)), h * (2 * (y * z - w * x)), h * (1 - 2 * (x * x + y * y))
            caps += ((px - ax, py - ay, pz - az), (px + ax, py + ay, pz + az))  # caps 2r, 2r+1 at -h, +h
        if self.model.sites is not None:  # body-fixed sites: site to site, through torch
            with torch.inference_mode():
                lengths = tendon_lengths(self.model, self.state)[0].tolist()
        else:
            lengths = []
            for i, j in pairs:
                (xi, yi, zi), (xj, yj, zj) = caps[i], caps[j]
                dx, dy, dz = xj - xi, yj - yi, zj - zi
                lengths.append(math.sqrt(dx * dx + dy * dy + dz * dz) - site)
        face = ",".join(str(c) for c in sorted(sorted(range(6), key=lambda c: caps[c][2])[:3]))
        xs, ys = [c[0] for c in caps], [c[1] for c in caps]
        ax = (xs[0] + xs[2] + xs[4]) / 3 - (xs[1] + xs[3] + xs[5]) / 3
        ay = (ys[0] + ys[2] + ys[4]) / 3 - (ys[1] + ys[3] + ys[5]) / 3
        heading = math.atan2(ay, ax) + math.pi / 2
        heading = math.atan2(math.sin(heading), math.cos(heading))
        pose = np.array([sum(xs) / 6, sum(ys) / 6, heading])
        return SimOutput(self.time_s, np.array(caps), np.array(lengths), face, pose)
