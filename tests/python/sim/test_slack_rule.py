"""The simulator's firmware mirror runs the strut's slack rule and stall fault (firmware/core/failsafe.h).

Traces of one tendon (normal lengthening, a jam while paying out, release by a new target, release
by overshoot, a jam while winding in, late ticks, ...) go through both the Python mirror
(`controller.SlackRule`) and the firmware's own code (`tg-slack-trace`, built by the CMake host
build: scripts/test.sh builds it before pytest), which must agree line by line. Then the rule in
the simulator: a tendon the robot's shape does not let lengthen is held instead of paid out to the
240 mm limit and its step is reached, and a jammed winch faults its motor only.
"""
import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch
from tensegrity_sim.controller import (
    SLACK_MS,
    STATE_NAMES,
    FirmwareTendonControl,
    PidConfig,
    SlackRule,
)

ROOT = Path(__file__).resolve().parents[3]
TOOL = ROOT / "build" / "host" / "firmware" / "tg-slack-trace"
MAX_PWM = 0.7            # the robot file's max_pwm (open_source_platform)
TICK_MS = 10             # 100 Hz, the robot file's loop_hz

Line = tuple[int, float, float, float, float, float]   # t_ms u_cmd length_mm target_mm tol_mm max_pwm


def _ticks(n: int, t0: int = 0) -> list[int]:
    return [t0 + TICK_MS * k for k in range(n)]


def _noise(n: int, seed: int, mm: float = 0.3) -> np.ndarray:
    """Sensor noise well inside the 2 mm motion threshold (fixed seed: the same trace every run)."""
    return np.random.default_rng(seed).uniform(-mm, mm, n)


def trace_normal_lengthening() -> list[Line]:
    # Paying out at full command, the tendon lengthens at 45 mm/s (0.45 mm per tick): never slack.
    return [(t, 0.7, 150.0 + 0.45 * k, 240.0, 15.0, MAX_PWM) for k, t in enumerate(_ticks(120))]


def trace_jam_paying_out() -> list[Line]:
    # Full payout, the length stays (slack tendon or jammed winch): held at t = 320 ms (three ticks
    # past 300 ms), braked from then on, no fault.
    noise = _noise(100, 1)
    return [(t, 0.7, 150.0 + noise[k], 200.0, 15.0, MAX_PWM) for k, t in enumerate(_ticks(100))]


def trace_release_by_new_target() -> list[Line]:
    # Held at 200 mm, then a new step's target (230 mm) releases it; the length still does not grow,
    # so it is held again 320 ms after the release.
    lines = [(t, 0.7, 120.0, 200.0, 15.0, MAX_PWM) for t in _ticks(50)]
    return lines + [(t, 0.7, 120.0, 230.0, 15.0, MAX_PWM) for t in _ticks(50, 500)]


def trace_release_by_overshoot() -> list[Line]:
    # Held at 200 +- 10 mm; the structure then stretches the tendon to 211 mm (> target + tol): released,
    # and the controller winds in (u < 0), which is always allowed.
    lines = [(t, 0.7, 160.0, 200.0, 10.0, MAX_PWM) for t in _ticks(50)]
    lines += [(t, 0.7, 160.0 + 2.0 * k, 200.0, 10.0, MAX_PWM) for k, t in enumerate(_ticks(30, 500))]
    lines += [(t, -0.3, 215.0 - 0.5 * k, 200.0, 10.0, MAX_PWM) for k, t in enumerate(_ticks(20, 800))]
    return lines


def trace_jam_winding_in() -> list[Line]:
    # Winding in at full command, the length stays: MOTOR_STALL at 620 ms; latched (stall, 0) even
    # when the command changes afterwards.
    noise = _noise(90, 2)
    lines = [(t, -0.7, 180.0 + noise[k], 100.0, 15.0, MAX_PWM) for k, t in enumerate(_ticks(90))]
    return lines + [(t, 0.2, 180.0, 190.0, 15.0, MAX_PWM) for t in _ticks(10, 900)]


def trace_late_tick() -> list[Line]:
    # A 700 ms gap between ticks (a busy host): the first tick after it is past 300 ms but not yet
    # confirmed; the third in a row is. Then the same for winding in (stall after 600 ms, confirmed).
    lines = [(t, 0.7, 150.0, 200.0, 15.0, MAX_PWM) for t in (0, 10, 20)]
    lines += [(t, 0.7, 150.0, 200.0, 15.0, MAX_PWM) for t in _ticks(6, 720)]
    lines += [(t, -0.7, 150.0, 100.0, 15.0, MAX_PWM) for t in (800, 810)]
    lines += [(t, -0.7, 150.0, 100.0, 15.0, MAX_PWM) for t in _ticks(6, 1500)]
    return lines


def trace_below_full_resets_the_watch() -> list[Line]:
    # 280 ms at full, one tick at half command, again 280 ms at full ...: never slack (any tick below
    # full command resets the watch, as the stall detector does); a command just below full (0.6 <
    # 0.9 x 0.7) pays out without moving and is never judged either.
    lines = []
    for cycle in range(4):
        t0 = cycle * 300
        lines += [(t, 0.7, 150.0, 200.0, 15.0, MAX_PWM) for t in _ticks(28, t0)]
        lines += [(t0 + 280, 0.35, 150.0, 200.0, 15.0, MAX_PWM), (t0 + 290, 0.35, 150.0, 200.0, 15.0, MAX_PWM)]
    return lines + [(t, 0.6, 150.0, 200.0, 15.0, MAX_PWM) for t in _ticks(80, 1200)]


def trace_full_reversal() -> list[Line]:
    # Full payout for 200 ms, then straight to full wind-in, the length still: the slack watch
    # never completes, the stall watch starts afresh at the reversal (stall at 200 + 620 ms).
    lines = [(t, 0.7, 150.0, 200.0, 15.0, MAX_PWM) for t in _ticks(20)]
    return lines + [(t, -0.7, 150.0, 100.0, 15.0, MAX_PWM) for t in _ticks(70, 200)]


def trace_held_then_moving_again() -> list[Line]:
    # Held, target unchanged, the length creeping within tolerance: stays held (0 out) whatever the
    # controller asks, until the length passes target + tol.
    lines = [(t, 0.7, 150.0, 200.0, 15.0, MAX_PWM) for t in _ticks(40)]
    lines += [(t, 0.7, 150.0 + 1.5 * k, 200.0, 15.0, MAX_PWM) for k, t in enumerate(_ticks(50, 400))]
    return lines


def trace_slow_creep_and_a_jump() -> list[Line]:
    # Creeping at 6 mm/s (1.8 mm in 300 ms, under the 2 mm threshold) counts as not lengthening: held at
    # 320 ms. Then, after a new target, a 2.5 mm jump at 200 ms re-anchors the watch: held at 520 ms after.
    lines = [(t, 0.7, 150.0 + 0.06 * k, 200.0, 15.0, MAX_PWM) for k, t in enumerate(_ticks(40))]
    return lines + [(t, 0.7, 160.0 if t < 600 else 162.5, 210.0, 15.0, MAX_PWM) for t in _ticks(70, 400)]


TRACES = {f.__name__.removeprefix("trace_"): f for f in (
    trace_normal_lengthening, trace_jam_paying_out, trace_release_by_new_target, trace_release_by_overshoot,
    trace_jam_winding_in, trace_late_tick, trace_below_full_resets_the_watch, trace_full_reversal,
    trace_held_then_moving_again, trace_slow_creep_and_a_jump)}


def mirror(lines: list[Line], stall_ms: float = 600.0) -> list[tuple[int, str, float]]:
    """The Python mirror on one tendon's trace: (t_ms, state, u_out) per line."""
    assert len({ln[5] for ln in lines}) == 1, "one max_pwm per trace"
    rule = SlackRule(torch.zeros(1, dtype=torch.float64), lines[0][5], stall_ms)
    out = []
    for t, u, length, target, tol, _ in lines:
        f = lambda v: torch.tensor([v], dtype=torch.float64)  # noqa: E731
        state, u_out = rule.step(f(u), f(length), f(target), f(tol), float(t))
        out.append((t, STATE_NAMES[int(state[0])], float(u_out[0])))
    return out


def firmware(lines: list[Line]) -> list[tuple[int, str, float]]:
    """The strut's TendonGuard on the same trace (tg-slack-trace)."""
    text = "".join(f"{t} {u:.6f} {length:.6f} {target:.6f} {tol:.6f} {mp:.6f}\n"
                   for t, u, length, target, tol, mp in lines)
    res = subprocess.run([str(TOOL)], input=text, capture_output=True, text=True, timeout=60, check=True)
    rows = [r.split() for r in res.stdout.splitlines()]
    return [(int(r[0]), r[1], float(r[2])) for r in rows]


def first(rows, state: str) -> int | None:
    return next((t for t, s, _ in rows if s == state), None)


# --- the mirror on its own (no binary needed) -----------------------------------------------------------

def test_mirror_holds_a_jammed_payout_after_300_ms_confirmed_three_times():
    rows = mirror(trace_jam_paying_out())
    assert first(rows, "slack") == SLACK_MS + 2 * TICK_MS
    assert all(s == "run" and u == 0.7 for t, s, u in rows if t < 320)
    assert all(s == "slack" and u == 0.0 for t, s, u in rows if t >= 320)
    assert first(rows, "stall") is None


def test_mirror_never_holds_a_lengthening_tendon_nor_a_command_below_full():
    assert {s for _, s, _ in mirror(trace_normal_lengthening())} == {"run"}
    assert {s for _, s, _ in mirror(trace_below_full_resets_the_watch())} == {"run"}


def test_mirror_releases_on_a_new_target_and_on_overshoot():
    rows = mirror(trace_release_by_new_target())
    by_t = {t: s for t, s, _ in rows}
    assert by_t[320] == "slack" and by_t[490] == "slack"
    assert by_t[500] == "run" and by_t[810] == "run" and by_t[820] == "slack"   # a fresh watch from 500 ms
    rows = mirror(trace_release_by_overshoot())
    over = next(t for t, _, length, target, tol, _ in trace_release_by_overshoot() if length > target + tol)
    assert all(s == "slack" for t, s, _ in rows if 320 <= t < over)
    assert all(s == "run" for t, s, _ in rows if t >= over)
    assert over == 760 and [u for t, _, u in rows if t >= 800] == pytest.approx([-0.3] * 20)


def test_mirror_faults_a_jammed_wind_in_after_stall_ms_and_latches():
    rows = mirror(trace_jam_winding_in())
    assert first(rows, "stall") == 620 and first(rows, "slack") is None
    assert all(s == "stall" and u == 0.0 for t, s, u in rows if t >= 620)
    longer = [(t, -0.7, 180.0, 100.0, 15.0, MAX_PWM) for t in _ticks(110)]
    assert first(mirror(longer, stall_ms=1000.0), "stall") == 1020


def test_mirror_judges_motion_against_the_2_mm_threshold():
    by_t = {t: s for t, s, _ in mirror(trace_slow_creep_and_a_jump())}
    assert by_t[310] == "run" and by_t[320] == "slack"
    assert by_t[400] == "run" and by_t[910] == "run" and by_t[920] == "slack"


def test_mirror_waits_for_three_fresh_samples_after_a_late_tick():
    by_t = {t: s for t, s, _ in mirror(trace_late_tick())}
    assert by_t[720] == "run" and by_t[730] == "run" and by_t[740] == "slack"
    # The hold ends with the new target (100 mm, winding in); the stall watch needs 600 ms + 3 samples.
    assert by_t[800] == "run" and by_t[1500] == "run" and by_t[1510] == "run" and by_t[1520] == "stall"


def test_mirror_is_elementwise_over_a_batch():
    # All traces side by side in one (N,) batch (shorter ones padded by repeating their last line)
    # give each trace's own result: the (B,6) rule in the rollout is the per-tendon rule.
    traces = list(TRACES.values())
    lines = [f() for f in traces]
    n = max(len(ln) for ln in lines)
    padded = [ln + [ln[-1]] * (n - len(ln)) for ln in lines]
    rule = SlackRule(torch.zeros(len(lines), dtype=torch.float64), MAX_PWM)
    got = [[] for _ in lines]
    for k in range(n):
        col = np.array([p[k] for p in padded])
        # a repeated last line repeats its time too: give it its own later tick
        t = torch.tensor([p[k][0] if k < len(ln) else ln[-1][0] + TICK_MS * (k - len(ln) + 1)
                          for p, ln in zip(padded, lines, strict=True)], dtype=torch.float64)
        state, u = rule.step(*(torch.tensor(col[:, i]) for i in (1, 2, 3, 4)), t)
        for j in range(len(lines)):
            got[j].append((STATE_NAMES[int(state[j])], float(u[j])))
    for j, ln in enumerate(lines):
        assert got[j][: len(ln)] == [(s, u) for _, s, u in mirror(ln)], traces[j].__name__


# --- the mirror against the firmware's code ------------------------------------------------------------

@pytest.mark.skipif(not TOOL.exists(), reason=f"{TOOL} not built: run the CMake host build first "
                                              "(scripts/test.sh does; cmake --build build/host --target tg-slack-trace)")
@pytest.mark.parametrize("name", sorted(TRACES))
def test_mirror_and_firmware_agree_line_by_line(name):
    lines = TRACES[name]()
    py, fw = mirror(lines), firmware(lines)
    assert [(t, s) for t, s, _ in fw] == [(t, s) for t, s, _ in py]
    assert [u for _, _, u in fw] == pytest.approx([u for _, _, u in py], abs=1e-6)


# --- the rule in the simulator -------------------------------------------------------------------------

def test_controller_stall_stops_only_that_motor_for_good(model):
    # FirmwareTendonControl at 100 Hz: tendon 1 winds in at full command against a length that does
    # not move (a jammed winch); tendon 0 winds in and moves. Tendon 1 faults at 620 ms and drives 0
    # from then on, even after its target changes; tendon 0 keeps its PID output.
    ctrl = FirmwareTendonControl(PidConfig.from_dict(model.desc.pid), 1, 0.01)
    length = torch.full((1, 6), 200.0, dtype=torch.float64)
    target = torch.tensor([[100.0, 100.0, 200.0, 200.0, 200.0, 200.0]], dtype=torch.float64)
    tol = torch.full((6,), 10.0, dtype=torch.float64)
    outs = []
    for k in range(100):
        if k == 80:
            target = target.clone()
            target[0, 1] = 250.0
        outs.append(ctrl.update(target, length, tol)[0].clone())
        length = length.clone()
        length[0, 0] -= 0.45                         # tendon 0 shortens at 45 mm/s
    assert ctrl.faulted[0].tolist() == [False, True, False, False, False, False]
    assert float(outs[61][1]) < -0.6 and all(float(o[1]) == 0.0 for o in outs[62:])
    assert all(float(o[0]) < -0.6 for o in outs[:100])
    assert not bool(ctrl.held.any())


def test_a_tendon_the_shape_does_not_let_lengthen_is_held_and_its_step_is_reached(model, params, rest):
    # From the settled rest on face 0,2,5, the shape [240, 110, 110, 110, 110, 110] mm folds the robot
    # so that tendon 4 ends at about 33 mm with its target 110 mm: the PID pays it out at full command
    # and its length does not grow. Without the slack rule (the committed library's controller) the
    # winch unwound to its 240 mm limit and the step timed out after 8 s; with it the tendon is held,
    # counts as arrived, and the step is reached in about 3 s.
    from tensegrity_sim.physics import end_caps, tendon_lengths
    from tensegrity_sim.rollout import run_gait
    from tensegrity_sim.terrain import Flat

    targets = torch.tensor([[[240.0, 110.0, 110.0, 110.0, 110.0, 110.0]]], dtype=torch.float64)
    tol = torch.full((6,), 10.0, dtype=torch.float64)
    res = run_gait(model, params, rest["0,2,5"], targets, tol, Flat(), 0.01, settle_s=0.2, step_timeout_s=8.0)
    length_mm = tendon_lengths(model, end_caps(model, res.state))[0, :6] * 1000
    winch_mm = res.state.rest[0, :6] * 1000                    # how far each winch has unwound
    limit_mm = float(model.base_rest[4]) * 1000                 # fully unwound: 240 mm
    assert limit_mm == pytest.approx(240.0)
    assert float(length_mm[4]) < 110.0 - 10.0 - 40.0           # far short of its target ...
    assert int(res.slack_holds[0, 4]) >= 1                       # ... so it was held,
    assert float(winch_mm[4]) < limit_mm - 60.0                  # not paid out to the limit,
    assert not bool(res.timed_out[0]) and float(res.done_time_s[0]) < 6.0   # and the step was reached
    assert not bool(res.faulted[0])


def test_a_jammed_winch_faults_its_motor_and_the_rollout_goes_on(model, params, rest, monkeypatch):
    # The strut sees a jam as a length that does not move while it winds in at full command. Freeze
    # tendon 1's measured length (the sensor reading the rollout gives the controller) and ask it to
    # shorten: its motor faults (MOTOR_STALL), stops for good, and the other tendons keep working.
    import tensegrity_sim.rollout as rollout
    from tensegrity_sim.terrain import Flat

    real = rollout.tendon_lengths
    frozen: dict[str, torch.Tensor] = {}

    def jammed(model_, caps):
        lengths = real(model_, caps).clone()
        frozen.setdefault("t1", lengths[:, 1].clone())
        lengths[:, 1] = frozen["t1"]
        return lengths

    monkeypatch.setattr(rollout, "tendon_lengths", jammed)
    start = rest["0,2,5"]
    targets = torch.tensor([[[200.0, 150.0, 200.0, 200.0, 180.0, 200.0]]], dtype=torch.float64)
    tol = torch.full((6,), 5.0, dtype=torch.float64)
    res = rollout.run_gait(model, params, start, targets, tol, Flat(), 0.01, settle_s=0.2, step_timeout_s=2.0)
    assert bool(res.faulted[0]) and res.faulted_tendons[0].tolist() == [False, True, False, False, False, False]
    winch = res.state.rest[0, :6] * 1000
    wound_in = float(start.rest[0, 1] * 1000 - winch[1])
    assert 15.0 < wound_in < 45.0          # wound in for about 0.62 s at 45 mm/s, then stopped
    assert bool(res.timed_out[0])          # its length never arrives: the step times out ...
    assert float(winch[4]) == pytest.approx(180.0, abs=5.0)   # ... while tendon 4 still went to its target


# --- faulted samples in the library ----------------------------------------------------------------------

def _samples(faulted: list[bool]):
    from tensegrity_sim.primitives import PrimitiveSamples

    n = len(faulted)
    delta = np.tile([0.20, 0.01, 0.05], (n, 1))
    delta[np.asarray(faulted)] = [0.02, 0.0, 0.0]          # an aborted primitive moves the robot little
    return PrimitiveSamples("roll_100_100", delta, np.full(n, 5.0), np.full(n, 0.2), np.zeros(n, bool),
                            ["0,2,5"] * n, ["0,2,5"] * n, np.zeros(n), np.asarray(faulted))


def test_faulted_samples_are_left_out_of_the_library_and_counted(params):
    from tensegrity_sim.primitives import Perturbation, build_library, to_primitive
    from tensegrity_sim.terrain import Flat

    s = _samples([False, True, False, False])
    prim = to_primitive(s)
    assert prim.samples == 3 and prim.mean[0] == pytest.approx(0.20)
    lib = build_library("open_source_platform", [s], params, 0.01, Flat(), Perturbation(samples=4))
    assert lib.source["faulted_samples"] == {"roll_100_100": 1}
    assert lib.source["excluded_samples"] == {"roll_100_100": 0}
    with pytest.raises(ValueError, match="roll_100_100: none of its 2 samples.*2 with a faulted motor"):
        to_primitive(_samples([True, True]))


def test_primitives_cli_reports_faulted_samples_per_primitive(tmp_path, capsys):
    import json

    from tensegrity_sim.cli import main

    out = tmp_path / "lib.json"
    assert main(["primitives", "--out", str(out), "--start", "authors", "--only", "roll_100_100",
                 "--samples", "1", "--compare", ""]) == 0
    text = capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("primitive"))
    assert header.split()[-3:] == ["timeouts", "excluded", "faulted"]
    assert "samples with a faulted motor (MOTOR_STALL) or sensor (SENSOR_RANGE, 0) excluded" in text
    doc = json.loads(out.read_text())
    assert doc["source"]["sensor_range_samples"] == {"roll_100_100": 0}
    assert doc["source"]["params"]["controller"] == "firmware"
    assert doc["source"]["faulted_samples"] == {"roll_100_100": 0}
    assert doc["source"]["params"]["slack_rule"] is True
    assert main(["primitives", "--out", str(out), "--start", "authors", "--only", "roll_100_100",
                 "--samples", "1", "--compare", "", "--no-slack-rule"]) == 0
    assert json.loads(out.read_text())["source"]["params"]["slack_rule"] is False


def test_run_gait_records_when_each_shape_was_reached(model, params, rest):
    # Two shapes from rest: each reach time is recorded, in order, and the last is the done time; a
    # shape never reached (the rollout stopped at max_time_s) stays nan.
    from tensegrity_sim.rollout import run_gait
    from tensegrity_sim.terrain import Flat

    targets = torch.tensor([[[200.0, 200.0, 200.0, 120.0, 200.0, 200.0],
                             [200.0, 200.0, 200.0, 200.0, 200.0, 200.0]]], dtype=torch.float64)
    tol = torch.full((6,), 5.0, dtype=torch.float64)
    res = run_gait(model, params, rest["0,2,5"], targets, tol, Flat(), 0.01, settle_s=0.2)
    t0, t1 = (float(v) for v in res.step_times_s[0])
    assert 0.5 < t0 < t1 and t1 == pytest.approx(float(res.done_time_s[0]))
    cut = run_gait(model, params, rest["0,2,5"], targets, tol, Flat(), 0.01, settle_s=0.2, max_time_s=t0 + 0.2)
    assert float(cut.step_times_s[0, 0]) == pytest.approx(t0) and torch.isnan(cut.step_times_s[0, 1])
