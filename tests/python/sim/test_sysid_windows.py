"""Multiple-shooting windows (sysid --window-s): a run cut into short runs that restart from the recording."""
from itertools import pairwise

import numpy as np
import pytest
from tensegrity_base.errors import InputError
from tensegrity_sim.dataset import Run
from tensegrity_sim.sysid_windows import shooting_windows


def _run(n=31, dt=0.1):
    t = np.arange(n) * dt
    caps = np.random.default_rng(0).normal(size=(n, 6, 3))
    return Run("r", "open_source_platform", t, caps, np.full((n, 6), 150.0), np.arange(n) % 4)


def test_windows_cover_the_run_each_starting_on_the_last_frame_of_the_one_before():
    run = _run()
    wins = shooting_windows([run], 1.0)
    assert [w.name for w in wins] == ["r@w0", "r@w1", "r@w2"]
    assert all(w.times[-1] - w.times[0] == pytest.approx(1.0) for w in wins)
    for a, b in pairwise(wins):
        assert np.array_equal(a.caps[-1], b.caps[0]) and a.times[-1] == b.times[0]
    joined = np.concatenate([wins[0].caps] + [w.caps[1:] for w in wins[1:]])
    assert np.array_equal(joined, run.caps)                    # nothing lost, nothing invented
    assert np.array_equal(wins[1].steps, run.steps[10:21])    # the recorded gait steps travel with the frames


def test_a_short_tail_joins_the_window_before_it():
    wins = shooting_windows([_run(n=32)], 1.0)   # 3.1 s: the last 0.1 s is too short for a window
    assert len(wins) == 3 and wins[-1].times[-1] == pytest.approx(3.1)


def test_a_window_longer_than_the_run_is_the_whole_run_and_a_bad_length_is_refused():
    run = _run(n=5)
    (only,) = shooting_windows([run], 10.0)
    assert np.array_equal(only.caps, run.caps)
    with pytest.raises(InputError, match="--window-s must be positive"):
        shooting_windows([run], 0.0)
    with pytest.raises(InputError, match="--window-s must be positive"):
        shooting_windows([run], float("nan"))


@pytest.mark.slow
def test_over_short_windows_the_sysid_loss_is_smooth_where_over_the_whole_run_it_is_not(model, rest):
    # A 6 s roll recorded every 0.05 s with hidden parameters, the loss at every frame (docs/sim_validation.md,
    # "Multiple shooting"): over the whole run central differences in restitution at three steps disagree
    # with each other (the loss is rough); restarted from the recording every 0.1 s they agree, and so does
    # autograd.
    from tensegrity_sim.model import SimParams
    from tensegrity_sim.sysid import rollout_loss, synthetic_runs
    from tensegrity_sim.terrain import Flat

    from .finite_differences import autograd_and_differences, spread

    dt = 0.01
    hidden = SimParams.from_robot(model, friction=0.8, restitution=-0.5, baumgarte=0.25)
    runs = synthetic_runs(model, hidden, next(iter(rest.values())), ["roll_120_120"], Flat(), dt, frame_dt=0.05)
    assert runs[0].times[-1] > 4.0
    base = SimParams.from_robot(model)

    def loss_of(rs):
        return lambda x: rollout_loss(model, base.replace(restitution=x), rs, Flat(), dt, "diff", "frames")

    g, fds = autograd_and_differences(loss_of(shooting_windows(runs, 0.1)), -0.4)
    assert spread(fds) < 0.02, fds                             # smooth at these steps ...
    assert g == pytest.approx(fds[-1], rel=1e-3)               # ... and autograd agrees with the finest
    _, whole = autograd_and_differences(loss_of(runs), -0.4)
    assert spread(whole) > 0.1, whole
