"""Stepping API for the SIL twin: motor commands in, end caps and tendon lengths out.

    sim = Simulator("open_source_platform")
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
from tensegrity_sim.physics import end_caps, step
from tensegrity_sim.rest import rest_states
from tensegrity_sim.robot import RobotDescription, load_robot
from tensegrity_sim.states import move_se2, se2_pose, state_from_caps
from tensegrity_sim.terrain import Flat, Terrain


@dataclass(frozen=True)
class SimOutput:
    """What the plant shows after a step: time (s), end caps (6,3) m, tendon lengths (9,) m, ground face."""

    time_s: float
    endcaps_m: np.ndarray
    tendon_lengths_m: np.ndarray
    ground_face: str
    pose: np.ndarray  # (x, y, heading) planner frame


class Simulator:
    """One robot (B = 1) stepped at a fixed dt with `substeps` physics steps per call."""

    def __init__(self, robot: str | RobotDescription = "open_source_platform", params: SimParams | dict | None = None,
                 dt: float = 0.01, terrain: Terrain | None = None, dtype: torch.dtype = torch.float64,
                 substeps: int = 1) -> None:
        desc = load_robot(robot) if isinstance(robot, str) else robot
        self.model = RobotModel.build(desc, dtype=dtype)
        if params is None:
            params = SimParams.from_robot(self.model)
        elif isinstance(params, dict):
            params = SimParams.from_robot(self.model, **params)
        self.params = params
        self.dt, self.substeps = float(dt), int(substeps)
        self.terrain = terrain or Flat()
        self._rest: dict[str, State] | None = None
        self.state: State | None = None
        self.time_s = 0.0
        self._cap_rod = self.model.cap_rod.cpu().numpy()
        self._cap_offset = (self.model.cap_sign * self.model.half_length).cpu().numpy().astype(float)
        self._pairs = np.asarray(self.model.desc.tendon_pairs)

    def rest_faces(self) -> dict[str, State]:
        if self._rest is None:
            self._rest = rest_states(self.model, self.params, self.dt)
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
            matches = [s for f, s in rest.items() if tables.FACE_MAPPING.get(f) == tables.FACE_MAPPING[key]]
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
        arr = np.asarray(motor_commands, dtype=float)
        if arr.size != 6 or not np.isfinite(arr).all():
            raise InputError(f"step: motor commands must be 6 finite numbers, got {motor_commands!r}")
        cmd = torch.as_tensor(arr.reshape(1, 6), dtype=self.model.dtype, device=self.model.device)
        h = self.dt / self.substeps
        with torch.inference_mode():
            for _ in range(self.substeps):
                self.state = step(self.model, self.params, self.state, cmd, self.terrain, h)
        self.time_s += self.dt
        return self._output()

    def _output(self) -> SimOutput:
        # Read-out in numpy (physics.end_caps and quat.quat_axis_z, written out): tiny torch ops cost
        # microseconds each, which is a sizeable part of a one-robot step.
        pos = self.state.pos[0].detach().cpu().numpy()
        w, x, y, z = self.state.quat[0].detach().cpu().numpy().T
        axes = np.stack((2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)), axis=-1)
        caps = pos[self._cap_rod] + self._cap_offset[:, None] * axes[self._cap_rod]
        pairs = self._pairs
        lengths = np.linalg.norm(caps[pairs[:, 1]] - caps[pairs[:, 0]], axis=1) - 2 * self.model.site_offset
        face = ",".join(str(c) for c in sorted(np.argsort(caps[:, 2], kind="stable")[:3]))
        axis = caps[0::2, :2].mean(axis=0) - caps[1::2, :2].mean(axis=0)
        heading = math.atan2(axis[1], axis[0]) + math.pi / 2
        heading = math.atan2(math.sin(heading), math.cos(heading))
        pose = np.array([caps[:, 0].mean(), caps[:, 1].mean(), heading])
        return SimOutput(self.time_s, caps, lengths, face, pose)
