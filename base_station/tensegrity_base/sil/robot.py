"""The SIL robot: three strut-sil processes + the primitive-level plant + the SIL camera.

`SilRobot.start(base_port)` launches the struts against the base station's port (and starts the
camera stream). The loop's hooks: `on_primitive_start(name)` (the struts accepted EXECUTE) draws the
primitive's outcome (library mean plus noise) so the rendered camera can draw the final scene while
the struts work; `on_primitive_done(name)` moves the plant there and reports what happened
(collision, faces, true poses) for the log; `on_primitive_aborted(name)` drops the outcome (the
primitive did not finish: the robot stays where it was). `restart_strut(k)` kills strut k's
process and starts it again on the same state folder (a board that reboots).

With `SilOptions.clock = "stepped"` the struts run their built-in plant on a stepped clock and
`SilStepper` (sil/stepper.py) steps them and the daemon's `SteppedClock` together: no wall clock
anywhere in the run (the truth camera only; the rendered one streams on the wall clock).
"""
from __future__ import annotations

import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tensegrity_base.errors import InputError
from tensegrity_base.gaits import next_face_after
from tensegrity_base.sil.camera import RenderCamera, TruthCamera
from tensegrity_base.sil.contact import contact
from tensegrity_base.sil.launcher import StrutSilProcesses, find_strut_sil
from tensegrity_base.sil.noise import NoiseModel
from tensegrity_base.sil.plant import PrimitivePlant


def free_udp_ports(n: int) -> list[int]:
    """n currently free loopback UDP ports."""
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


@dataclass
class SilOptions:
    """How to build the SIL robot."""

    noise: NoiseModel
    seed: int = 0
    camera: str = "truth"  # "render" or "truth"
    strut_sil: str | None = None
    strut_args: list[str] = field(default_factory=list)
    args_for: dict[int, list[str]] = field(default_factory=dict)
    start_face: str = "0,2,5"
    clock: str = "real"  # "real": the struts keep real time; "stepped": SilStepper steps them


class SilRobot:
    """Plant, camera and strut processes of one SIL run."""

    def __init__(self, course: Any, library: Any, key_file: Path, workdir: Path, opts: SilOptions,
                 state_root: Path | None = None, clock: Any = None):
        if opts.clock not in ("real", "stepped"):
            raise InputError(f"--sil-clock {opts.clock!r}: choose 'real' or 'stepped'")
        if opts.clock == "stepped" and not getattr(clock, "stepped", False):
            raise ValueError("a stepped SIL robot needs the run's SteppedClock")
        if opts.clock == "stepped" and opts.camera != "truth":
            raise InputError("--sil-clock stepped needs --sil-camera truth: the rendered SIL camera is a "
                             "30 Hz stream on the wall clock")
        self.clock = clock
        self.stepper: Any = None
        self.course, self.library, self.opts = course, library, opts
        rng = np.random.default_rng(opts.seed)
        motions = {p.name: tuple(p.mean) for p in library.primitives}
        self.plant = PrimitivePlant(course.start, opts.start_face, motions, opts.noise, rng, next_face_after,
                                    collides=lambda pose, face: contact(course, pose, face))
        cam_rng = np.random.default_rng(opts.seed + 1)
        if opts.camera == "truth":
            self.camera: Any = TruthCamera(self.plant, cam_rng, clock=clock)
        elif opts.camera == "render":
            self.camera = RenderCamera(self.plant, course, seed=opts.seed + 1)
        else:
            raise InputError(f"--sil-camera {opts.camera!r}: choose 'render' or 'truth'")
        self.binary = find_strut_sil(opts.strut_sil)
        self.key_file, self.workdir = key_file, workdir
        self.state_root = state_root  # the struts' stored configs (with the key); default workdir
        self.struts: StrutSilProcesses | None = None

    def start(self, base_port: int) -> None:
        ports = dict(zip((0, 1, 2), free_udp_ports(3), strict=True))
        stepped = self.opts.clock == "stepped"
        step_ports = dict(zip((0, 1, 2), free_udp_ports(3), strict=True)) if stepped else None
        self.struts = StrutSilProcesses(self.binary, self.key_file, base_port, self.workdir, ports,
                                        self.opts.strut_args, args_for=self.opts.args_for,
                                        state_root=self.state_root, step_ports=step_ports)
        self.struts.start()
        if stepped:
            from tensegrity_base.sil.stepper import SilStepper

            self.stepper = SilStepper(self.struts, self.clock)
            self.stepper.start()
        start_camera = getattr(self.camera, "start", None)
        if start_camera is not None:
            start_camera()  # its first frame is drawn while the struts are discovered and armed

    def restart_strut(self, strut: int) -> None:
        """Kill strut `strut`'s process (power loss) and start it again with the same options."""
        assert self.struts is not None
        if self.stepper is not None:
            self.stepper.restart(strut)
        else:
            self.struts.restart(strut)

    def stop_clock(self) -> None:
        """Stepped: stop stepping (before the link closes: the steps run its pump)."""
        if self.stepper is not None:
            self.stepper.stop()

    def on_primitive_start(self, name: str) -> None:
        step = self.plant.prepare(name)
        prerender = getattr(self.camera, "prerender", None)
        if prerender is not None:
            prerender(step.after, step.face_after)

    def on_primitive_aborted(self, name: str) -> None:
        self.plant.discard()

    def on_primitive_done(self, name: str) -> dict[str, Any]:
        step = self.plant.apply(name)
        return {"collided": step.collided, "face_before": step.face_before, "face_after": step.face_after,
                "truth_before": list(step.before), "truth_after": list(step.after)}

    def close(self) -> None:
        try:
            close_camera = getattr(self.camera, "close", None)
            if close_camera is not None:
                close_camera()
        finally:
            try:
                self.stop_clock()
            finally:
                if self.struts is not None:
                    self.struts.stop()
