"""Settled rest states on each ground face, reached the way the robot reaches them: by rolling.

The robot file's start end caps (the authors' start state) are settled under the rest shape
(every actuated tendon at 100 + RANGE = 200 mm); one and two forward rolls, each followed by the
same settling, give rest states on the other two faces of the roll cycle.
"""
from __future__ import annotations

import torch

from tensegrity_base.gaits import face_from_cap_heights, gait_targets_mm, step_tolerances_mm
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import state_from_caps
from tensegrity_sim.terrain import Flat, Terrain

REST_PRIMITIVE = "roll_100_100"


def face_of(model: RobotModel, state: State) -> list[str]:
    """Ground face ('a,b,c', lowest three caps) of each batch element."""
    caps = end_caps(model, state)[..., 2].detach().cpu().tolist()
    return [face_from_cap_heights(h) for h in caps]


def settle(model: RobotModel, params: SimParams, state: State, terrain: Terrain, dt: float,
           seconds: float = 2.0) -> State:
    """Hold the rest shape (all actuated tendons at 200 mm) for `seconds`."""
    rest = torch.tensor([gait_targets_mm(REST_PRIMITIVE)[-1]], dtype=model.dtype, device=model.device)
    targets = rest.view(1, 1, 6).expand(state.batch, 1, 6)
    tol = torch.tensor(step_tolerances_mm(REST_PRIMITIVE), dtype=model.dtype, device=model.device)
    return run_gait(model, params, state, targets, tol, terrain, dt, settle_s=seconds).state


def start_state(model: RobotModel) -> State:
    """The robot file's start end caps as a state (B = 1), lifted so the lowest cap just touches z = 0."""
    caps = torch.tensor(model.desc.start_endcaps_m, dtype=model.dtype, device=model.device).unsqueeze(0)
    caps = caps.clone()
    caps[..., 2] += model.cap_radius - caps[..., 2].min()
    return state_from_caps(model, caps)


def rest_states(model: RobotModel, params: SimParams, dt: float, terrain: Terrain | None = None) -> dict[str, State]:
    """{face: settled State (B = 1)} for the start face and the two faces one and two rolls on."""
    terrain = terrain or Flat()
    with torch.no_grad():
        state = settle(model, params, start_state(model), terrain, dt)
        out = {face_of(model, state)[0]: state}
        for _ in range(2):
            face = face_of(model, state)[0]
            tg = torch.tensor([gait_targets_mm(REST_PRIMITIVE, _known(face))], dtype=model.dtype, device=model.device)
            tol = torch.tensor(step_tolerances_mm(REST_PRIMITIVE), dtype=model.dtype, device=model.device)
            state = run_gait(model, params, state, tg, tol, terrain, dt, settle_s=1.0).state
            state = settle(model, params, state, terrain, dt, 1.0)
            out.setdefault(face_of(model, state)[0], state)
    return out


def _known(face: str) -> str:
    from tensegrity_base.gaits import canonical_face

    return canonical_face(face)
