"""Primitive-library generation: every Table I primitive from settled rest states on each ground
face, over perturbed starts and parameters, summarised as an SE(2) mean and covariance.

SE(2) changes are measured in the planner frame of the start pose (x forward roll, y left, theta
ccw; `states.se2_pose`), between the settled start and the pose `settle_s` after the last target
shape was reached. Samples from every face are pooled: by the ground-face symmetry each face's
re-mapped gait is the same motion.

Non-physical samples (a robot thrown by a numerical blow-up, see docs/sim_validation.md "Physics") are
detected against `PlausibilityBounds` and left out of the mean and covariance; how many were left
out, per primitive, is recorded in the library's `source.excluded_samples`. Samples in which a motor
faulted (the firmware controller's stall fault: the strut would have aborted the primitive) are left
out too and counted in `source.faulted_samples`, and so are samples in which a strain sensor would read a
length outside the firmware's sensor range (SENSOR_RANGE: the strut aborts the primitive), counted in
`source.sensor_range_samples` as well.
"""
from __future__ import annotations

import datetime as dt_
import math
import platform as platform_
from dataclasses import dataclass

import numpy as np
import torch
from tensegrity_base.dispatch.load import strut_tolerances_mm
from tensegrity_base.gaits import PRIMITIVE_NAMES, execution_targets_mm, primitive_info
from tensegrity_base.planner.library import Primitive, PrimitiveLibrary

from tensegrity_sim import __version__
from tensegrity_sim.authors_gait import AuthorsGaitConfig, authors_targets, run_gait_authors
from tensegrity_sim.model import RobotModel, SimParams, State
from tensegrity_sim.physics import end_caps
from tensegrity_sim.rest import face_of
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.states import move_se2, se2_delta, se2_pose, state_from_caps
from tensegrity_sim.terrain import Terrain


@dataclass(frozen=True)
class Perturbation:
    """Spread of starts and parameters: relative sigma of mu, beta, stiffness; absolute sigma of
    epsilon; cap jitter sigma (m) of the start state; each sample also starts at a random yaw."""

    samples: int = 8
    rel_friction: float = 0.1
    abs_restitution: float = 0.05
    rel_baumgarte: float = 0.1
    rel_stiffness: float = 0.1
    cap_jitter_m: float = 0.002


@dataclass(frozen=True)
class PlausibilityBounds:
    """What a physical sample of one primitive stays within. The published primitives move 0.03-0.26 m
    and lift caps to 0.21-0.23 m (the packaged data/reference/primitive_tables.json); the robot ends each
    primitive holding its last shape for `settle_s`, nearly at rest. A sample beyond any bound is a
    numerical blow-up (the blown-up roll_140_140 sample was thrown 2.4 m at 64 m/s)."""

    max_translation_m: float = 1.0     # |(dx, dy)| of the SE(2) change
    max_cap_height_m: float = 1.0      # highest cap centre during the rollout
    max_end_speed_mps: float = 1.0     # fastest rod centre at the end


#: The strut's default sensor range (firmware/core/config.cpp: sensor_min_mm 60, sensor_max_mm 360; the
#: base station does not change it): a sensed tendon length outside it for 3 samples faults SENSOR_RANGE.
SENSOR_RANGE_MM = (60.0, 360.0)


@dataclass
class PrimitiveSamples:
    name: str
    delta: np.ndarray         # (N, 3) dx, dy, dtheta per sample
    duration_s: np.ndarray    # (N,)
    max_cap_height_m: np.ndarray
    timed_out: np.ndarray
    start_faces: list[str]
    end_faces: list[str]
    end_speed_mps: np.ndarray | None = None   # (N,) fastest rod centre at the end, m/s
    faulted: np.ndarray | None = None         # (N,) bool: a motor faulted (MOTOR_STALL) or a sensor left its
                                              # range (SENSOR_RANGE); None: cannot fault
    sensor_range: np.ndarray | None = None    # (N,) bool: a sensed tendon length left SENSOR_RANGE_MM


def implausible(s: PrimitiveSamples, bounds: PlausibilityBounds = PlausibilityBounds()) -> np.ndarray:
    """(N,) bool: samples outside `bounds` or with non-finite values (excluded from the library)."""
    dist = np.hypot(s.delta[:, 0], s.delta[:, 1])
    bad = ~np.isfinite(s.delta).all(axis=1) | ~(dist <= bounds.max_translation_m)
    bad |= ~(np.asarray(s.max_cap_height_m) <= bounds.max_cap_height_m)
    if s.end_speed_mps is not None:
        bad |= ~(np.asarray(s.end_speed_mps) <= bounds.max_end_speed_mps)
    return bad


def faulted(s: PrimitiveSamples) -> np.ndarray:
    """(N,) bool: samples in which a motor faulted (the strut would have aborted the primitive)."""
    return np.zeros(len(s.delta), dtype=bool) if s.faulted is None else np.asarray(s.faulted, dtype=bool)


def kept(s: PrimitiveSamples, bounds: PlausibilityBounds = PlausibilityBounds()) -> np.ndarray:
    """(N,) bool: the samples a library entry is made of (physical and not faulted)."""
    return ~implausible(s, bounds) & ~faulted(s)


def perturbed_params(params: SimParams, n: int, pert: Perturbation, gen: torch.Generator) -> SimParams:
    """n parameter sets (each field (n,)) around `params`; sample 0 is the nominal set."""
    def noisy(t: torch.Tensor, sigma: float, rel: bool) -> torch.Tensor:
        z = torch.randn(n, generator=gen, dtype=t.dtype).to(t.device)
        z[0] = 0.0
        base = t.expand(n)
        return base * (1 + sigma * z) if rel else base + sigma * z

    return params.replace(
        friction=noisy(params.friction, pert.rel_friction, True).clamp(min=0.05),
        restitution=noisy(params.restitution, pert.abs_restitution, False).clamp(-1, 1),
        baumgarte=noisy(params.baumgarte, pert.rel_baumgarte, True).clamp(0, 1),
        friction_damping=params.friction_damping.expand(n).clone(),
        stiffness_actuated=noisy(params.stiffness_actuated, pert.rel_stiffness, True),
        stiffness_passive=noisy(params.stiffness_passive, pert.rel_stiffness, True),
        damping_actuated=params.damping_actuated.expand(n).clone(),
        damping_passive=params.damping_passive.expand(n).clone(),
    )


def perturbed_starts(model: RobotModel, rest: State, n: int, pert: Perturbation, gen: torch.Generator) -> State:
    """n copies of a rest state (B = 1): random yaw about its centre, caps jittered (sample 0 exact)."""
    s = rest.repeat(n)
    yaw = (torch.rand(n, generator=gen, dtype=model.dtype) * 2 * math.pi).to(model.device)
    yaw[0] = 0.0
    z = torch.zeros(n, dtype=model.dtype, device=model.device)
    s = move_se2(s, z, z, yaw)
    caps = end_caps(model, s)
    jitter = (torch.randn(caps.shape, generator=gen, dtype=model.dtype) * pert.cap_jitter_m).to(model.device)
    jitter[0] = 0.0
    jitter[..., 2] = jitter[..., 2].clamp(min=0.0)  # never push a cap into the floor
    return state_from_caps(model, caps + jitter, rest=s.rest)


def simulate_primitive(model: RobotModel, params: SimParams, rest: dict[str, State], name: str,
                       terrain: Terrain, dt: float, pert: Perturbation, gen: torch.Generator,
                       settle_s: float = 1.0, progress=None, controller: str = "firmware",
                       authors_cfg: AuthorsGaitConfig | None = None, slack_rule: bool = True) -> PrimitiveSamples:
    """Run `name` from every rest face with `pert.samples` perturbed starts and parameters each.

    controller: "firmware" (the strut firmware's STEP_REACHED cycle with its slack rule,
    `rollout.run_gait`; `slack_rule` False: without it, as before the rule) or "authors" (the
    authors' simulator's gait execution, `authors_gait`, with `authors_cfg`).
    """
    faces = list(rest)
    n = pert.samples
    starts = State.cat([perturbed_starts(model, rest[f], n, pert, gen) for f in faces])
    p = perturbed_params(params, n * len(faces), pert, gen)
    kw = {"dtype": model.dtype, "device": model.device}
    with torch.no_grad():
        if controller == "authors":
            cfg = authors_cfg or AuthorsGaitConfig()
            per_face = {f: authors_targets(name, f, cfg) for f in faces}
            targets = torch.tensor([per_face[f][0] for f in faces for _ in range(n)], **kw)
            ranges = torch.tensor([per_face[f][1] for f in faces for _ in range(n)], **kw)
            lo = torch.full((len(faces) * n,), cfg.min_length_mm.get(primitive_info(name).gait, 100.0), **kw)
            res = run_gait_authors(model, p, starts, targets, ranges, lo, terrain, dt, cfg, settle_s=settle_s,
                                   progress=progress)
        elif controller == "firmware":
            targets = torch.tensor([execution_targets_mm(name, f) for f in faces for _ in range(n)], **kw)
            tol = torch.tensor([strut_tolerances_mm(name, f) for f in faces for _ in range(n)], **kw)
            res = run_gait(model, p, starts, targets, tol, terrain, dt, settle_s=settle_s, progress=progress,
                           slack_rule=slack_rule)
        else:
            raise ValueError(f"controller must be 'firmware' or 'authors', got {controller!r}")
        d = se2_delta(se2_pose(end_caps(model, starts)), se2_pose(end_caps(model, res.state)))
        speed = torch.linalg.vector_norm(res.state.vel, dim=-1).amax(-1)
    fault = None if res.faulted is None else res.faulted.cpu().numpy()
    out_of_range = None
    if res.length_range_mm is not None:
        lo, hi = SENSOR_RANGE_MM
        r = res.length_range_mm.cpu().numpy()
        out_of_range = (r[..., 0] < lo).any(-1) | (r[..., 1] > hi).any(-1)
        fault = out_of_range if fault is None else fault | out_of_range
    return PrimitiveSamples(name, d.cpu().numpy(), res.done_time_s.cpu().numpy(),
                            res.max_cap_height_m.cpu().numpy(), res.timed_out.cpu().numpy(),
                            [f for f in faces for _ in range(n)], face_of(model, res.state),
                            speed.cpu().numpy(), fault, out_of_range)


def to_primitive(s: PrimitiveSamples, bounds: PlausibilityBounds = PlausibilityBounds()) -> Primitive:
    """Library entry over the kept samples (`kept`: physical and not faulted): mean (dx, dy, dtheta)
    with dtheta averaged on the circle, covariance, duration; `samples` counts the samples kept."""
    keep = kept(s, bounds)
    if not keep.any():
        n_bad, n_faulted = int(implausible(s, bounds).sum()), int(faulted(s).sum())
        if n_faulted == 0:
            raise ValueError(f"primitive {s.name}: all {len(keep)} samples are non-physical "
                             f"(beyond {bounds}); no library entry can be made")
        raise ValueError(f"primitive {s.name}: none of its {len(keep)} samples can be used: {n_bad} non-physical "
                         f"(beyond {bounds}), {n_faulted} with a faulted motor (MOTOR_STALL); "
                         f"no library entry can be made")
    d = s.delta[keep].copy()
    th = math.atan2(np.sin(d[:, 2]).mean(), np.cos(d[:, 2]).mean())
    d[:, 2] = th + np.arctan2(np.sin(d[:, 2] - th), np.cos(d[:, 2] - th))
    mean = d.mean(axis=0)
    cov = np.cov(d, rowvar=False) if len(d) > 1 else np.zeros((3, 3))
    info = primitive_info(s.name)
    dur = s.duration_s[keep]
    dur = dur[np.isfinite(dur)]
    return Primitive(s.name, info.gait, info.ranges_mm, tuple(float(v) for v in mean),  # type: ignore[arg-type]
                     tuple(tuple(float(v) for v in row) for row in cov),
                     float(dur.mean()) if len(dur) else float("nan"), float(s.max_cap_height_m[keep].max()), len(d))


def software_versions() -> dict[str, str]:
    """The versions a simulated result depends on (the last bits of a chaotic rollout do), for a
    library's `source.versions`: Python, torch, numpy and torch's thread count."""
    return {"python": platform_.python_version(), "torch": torch.__version__, "numpy": np.__version__,
            "torch_threads": str(torch.get_num_threads())}


def build_library(platform: str, samples: list[PrimitiveSamples], params: SimParams, dt: float,
                  terrain: Terrain, pert: Perturbation, setting: dict | None = None,
                  bounds: PlausibilityBounds = PlausibilityBounds()) -> PrimitiveLibrary:
    """The planner's library from simulated samples; `setting` (e.g. controller, site offset) is
    recorded in source.params next to the physics parameters, the plausibility bounds and the number of
    samples excluded per primitive in source.plausibility and source.excluded_samples (non-physical) and
    source.faulted_samples (a motor faulted; a sample can be both)."""
    source = {
        "kind": "simulated", "from": f"tensegrity-sim primitives on {terrain.describe()}",
        "generator": f"tensegrity_sim {__version__}", "generated": dt_.date.today().isoformat(),
        "versions": software_versions(),
        "params": {**params.as_dict(), "dt_s": dt, "samples_per_face": pert.samples,
                   "faces": sorted(set(samples[0].start_faces)), "perturbation": pert.__dict__,
                   **(setting or {})},
        "plausibility": dict(bounds.__dict__),
        "excluded_samples": {s.name: int(implausible(s, bounds).sum()) for s in samples},
        "faulted_samples": {s.name: int(faulted(s).sum()) for s in samples},
        "sensor_range_samples": {s.name: int(0 if s.sensor_range is None else np.sum(s.sensor_range))
                                 for s in samples},
    }
    return PrimitiveLibrary(platform, tuple(to_primitive(s, bounds) for s in samples), source)


def chain_share(s: PrimitiveSamples, orbit: set[str]) -> float:
    """Share of the samples that end standing on a face of `orbit` (the faces the library's rest
    states are on) without a fault: after those, the next primitive starts where the library has a
    prediction for it."""
    from tensegrity_base.gaits import GaitError, canonical_face

    ok = 0
    for end, bad in zip(s.end_faces, faulted(s), strict=True):
        try:
            ok += int(not bad and canonical_face(end) in orbit)
        except GaitError:  # between faces (e.g. both caps of one rod down)
            pass
    return ok / len(s.end_faces)


def all_primitive_names() -> list[str]:
    return list(PRIMITIVE_NAMES)
