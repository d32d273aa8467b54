"""Shooting windows for sysID: a recorded run cut into short runs that each restart from the recording.

Over a whole run the rollout loss is rough in the contact parameters: over 3 s (300 steps at 10 ms) of
a roll, central differences at 1e-4, 1e-5 and 1e-6 relative disagree with each other, even in sign, so
its gradient steers Adam nowhere (docs/sim_validation.md, "Gradients"). Restarting the rollout from
the recorded state every `window_s` seconds (multiple shooting, with the recorded frames as the
shooting nodes, so no continuity unknowns are added) keeps each rollout short, where the loss is smooth
and autograd agrees with the differences. Every window is a Run of its own, so the batched
`sysid.rollout_loss` takes all windows of all runs in one batch.

A window starts from its first frame as a run does (`sysid.start_states`): caps from the frame, the
velocity from its first two frames ('diff'), the actuated rest lengths from the static prestress
balance; mid-run that balance only approximates the strut's wound lengths, which biases a fit a little
where the robot moves fast at a window's start.
"""
from __future__ import annotations

import numpy as np
from tensegrity_base.errors import InputError

from tensegrity_sim.dataset import Run


def shooting_windows(runs: list[Run], window_s: float, min_frames: int = 3) -> list[Run]:
    """Each run cut into consecutive windows of about `window_s` seconds (the last frame of a window is
    the first of the next); a tail shorter than `min_frames` frames joins the window before it."""
    if not window_s > 0:
        raise InputError(f"--window-s must be positive, got {window_s}")
    out: list[Run] = []
    for run in runs:
        t = run.times - run.times[0]
        starts = [0]
        while True:
            nxt = int(np.searchsorted(t, t[starts[-1]] + window_s - 1e-9, side="left"))
            if nxt >= len(t) - 1:
                break
            starts.append(nxt)
        bounds = [(a, b) for a, b in zip(starts, starts[1:] + [len(t) - 1], strict=True)]
        if len(bounds) > 1 and bounds[-1][1] - bounds[-1][0] + 1 < min_frames:
            bounds[-2:] = [(bounds[-2][0], bounds[-1][1])]
        for k, (a, b) in enumerate(bounds):
            if b - a + 1 < 2:
                continue
            sl = slice(a, b + 1)
            out.append(Run(f"{run.name}@w{k}", run.robot, run.times[sl].copy(), run.caps[sl].copy(),
                           run.targets_mm[sl].copy(), run.steps[sl].copy(),
                           None if run.lengths is None else run.lengths[sl].copy(), run.camera, run.terrain,
                           f"window {k} ({run.times[a]:.2f}-{run.times[b]:.2f} s) of {run.name}"))
    if not out:
        raise InputError(f"--window-s {window_s}: no window of at least 2 frames in the runs")
    return out
