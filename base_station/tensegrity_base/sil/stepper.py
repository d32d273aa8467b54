"""The stepped SIL clock: three `strut-sil --clock stepped --step-port P` processes (their built-in
motor + tendon plant) and the daemon, in lockstep on one `SteppedClock`, with no wall clock.

Each step of `tick_s` (5 ms, the struts' control period) the stepper thread
  1. sends every live strut "S <t_us>" and waits for its M line: it has run its control ticks due
     by then (telemetry, answers, its 200 ms heartbeat watchdog, all on its stepped clock);
  2. advances the daemon's clock to the same time: the clock's drivers (the link's pump: the
     struts' datagrams, heartbeats, retries) run first;
  3. waits until the daemon's thread sleeps until a later time (it has done all that was due).
So planning and drawing take no stepped time, the 200 ms heartbeat timeout cannot be raced by a
busy machine, and one seed gives one run. A strut whose process has ended (a test killed it) is
left out of the steps; `restart(strut)` starts it again and catches its clock up with the others.

    stepper = SilStepper(struts, step_ports, clock); stepper.start(); ...; stepper.stop()

Tests that check timing on purpose (the base station dying, Ctrl-C) keep the real clock.
"""
from __future__ import annotations

import threading
from typing import Any

from tensegrity_base.clock import SteppedClock
from tensegrity_base.sil.launcher import StrutSilProcesses
from tensegrity_base.sil.plant_port import STRUT_T0_US, PlantPorts, free_udp_port

TICK_US = 5000  # the struts' control period (200 Hz)


class SilStepper:
    """Steps `struts` (launched with step_ports) and `clock` together (module docstring)."""

    def __init__(self, struts: StrutSilProcesses, clock: SteppedClock, tick_us: int = TICK_US,
                 reply_timeout_s: float = 20.0):
        if struts.step_ports is None:
            raise ValueError("SilStepper needs struts launched with step_ports (strut-sil --step-port)")
        self.struts, self.clock, self.tick_us = struts, clock, int(tick_us)
        self.ports = PlantPorts(struts.step_ports, reply_timeout_s, dead=struts.exited)
        self.t_us = STRUT_T0_US
        self.steps = 0
        self.error: BaseException | None = None
        self._lock = threading.Lock()  # one step at a time, or a restart
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def clock_time(self, t_us: int) -> float:
        """The daemon's clock time (s) of strut time t_us: both start together."""
        return (t_us - STRUT_T0_US) * 1e-6

    def start(self, timeout_s: float = 20.0) -> None:
        """Wait until every strut answers on its step port, then step in a thread of our own."""
        self.ports.connect(self.t_us, timeout_s, relaunch=self._relaunch)
        self._thread = threading.Thread(target=self._run, name="sil-stepper", daemon=True)
        self._thread.start()

    def _relaunch(self, strut: int) -> bool:
        if not self.struts.relaunch_if_plant_port_taken(strut, free_udp_port()):
            return False
        self.ports.ports[strut] = self.struts.step_ports[strut]  # type: ignore[index]
        return True

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                with self._lock:
                    t = self.t_us + self.tick_us
                    live = [s for s in self.struts.struts if self.struts.alive(s)]
                    try:
                        self.ports.step(t, live)
                    except RuntimeError:
                        if all(self.struts.alive(s) for s in live):
                            raise
                        # a strut died during the step (a test's kill): it is left out from now on
                    self.t_us = t
                    self.steps += 1
                self.clock.advance_to(self.clock_time(t))
                while not self._stop.is_set() and not self.clock.wait_idle(wall_timeout_s=0.5):
                    pass
        except BaseException as exc:  # noqa: BLE001 - the daemon's sleep raises it (SteppedClock.fail)
            self.error = exc
            self.clock.fail(f"the SIL stepper stopped at strut time {self.t_us / 1e6:.3f} s: {exc}")

    def restart(self, strut: int) -> None:
        """Kill strut `strut` and start it again (same port, key, state: a board that lost power),
        its stepped clock caught up with the others' before the next step."""
        with self._lock:
            self.struts.restart(strut)
            self.ports.connect(self.t_us, 20.0, relaunch=self._relaunch, only=[strut])

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.ports.close()

    def stats(self) -> dict[str, Any]:
        return {"steps": self.steps, "strut_time_s": self.clock_time(self.t_us),
                "error": None if self.error is None else repr(self.error)}
