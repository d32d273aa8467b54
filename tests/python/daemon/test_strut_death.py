"""A strut dies mid-primitive (kill -9 of its strut-sil): the session notices its telemetry stop
and stops the other two within 300 ms of its last telemetry (issue 20 item 2), with a
`strut_lost` record; the run then ends naming it (the recovery waits for it and gives up).

On the stepped SIL clock (sil/stepper.py): the 300 ms are the struts' and the daemon's own time, so
a loaded machine cannot stretch them, and the kill happens inside a step (a clock driver).
"""
import json
from pathlib import Path

import pytest
from tensegrity_base.commands.run import build_spec, register
from tensegrity_base.daemon.session import run_session

pytestmark = pytest.mark.slow


def _course(path: Path) -> Path:
    path.write_text(json.dumps({"version": 1, "boundary": {"xmin": 0.0, "xmax": 2.0, "ymin": 0.0, "ymax": 1.2},
                                "obstacles": [], "start": [0.3, 0.6, 0.0],
                                "goal": {"position": [1.8, 0.6], "tolerance": 0.33}}))
    return path


def _spec(tmp_path, *extra):
    import argparse

    p = argparse.ArgumentParser()
    register(p.add_subparsers())
    args = p.parse_args(["run", "--course", str(_course(tmp_path / "c.json")), "--sil-camera", "truth", "--sil-clock", "stepped",
                         *extra])
    spec = build_spec(args, tmp_path / "run")
    spec.plot = False
    return spec


def test_survivors_stop_within_300_ms_of_a_dead_struts_last_telemetry(strut_sil, tmp_path):
    spec = _spec(tmp_path, "--seed=1", "--reboot-wait-s=1")
    seen: list[tuple[float, int, str, list[int]]] = []  # (arrival, strut, state, motor_cmd)
    killed: list[float] = []

    def watch(ctx):
        link, nav = ctx["link"], ctx["navigator"]
        inner = link.session._on_telemetry

        def record(strut, health, frame, now):
            inner(strut, health, frame, now)
            seen.append((health.telemetry_rx_t, strut, health.state, list(frame.message["motor_cmd"])))
        link.session._on_telemetry = record

        def kill():  # a clock driver: in every step, after the link's pump
            h = link.health.get(1)
            if (not killed and nav.exec_id >= 2 and h is not None and h.state == "RUNNING"
                    and h.telemetry["step"] == 1 and h.age_s(link.clock.now()) < 0.1):
                ctx["robot"].struts.kill(1)
                killed.append(link.clock.now())
        link.clock.drivers.append(kill)

    spec.on_started = watch
    end = run_session(spec)
    assert killed, "strut 1 was never seen mid-primitive"
    assert not end["success"] and "strut 1" in end["reason"]
    t_last = max(t for t, s, _, _ in seen if s == 1)
    assert t_last <= killed[0] + 0.01
    records = [json.loads(x) for x in (spec.run_dir / "log.jsonl").read_text().splitlines()]
    lost = [r for r in records if r["kind"] == "strut_lost"]
    assert lost and lost[0]["strut"] == 1 and lost[0]["disarmed"] == [0, 2], lost
    assert any(any(cmd) for t, k, _, cmd in seen if k in (0, 2) and t_last - 0.5 < t <= t_last), \
        "the survivors were not driving when strut 1 died"
    stop_after = {}
    for s in (0, 2):
        frames = [(t, st, cmd) for t, k, st, cmd in seen if k == s and t > t_last]
        # the first frame from which on every motor command is zero and the strut is stopped
        first = None
        for i, (t, _, _) in enumerate(frames):
            if all(st2 != "RUNNING" and not any(c2) for _, st2, c2 in frames[i:]):
                first = t
                break
        assert first is not None, f"strut {s} kept driving: {frames[-3:]}"
        stop_after[s] = first - t_last
    print(f"\nsurvivors' motors at zero (telemetry arrival) after the dead strut's last telemetry, s: {stop_after}; "
          f"strut_lost record: {lost[0]}")
    assert all(v <= 0.3 for v in stop_after.values()), stop_after
