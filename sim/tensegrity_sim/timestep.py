"""The physics step: the one step libraries, rollouts, sysid, the SIL twin and `Simulator` all run at.

PHYSICS_DT_S = 2.5 ms. At this step the strut's 200 Hz PID ticks every second physics step, as on the
board, and the authors' 100 Hz controller every fourth. It is not converged in the sense of issue 17:
halving it still moves each primitive's mean SE(2) change over the libraries' start noise by 4-72 mm
and 0.4-11 deg, and halving 1.25 ms moves them as much again, with standard errors of 0.2-1.1 mm and
0.13-0.54 deg (cw more), so this is the step, not rounding chaos (docs/sim_validation.md, "Convergence in the
physics step", sim/bench/convergence.py). No finer step is closer to converged, so the finer steps buy
no fidelity for their cost (twice the time per halving, the twin included), and the contact values in the
robot files were identified by the authors at 10 ms in their own engine, not at any step of ours
(docs/sim_validation.md says what data re-identifying them here needs).

What matters for the users is that one step is used everywhere: a primitive library made at one step
and a twin run at another predict different motions (2.5 ms to 1.25 ms moves cw by 72 mm).
"""
from __future__ import annotations

import math

#: The physics step (s), see the module doc.
PHYSICS_DT_S = 0.0025


def substeps_for(period_s: float, physics_dt_s: float = PHYSICS_DT_S) -> int:
    """Physics steps per call of `period_s` seconds so that each is at most `physics_dt_s` (exactly it
    when the period is a multiple of it, as 5 ms and 10 ms are of 2.5 ms)."""
    if not (period_s > 0 and math.isfinite(period_s)):
        raise ValueError(f"the step period must be a positive number of seconds, got {period_s!r}")
    return max(1, math.ceil(period_s / physics_dt_s - 1e-9))
