"""The base station's one clock, injected: real monotonic time on the robot, stepped time in tests
and the twin (the driver that owns the loop owns the clock, as ArduPilot's HAL does).

    clock = MonotonicClock()          # time.monotonic(), time.sleep()
    clock = SteppedClock()            # now() moves only when advance() is called
    t = clock.now(); clock.sleep(0.01)

Both give seconds as floats. SteppedClock.sleep() waits until some other thread has advanced the
clock past the wake-up time (the simulator's loop); with `auto_advance=True` (one thread: unit
tests, a stepped driver that runs everything itself) it advances the clock by itself instead.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Protocol


class Clock(Protocol):
    """What the session, the drivers and the daemon ask of time."""

    def now(self) -> float:
        """Seconds, monotonic, arbitrary origin."""
        ...

    def sleep(self, dt: float) -> None:
        """Let `dt` seconds of this clock pass."""
        ...


class MonotonicClock:
    """The wall clock's monotonic time (the robot and real-time drivers)."""

    stepped = False

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, dt: float) -> None:
        if dt > 0:
            time.sleep(dt)


class SteppedClock:
    """Time that moves only when its owner calls advance() or advance_to().

    A thread that sleep()s blocks until the owner has advanced the clock past its wake-up time;
    `wall_timeout_s` bounds that wait in wall seconds so that an owner that has died does not hang
    the sleeper (it raises TimeoutError naming the stepped time it waited for).
    """

    stepped = True

    def __init__(self, start: float = 0.0, auto_advance: bool = False, wall_timeout_s: float = 30.0):
        self._t = float(start)
        self._released = float(start)  # sleepers wake by this time: set after the drivers ran
        self.auto_advance = auto_advance
        self.wall_timeout_s = wall_timeout_s
        self._cond = threading.Condition()
        #: threads the owner waits for before it advances (join()); their wake-up times while asleep
        self._members: set[int] = set()
        self._asleep: dict[int, float] = {}
        #: run at each advance before any sleeper wakes (a stepped link's pump: datagrams and timers
        #: due at the new time are handled first, whatever the threads' scheduling)
        self.drivers: list[Callable[[], None]] = []
        #: set by fail(): why the owner stopped advancing; every sleeper raises it at once
        self.failure: str | None = None

    # -- lockstep: the owner advances only once every member thread waits for a later time
    def join(self) -> None:
        """The calling thread takes part: wait_idle() waits until it sleeps past the clock's time."""
        with self._cond:
            self._members.add(threading.get_ident())
            self._cond.notify_all()

    def leave(self) -> None:
        with self._cond:
            self._members.discard(threading.get_ident())
            self._asleep.pop(threading.get_ident(), None)
            self._cond.notify_all()

    def _idle(self) -> bool:
        return all(self._asleep.get(m, self._t) > self._t for m in self._members)

    def wait_idle(self, wall_timeout_s: float | None = None) -> bool:
        """Until every member thread sleeps until a time later than now (it has done all its work
        due by now: a plan may take many wall seconds and no stepped time); False after
        `wall_timeout_s` wall seconds (None: wait as long as it takes)."""
        deadline = None if wall_timeout_s is None else time.monotonic() + wall_timeout_s
        with self._cond:
            while not self._idle():
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return False
                self._cond.wait(0.5 if left is None else min(left, 0.5))
            return True

    def now(self) -> float:
        return self._t

    def fail(self, why: str) -> None:
        """The owner cannot advance any more (a stepped strut hung, say): every thread asleep on
        this clock, and every later sleep(), raises RuntimeError(why) instead of waiting for its
        wall-clock timeout."""
        with self._cond:
            self.failure = why
            self._cond.notify_all()

    def advance(self, dt: float) -> float:
        """Move time forward by dt (>= 0) and wake the sleepers now due; returns the new time."""
        if dt < 0:
            raise ValueError(f"a stepped clock cannot go back (advance by {dt} s)")
        return self.advance_to(self._t + dt)

    def advance_to(self, t: float) -> float:
        """Set the time to t (never back), run the drivers, then wake the sleepers now due."""
        with self._cond:
            if t > self._t:
                self._t = float(t)
        for drive in list(self.drivers):
            drive()
        with self._cond:
            self._released = self._t
            # wake the sleepers only when one is due (a thread switch per step costs more than the step)
            if not self._asleep or min(self._asleep.values()) <= self._released:
                self._cond.notify_all()
            return self._t

    def sleep(self, dt: float) -> None:
        wake = self._t + max(0.0, dt)
        if self.auto_advance:
            self.advance_to(wake)
            return
        deadline = time.monotonic() + self.wall_timeout_s
        me = threading.get_ident()
        with self._cond:
            self._asleep[me] = wake
            self._cond.notify_all()  # an owner in wait_idle() may go on
            try:
                while self._released < wake:
                    if self.failure is not None:
                        raise RuntimeError(self.failure)
                    left = deadline - time.monotonic()
                    if left <= 0:
                        raise TimeoutError(f"stepped clock stuck at {self._t:.3f} s, waiting for {wake:.3f} s "
                                           f"(nobody advanced it for {self.wall_timeout_s:.0f} s)")
                    self._cond.wait(min(left, 1.0))
            finally:
                self._asleep.pop(me, None)


def default_clock() -> MonotonicClock:
    """The clock for code that was given none: real time."""
    return MonotonicClock()


REAL_CLOCK = MonotonicClock()


def clock_of(owner: object) -> Clock:
    """The clock an object carries (a link's `clock`), real time when it has none (a test double)."""
    return getattr(owner, "clock", None) or REAL_CLOCK
