"""The twin's plant: torch physics + three strut-sil processes, in a process of its own.

`start_plant(settings)` spawns a child process (multiprocessing "spawn": the base station side never
imports torch) that
  - builds the `Simulator` from the robot file and rests it on the start face at the course's start
    pose;
  - launches three `strut-sil --clock stepped --plant udp:PORT` processes pointed at the base
    station's UDP port (firmware_rig.StrutProcs);
  - every 5 ms of simulated time (one control tick of the struts at LOOP_HZ 200) sends each strut its
    three electrodes' MPR121 counts, made from the simulated tendon lengths with the reference strain
    calibration (firmware_rig.Wiring.counts), takes back its M line, and steps the physics with the
    six winch commands (2 physics steps of 2.5 ms, the step the primitive library was made at). With
    `exchange_ticks` k > 1 one S line advances the struts k ticks (strut-sil runs every tick due by
    the S line's time, all on the same counts) and the physics runs k * 5 ms on the last tick's
    command: fewer round trips for a loaded machine, at the price of sensor readings up to
    (k - 1) * 5 ms old and the earlier ticks' commands replaced by the last one;
  - owns the clock: after each tick it hands the tick's time to the daemon (`SharedTruth.tick`) and
    waits until the daemon has done everything due by then (`SharedTruth.idle`: its link read the
    struts' datagrams and ran its timers, its loop sleeps until a later time), so the daemon's
    stepped clock is the simulated time and nothing waits on the wall clock; with
    `realtime` it also sleeps when ahead of the wall clock (and counts how far it falls behind);
  - publishes the robot's true SE(2) pose, ground face, end caps and tendon lengths after every tick
    (`SharedTruth`).

A start drop (`PlantSettings.start_drop_m`): the settled start shape is lifted that far and falls
at t = 0, while the daemon discovers the struts (they are disarmed, motors in standby).

A jammed winch (`PlantSettings.jam_tendon`): from `jam_after_s` of simulated time on, that tendon's
winch no longer turns whatever the strut commands (its rest length is frozen), as a winch whose
gearbox seized.

Times are seconds; `sim_t` is simulated time since the plant started (the daemon's clock), `wall`
is time.monotonic().
"""
from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SUBSTEP_S = 0.005            # the struts' control period (LOOP_HZ 200)
STRUT_T0_US = 1_000_000      # strut-sil's stepped clock starts here
FACES = ("0,2,5", "0,3,4", "1,2,4", "1,3,5")  # index 4.. : any other face string is sent as -1

# shared slots (doubles): seq, sim_t, wall, x, y, heading, face a, b, c, behind_s,
#                         physics_cpu_s, exchange_wall_s, loop_wall_s, ticks, loop_cpu_s,
#                         struts_cpu_s (the three strut-sil processes, written when the loop ends),
#                         then the end caps (18, world m) and the tendon lengths (9, m),
#                         then daemon_wait_wall_s (waiting for the daemon's idle)
_CAPS, _LENGTHS, _DAEMON_WAIT = 16, 34, 43
_N = 44


@dataclass(frozen=True)
class PlantSettings:
    """What the plant process needs (picklable).

    robot: robot file path or platform name; start: (x, y, heading) planner frame; start_face;
    strut_sil: the binary; key_file: the robot key the struts load; base_port: the base station's
    UDP port on 127.0.0.1; workdir: strut state folders and logs; jam_tendon: tendon index 0-5 whose
    winch jams (None: none) after jam_after_s of simulated time.
    """

    robot: str
    start: tuple[float, float, float]
    start_face: str
    strut_sil: str
    key_file: str
    base_port: int
    workdir: str
    jam_tendon: int | None = None
    jam_after_s: float = 0.0
    reply_timeout_s: float = 20.0
    exchange_ticks: int = 1  # strut control ticks per S/M exchange (see plant_main)
    terrain: str = "flat"  # terrain.parse_terrain spec
    start_drop_m: float = 0.0  # the rest state is raised this much at the start and falls
    realtime: bool = False  # also pace simulated time to the wall clock
    lockstep: bool = True  # wait for the daemon's idle after each tick (False: the plant alone, no daemon)


class SharedTruth:
    """The plant's latest state as the base-station process reads it (a lock-protected array)."""

    def __init__(self, ctx: mp.context.BaseContext) -> None:
        self.arr = ctx.Array("d", _N)
        self.ready = ctx.Event()
        self.stop = ctx.Event()
        self.error = ctx.Queue()
        self.failed = ctx.Event()  # set after the error is queued (a Queue's empty() lags its put())
        self.tick = ctx.Semaphore(0)  # released by the plant after each tick (its sim_t is in arr[1])
        self.idle = ctx.Semaphore(0)  # released by the daemon once it has done all work due by then

    def error_text(self, timeout_s: float = 5.0) -> tuple[str, str, str] | None:
        """(exception type, message, traceback) the plant failed with, or None."""
        if not self.failed.is_set():
            return None
        try:
            return self.error.get(timeout=timeout_s)
        except Exception:  # noqa: BLE001 - queue.Empty: it failed but the message was lost
            return ("Error", "the plant process failed without a message", "")

    def snapshot(self) -> dict:
        with self.arr.get_lock():
            v = list(self.arr)
        face = ",".join(str(int(c)) for c in v[6:9]) if v[6] >= 0 else None
        caps = np.asarray(v[_CAPS:_CAPS + 18]).reshape(6, 3)
        lengths = np.asarray(v[_LENGTHS:_LENGTHS + 9])
        return {"seq": int(v[0]), "sim_t": v[1], "wall": v[2], "pose": (v[3], v[4], v[5]), "face": face,
                "behind_s": v[9], "physics_cpu_s": v[10], "exchange_wall_s": v[11], "loop_wall_s": v[12],
                "ticks": int(v[13]), "loop_cpu_s": v[14], "struts_cpu_s": v[15],
                "caps_m": caps, "tendon_lengths_m": lengths, "daemon_wait_wall_s": v[_DAEMON_WAIT]}


def _face_triplet(face: str) -> tuple[float, float, float]:
    try:
        a, b, c = (int(p) for p in face.split(","))
        return float(a), float(b), float(c)
    except ValueError:
        return -1.0, -1.0, -1.0


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far (Linux /proc; 0.0 where it cannot be read)."""
    import os

    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def plant_main(settings: PlantSettings, shared: SharedTruth) -> None:
    """The child process: see the module docstring. Errors go to shared.error as plain text."""
    struts = None
    try:
        import torch

        from tensegrity_sim.firmware_rig import StrutProcs, Wiring
        from tensegrity_sim.simulator import Simulator
        from tensegrity_sim.terrain import parse_terrain
        from tensegrity_sim.timestep import substeps_for

        torch.set_num_threads(1)  # one core for the physics; the other runs the base station
        k = int(settings.exchange_ticks)
        period_s = k * SUBSTEP_S
        from tensegrity_base.gaits import canonical_face

        from tensegrity_sim.rest import LANDING_FACES

        orbit = "landing" if canonical_face(settings.start_face) in LANDING_FACES else "cycle"
        # physics at timestep.PHYSICS_DT_S, the libraries' step
        sim = Simulator(settings.robot, dt=period_s, dtype=torch.float64, substeps=substeps_for(period_s),
                        terrain=parse_terrain(settings.terrain), rest_faces=orbit)
        out = sim.reset(face=settings.start_face, pose=settings.start)
        if settings.start_drop_m > 0:  # the settled shape, held this high, let go at t = 0
            import dataclasses

            lift = torch.tensor([0.0, 0.0, settings.start_drop_m], dtype=sim.state.pos.dtype)
            sim.state = dataclasses.replace(sim.state, pos=sim.state.pos + lift)
        wiring = Wiring.reference()
        dir_flip = sim.model.dir_flip.cpu().numpy()
        work = Path(settings.workdir)
        work.mkdir(parents=True, exist_ok=True)
        struts = StrutProcs(Path(settings.strut_sil), Path(settings.key_file), settings.base_port, work,
                            settings.reply_timeout_s)
        sim_t = 0.0
        struts.connect(STRUT_T0_US)
        phys_cpu = exch_wall = daemon_wait = 0.0
        ticks = 0
        wall0 = time.monotonic()
        loop_wall0 = wall0
        loop_cpu0 = time.process_time()
        shared.ready.set()
        while not shared.stop.is_set():
            counts = wiring.counts(np.asarray(out.tendon_lengths_m) * 1000.0)
            sim_t = round(sim_t + period_s, 9)
            t_us = STRUT_T0_US + round(sim_t * 1e6)
            if settings.realtime:  # pace: the struts' tick at sim_t happens no earlier than wall0 + sim_t
                ahead = wall0 + sim_t - time.monotonic()
                if ahead > 0:
                    time.sleep(ahead)
            w = time.monotonic()
            cmds, standby = struts.exchange(t_us, counts)
            exch_wall += time.monotonic() - w
            u = wiring.tendon_commands(cmds, standby, dir_flip)
            if settings.jam_tendon is not None and sim_t >= settings.jam_after_s:
                u[settings.jam_tendon] = 0.0
            c = time.process_time()
            out = sim.step(u)
            phys_cpu += time.process_time() - c
            ticks += 1
            now = time.monotonic()
            x, y, h = (float(v) for v in out.pose)
            with shared.arr.get_lock():
                shared.arr[0] += 1
                shared.arr[1] = sim_t
                shared.arr[2] = now
                shared.arr[3:6] = [x, y, h]
                shared.arr[6:9] = list(_face_triplet(out.ground_face))
                shared.arr[9] = max(0.0, now - (wall0 + sim_t))
                shared.arr[10] = phys_cpu
                shared.arr[11] = exch_wall
                shared.arr[12] = now - loop_wall0
                shared.arr[13] = ticks
                shared.arr[14] = time.process_time() - loop_cpu0
                shared.arr[_CAPS:_CAPS + 18] = np.asarray(out.endcaps_m, dtype=float).ravel().tolist()
                shared.arr[_LENGTHS:_LENGTHS + 9] = [float(v) for v in out.tendon_lengths_m]
                shared.arr[_DAEMON_WAIT] = daemon_wait
            # lockstep: the daemon handles this tick (its datagrams, timers, loop) before the next
            if settings.lockstep:
                w = time.monotonic()
                shared.tick.release()
                while not shared.idle.acquire(timeout=0.2):
                    if shared.stop.is_set():
                        break
                daemon_wait += time.monotonic() - w
    except Exception as exc:  # noqa: BLE001 - reported to the parent in plain words
        shared.error.put((type(exc).__name__, str(exc), traceback.format_exc()))
        shared.failed.set()
        shared.ready.set()
    finally:
        if struts is not None:
            with shared.arr.get_lock():
                shared.arr[15] = sum(process_cpu_s(p.pid) for p in struts.procs)
            struts.stop()


def start_plant(settings: PlantSettings, ready_timeout_s: float = 120.0) -> tuple[mp.Process, SharedTruth]:
    """Spawn the plant process and wait until its struts answer on their plant ports."""
    ctx = mp.get_context("spawn")
    shared = SharedTruth(ctx)
    proc = ctx.Process(target=plant_main, args=(settings, shared), name="tensegrity-twin-plant", daemon=True)
    proc.start()
    if not shared.ready.wait(ready_timeout_s):
        stop_plant(proc, shared)
        raise RuntimeError(f"the twin's plant did not start within {ready_timeout_s} s")
    failure = shared.error_text()
    if failure is not None:
        kind, msg, trace = failure
        stop_plant(proc, shared)
        if kind == "InputError":  # a bad robot file or terrain: the command line says so (exit 2)
            from tensegrity_base.errors import InputError

            raise InputError(msg)
        raise RuntimeError(f"the twin's plant failed to start: {kind}: {msg}\n{trace}")
    return proc, shared


def stop_plant(proc: mp.Process, shared: SharedTruth, timeout_s: float = 10.0) -> None:
    """Ask the plant to stop (it stops its struts), then make sure it has."""
    shared.stop.set()
    proc.join(timeout_s)
    if proc.is_alive():
        proc.terminate()
        proc.join(5)
