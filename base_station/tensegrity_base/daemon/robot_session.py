"""A connected robot for interactive tools (teleop, calibrate-strain): the link with heartbeats,
discovered and armed struts, and, for the SIL twin, the strut-sil processes and the plant.

Used as a context manager; on the way out (normal, exception, Ctrl-C) it sends ESTOP first.
Struts that cannot be reached (not found, refused, not answering while being set up) are an
InputError naming them and what to check: the tools print it and exit 2, never a traceback.
"""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from tensegrity_base.errors import InputError
from tensegrity_base.link.keys import load_key, next_boot_id, write_key
from tensegrity_base.link.link import LinkError, StrutLink
from tensegrity_base.link.provision import default_calibration_path, load_calibration, push_calibration


class RobotSession:
    """Connect to the SIL twin (`robot="sil"`) or the robot over UDP (`robot="udp"`)."""

    def __init__(self, robot: str, course: Any = None, library: Any = None, key_file: str | None = None,
                 bind: tuple[str, int] = ("127.0.0.1", 0), strut_sil: str | None = None,
                 strut_args: list[str] | None = None, calibration: str | None = None, arm: bool = True,
                 on_record: Any = None, seed: int = 0, discover_timeout_s: float = 5.0):
        self.robot_kind, self.course, self.library = robot, course, library
        self.key_file, self.bind, self.strut_sil = key_file, bind, strut_sil
        self.strut_args = list(strut_args or [])
        self.calibration = calibration
        self.arm_on_start = arm
        self.on_record = on_record
        self.seed = seed
        self.discover_timeout_s = discover_timeout_s
        self.link: StrutLink | None = None
        self.sil: Any = None
        self._tmp: tempfile.TemporaryDirectory | None = None

    def __enter__(self) -> RobotSession:
        try:
            self._start()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _start(self) -> None:
        cal = self.calibration
        if self.robot_kind == "sil":
            from tensegrity_base.sil.noise import noise_model
            from tensegrity_base.sil.robot import SilOptions, SilRobot

            self._tmp = tempfile.TemporaryDirectory(prefix="tg-sil-")
            work = Path(self._tmp.name)
            key_file = work / "robot.key"
            key = write_key(key_file)
            self.link = StrutLink(key, next_boot_id(), bind=self.bind, on_record=self.on_record)
            self.sil = SilRobot(self.course, self.library, key_file, work,
                                SilOptions(noise=noise_model("flat"), seed=self.seed, camera="truth",
                                           strut_sil=self.strut_sil, strut_args=self.strut_args))
            self.sil.start(self.link.port)
            cal = cal or str(default_calibration_path())
        else:
            if not self.key_file:
                raise InputError("--robot udp needs --key-file (the robot's key, 64 hex digits)")
            self.link = StrutLink(load_key(self.key_file), next_boot_id(), bind=self.bind, on_record=self.on_record)
        try:
            self.link.discover(timeout_s=self.discover_timeout_s)
        except LinkError as exc:
            raise InputError(f"{exc}. Check that the struts are powered, on this network, provisioned with this "
                             f"key and sending to this base station's address (--bind)") from None
        try:
            if cal:
                push_calibration(self.link, load_calibration(cal))
            if self.arm_on_start:
                self.link.arm()
        except LinkError as exc:  # CommandRejected included
            raise InputError(f"the struts were found but could not be set up: {exc}") from None

    def pose(self) -> tuple[float, float, float] | None:
        """SIL: the plant's pose; robot: None (teleop has no camera)."""
        return tuple(round(float(v), 4) for v in self.sil.plant.pose) if self.sil is not None else None

    def __exit__(self, *exc: Any) -> None:
        try:
            if self.link is not None and self.link.struts:
                self.link.estop()
        finally:
            if self.link is not None:
                self.link.close()
            if self.sil is not None:
                self.sil.close()
            if self._tmp is not None:
                self._tmp.cleanup()
