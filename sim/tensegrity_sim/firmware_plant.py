"""The real strut firmware on the torch physics: one primitive, one robot, one simulated clock.

Three `strut-sil --clock stepped --plant udp:PORT` processes (the firmware core built for the
host, build/host/firmware/strut-sil) drive the `Simulator`'s six actuated tendons, and the real base
station runs on the same simulated clock (a `SteppedClock`): its link session and StrutLink (50 Hz
heartbeats from the session's timer), `link.provision.push_calibration`, ARM, LOAD_PRIMITIVE from
`dispatch.load.load_messages`, and `dispatch.execute.execute` (EXECUTE, STEP_ADVANCE once all three
struts reached a step, its fault and warning rules), in a thread of its own that the plant waits for
at every 5 ms tick (it advances only once that thread sleeps until a later time).

Time. The struts' control loop runs at 200 Hz, one tick per 5 ms sub-step: each sends every strut
an S line (its three electrodes' counts from the physics' tendon lengths, `counts = 13033 / (m L + b)`
with the reference calibration) and waits for its M line, so each strut runs exactly one control tick
per sub-step. The default `Simulator` steps 5 ms per call as two physics steps of 2.5 ms, the step of
the primitive libraries (cli_common.PRIMITIVES_DT_S), so every tick sees fresh lengths. With a
Simulator whose dt is a multiple of 5 ms (e.g. 10 ms, the step the contact parameters were
identified at) a physics call spans several ticks: the later ones see the same, older lengths, and
the physics steps with the mean of their commands (a motor command sets the rest-length rate,
physics.py, so the mean gives the exact rest-length change over the call; only where in it the
change happened is lost). While the struts are provisioned (HELLO, CONFIG, ARM, LOAD_PRIMITIVE;
the motors are in standby or idle) the physics is held at the start state; it runs from EXECUTE on.

Commands take simulated time, as on the robot: a datagram the base station sends at tick t reaches
the struts with the S line of tick t + 5 ms (strut-sil handles datagrams only on S lines), and their
answers reach the base station at the tick they are sent in. Datagrams stay on 127.0.0.1; every port
is chosen by the OS.

Motors. A strut's M line gives motor 0 / motor 1 commands "after DIR_FLIP; positive unwinds"
(firmware/README.md, plant interface). Motor m of strut s winds tendon motors.strut_of_motor[s][m]
(robot_3bar.json); the physics lengthens tendon t for dir_flip[t] * command > 0 (the build's motor
wiring, physics.py), so tendon t gets dir_flip[t] * M-line command. A strut in standby drives 0.

Lengths are mm where named `_mm`, times in seconds of simulated time from the primitive's start
(the EXECUTE start time) unless named otherwise.
"""
from __future__ import annotations

import secrets
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensegrity_base.clock import SteppedClock
from tensegrity_base.dispatch.execute import execute
from tensegrity_base.dispatch.load import load_messages
from tensegrity_base.link.link import StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration
from tensegrity_base.sil.launcher import find_strut_sil

from tensegrity_sim.cli_common import PRIMITIVES_DT_S
from tensegrity_sim.firmware_rig import StrutProcs, Wiring
from tensegrity_sim.model import State
from tensegrity_sim.physics import end_caps, tendon_lengths
from tensegrity_sim.rest import face_of
from tensegrity_sim.simulator import Simulator
from tensegrity_sim.states import se2_delta, se2_pose

SUBSTEP_S = 0.005            # the strut's control period at its default LOOP_HZ 200
STRUT_T0_US = 1_000_000      # strut-sil's stepped clock starts here and never goes back


@dataclass
class FirmwareRun:
    """Outcome of one primitive run by the real firmware on the physics.

    status: "done" (every step reached and the last shape held `settle_s`), "fault" (a strut sent a
    FAULT that stops its motors), or "timeout" (a step not reached within its timeout + 1 s).
    delta: (3,) dx, dy (m), dtheta (rad) in the planner frame of the start pose (primitives.py).
    duration_s: start to the last step reached (nan if never). step_times_s[s][k]: when strut s's
    STEP_REACHED for step k arrived; step_status[s][k] 0 reached, 1 timed out; step_end_lengths_mm:
    (S,6) actuated tendon lengths when all three had reached step k. faults: FAULT frames (dicts
    with strut, cause, flags, tendon, value, t_s). slack_events: the struts' "slack tendon=T" LOG
    lines (strut, text, t_s; LOG is never retried, so for the record only). times_s (T,), caps_m
    (T,6,3): the cap trajectory from the start, one sample per physics step.
    """

    name: str
    face: str
    status: str
    detail: str
    delta: np.ndarray
    duration_s: float
    step_times_s: dict[int, list[float]]
    step_status: dict[int, list[int]]
    step_end_lengths_mm: np.ndarray
    faults: list[dict[str, Any]]
    times_s: np.ndarray
    caps_m: np.ndarray
    start_face: str
    end_face: str
    wall_s: float
    slack_events: list[dict[str, Any]] = field(default_factory=list)
    logs: dict[int, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "done"


def _execute_start(records: list[tuple[float, str, dict[str, Any]]], link: StrutLink) -> float:
    """The primitive's start (simulated s): the start time of the EXECUTE the link recorded last."""
    for _, kind, kw in reversed(records):
        if kind == "command" and kw.get("type") == "EXECUTE":
            return float(kw["message"]["start_time_ms"]) / 1000.0 + link.session.t0
    return float("nan")


def _actuated_targets(msgs: dict[int, dict[str, Any]], wiring: Wiring) -> tuple[np.ndarray, np.ndarray]:
    """(S,6) targets and (6,) tolerances in mm, exactly as the LOAD_PRIMITIVE messages carry them."""
    n = len(msgs[0]["steps"])
    targets = np.zeros((n, 6))
    tol = np.zeros(6)
    for s, msg in msgs.items():
        for k, st in enumerate(msg["steps"]):
            for m in range(2):
                targets[k, wiring.motor_tendon[s][m]] = st["target_dmm"][m] / 10.0
        for m in range(2):
            tol[wiring.motor_tendon[s][m]] = msg["steps"][0]["tolerance_dmm"] / 10.0
    return targets, tol


def load_primitive_targets(name: str, face: str, step_timeout_s: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
    """(S,6) targets and (6,) tolerances (mm) that LOAD_PRIMITIVE sends for `name` on `face`."""
    return _actuated_targets(load_messages(1, name, face, step_timeout_s), Wiring.reference())


def default_simulator(physics_dt_s: float = PRIMITIVES_DT_S) -> Simulator:
    """A Simulator for `run_on_firmware` whose physics steps `physics_dt_s`: one strut tick (5 ms) per
    call for a step of 5 ms or less (which must divide 5 ms), else one call per physics step (a
    multiple of 5 ms)."""
    if physics_dt_s <= SUBSTEP_S:
        substeps = round(SUBSTEP_S / physics_dt_s)
        if abs(substeps * physics_dt_s - SUBSTEP_S) > 1e-12:
            raise ValueError(f"physics step {physics_dt_s} s does not divide the struts' {SUBSTEP_S} s tick")
        return Simulator("open_source_platform", dt=SUBSTEP_S, dtype=torch.float64, substeps=substeps)
    return Simulator("open_source_platform", dt=physics_dt_s, dtype=torch.float64, substeps=1)


def run_on_firmware(name: str, face: str, sim: Simulator | None = None, start: State | None = None, *,
                    settle_s: float = 1.0, step_timeout_s: float = 8.0, start_lead_s: float = 0.1,
                    max_time_s: float = 60.0, exe: Path | None = None, config_entries: list[dict] | None = None,
                    reply_timeout_s: float = 20.0, progress: Callable[[int], Any] | None = None) -> FirmwareRun:
    """Run primitive `name` from ground face `face` with the real firmware on `sim`'s physics.

    sim: a Simulator (default: the open-source platform, float64, `default_simulator()`: 5 ms per
    call as two 2.5 ms physics steps); start: the start state
    (B = 1; default: `sim.reset(face)`, the settled rest state). config_entries: CONFIG entries sent
    to every strut after its calibration (e.g. other PID gains; {"param", "index", "value"}).
    exe: strut-sil (default: sil.launcher.find_strut_sil(): $TG_STRUT_SIL or build/host). progress:
    called with 1 per physics step. Raises RuntimeError when a strut-sil process dies, does not
    answer, or refuses a command.
    """
    wall0 = time.monotonic()
    sim = sim or default_simulator()
    if start is None:
        sim.reset(face=face)
    else:
        sim.state = start
        sim.time_s = 0.0
    n_sub = round(sim.dt / SUBSTEP_S)
    if abs(n_sub * SUBSTEP_S - sim.dt) > 1e-12 or n_sub < 1:
        raise ValueError(f"run_on_firmware: the simulator's dt must be a multiple of {SUBSTEP_S} s, got {sim.dt}")
    model = sim.model
    wiring = Wiring.reference()
    dir_flip = model.dir_flip.cpu().numpy()
    msgs = load_messages(1, name, face, step_timeout_s)
    nsteps = len(msgs[0]["steps"])
    exe = Path(exe) if exe else find_strut_sil()
    if not exe.exists():
        raise FileNotFoundError(f"strut-sil not found at {exe} (cmake --build build/host --target strut-sil)")

    def lengths_mm() -> np.ndarray:
        return tendon_lengths(model, sim.state)[0].detach().cpu().numpy() * 1000.0

    caps0 = end_caps(model, sim.state).detach().clone()
    start_face = face_of(model, sim.state)[0]
    clock = SteppedClock(wall_timeout_s=reply_timeout_s + 10.0)
    key = secrets.token_bytes(32)
    tmp = tempfile.TemporaryDirectory(prefix="tg-fw-plant-")
    work = Path(tmp.name)
    (work / "robot.key").write_text(key.hex() + "\n")
    records: list[tuple[float, str, dict[str, Any]]] = []
    link = StrutLink(key, 1, clock=clock, on_record=lambda kind, **kw: records.append((clock.now(), kind, kw)))
    struts = StrutProcs(exe, work / "robot.key", link.port, work, reply_timeout_s)
    state: dict[str, Any] = {"physics": False, "t_start": float("nan"), "done_t": float("nan"), "result": None,
                             "error": None}
    times, caps_rec = [0.0], [caps0[0].cpu().numpy()]
    end_lengths = np.full((nsteps, 6), np.nan)
    joined = threading.Event()

    def base_station() -> None:
        """The real base station's session and dispatch (link, provision, dispatch.execute), on the
        simulated clock: this thread is a member of it, so the plant steps only while it sleeps."""
        clock.join()
        joined.set()
        try:
            link.discover(timeout_s=5.0)
            push_calibration(link, load_calibration(default_calibration_path()))
            for i in range(0, len(config_entries or []), 16):  # CONFIG carries at most 16 entries
                link.command_each({s: {"op": 0, "entries": config_entries[i:i + 16]} for s in range(3)}, "CONFIG")
            clock.sleep(0.2)  # a few heartbeats for the struts' clock sync before ARM
            link.arm()
            link.command_when_free(None, "LOAD_PRIMITIVE", messages=msgs)
            state["physics"] = True  # the physics runs from EXECUTE on

            def on_step(k: int) -> None:
                end_lengths[k - 1] = lengths_mm()[:6]
                if k == nsteps:
                    state["done_t"] = clock.now() - state["t_start"]

            tol = {s: [st["tolerance_dmm"] for st in m["steps"]] for s, m in msgs.items()}
            res = execute(link, 1, nsteps, 1, step_timeout_s, tol, start_lead_s=start_lead_s, on_step=on_step,
                          on_started=lambda: state.update(t_start=_execute_start(records, link)))
            state["result"] = res
            if res.ok:
                clock.sleep(max(0.0, state["t_start"] + state["done_t"] + settle_s - clock.now()))
        except BaseException as exc:  # noqa: BLE001 - reported by the caller's thread
            state["error"] = exc
        finally:
            clock.leave()

    worker = threading.Thread(target=base_station, name="firmware-plant-base", daemon=True)
    try:
        struts.connect(STRUT_T0_US)
        worker.start()
        joined.wait(10.0)
        t_us = STRUT_T0_US
        while worker.is_alive():
            counts = wiring.counts(lengths_mm())
            acc = np.zeros(6)
            for _ in range(n_sub):
                t = round(clock.now() + SUBSTEP_S, 9)
                t_us = STRUT_T0_US + round(t * 1e6)
                cmds, standby = struts.exchange(t_us, counts)
                acc += wiring.tendon_commands(cmds, standby, dir_flip)
                clock.advance_to(t)  # the link reads what the struts sent, then the base station runs
                clock.wait_idle(wall_timeout_s=reply_timeout_s)
            if state["physics"]:
                times.append(clock.now() - state["t_start"])
                caps_rec.append(sim.step(acc / n_sub).endcaps_m)
                if progress is not None:
                    progress(1)
            if state["physics"] and clock.now() - state["t_start"] > max_time_s:
                break
        logs = {s: struts.log(s) for s in range(3)}
    finally:
        struts.stop()
        link.close()
        tmp.cleanup()
    if state["error"] is not None:
        raise RuntimeError(f"run_on_firmware: the base station failed: {state['error']}") from state["error"]
    res = state["result"]
    t_start = state["t_start"]
    if res is None:
        status, detail = "timeout", f"not done within {max_time_s} s"
    else:
        status = res.status if res.status in ("done", "fault", "timeout") else "fault" if res.status == "lost" \
            else res.status
        detail = res.detail
    step_times: dict[int, list[float]] = {s: [float("nan")] * nsteps for s in range(3)}
    step_status: dict[int, list[int]] = {s: [0] * nsteps for s in range(3)}
    faults: list[dict[str, Any]] = []
    slack: list[dict[str, Any]] = []
    table = link.table
    for t, kind, kw in records:
        m = kw.get("message", {})
        if kind == "strut_step_reached" and m.get("exec_id") == 1 and 0 <= m.get("step", -1) < nsteps:
            s, k = kw["strut"], m["step"]
            if np.isnan(step_times[s][k]):
                step_times[s][k] = t - t_start
                step_status[s][k] = int(m["status"])
        elif kind == "strut_fault" and t >= t_start:
            cause = next((f.name for f in table.FaultBit if f.value == 1 << m["cause"]), str(m["cause"]))
            flags = "|".join(f.name for f in table.FaultBit if f.value & m["fault_flags"])
            if cause != "ESTOP":
                faults.append({"strut": kw["strut"], "cause": cause, "flags": flags, "tendon": m["tendon"],
                               "value": m["value"], "t_s": t - t_start})
        elif kind == "strut_log" and str(kw.get("text", "")).startswith("slack"):
            slack.append({"strut": kw["strut"], "text": kw["text"], "t_s": t - t_start})
    done_t = state["done_t"]
    caps1 = end_caps(model, sim.state)
    delta = se2_delta(se2_pose(caps0), se2_pose(caps1))[0].detach().cpu().numpy()
    return FirmwareRun(name, face, status, detail, delta, done_t, step_times, step_status, end_lengths, faults,
                       np.asarray(times), np.stack(caps_rec), start_face, face_of(model, sim.state)[0],
                       time.monotonic() - wall0, slack, logs)
