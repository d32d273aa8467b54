"""The planner's searches in a worker process, so that the daemon's process stays light.

Why: the link's heartbeats (50 Hz, the struts brake 200 ms after the last one) come from a timer
thread of the daemon's process. A search in that process holds its interpreter lock; on a loaded
machine the OS preempts the search thread while it holds the lock, and then no thread of the
process runs until it is scheduled again. Measured with firmware/tools/heartbeat_gap_bench.py (two
busy loops, 2 cores, load about 10): the worst heartbeat gap at the struts was 38 ms with the daemon
idle and 196 ms, 4 ms short of the brake, with it planning (docs/fault_safety.md). A worker process
has its own interpreter lock: while it searches, the daemon's thread waits on a pipe (no lock held)
and the heartbeat thread runs whenever the OS lets it.

`PlannerWorker` stands in for `Planner`: plan() and replan() run in the worker on its own Planner
(built there from the same library, course and config); everything else (config, motions,
checker, swept, fine_planner, predicted_poses, ...) is answered by a Planner kept here, and
`last_result` is passed to the worker with each call (replan() reads it; the loop sets it). The
worker ends when the pipe closes: when this process ends, however it ends (kill -9 included), or
close(). It ignores Ctrl-C (the daemon handles it and ends the run).
"""
from __future__ import annotations

import multiprocessing as mp
import signal
from typing import Any


def _serve(conn: Any, library: Any, course: Any, config: Any) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the daemon's to handle
    from tensegrity_base.planner import Planner

    planner = Planner(library, course, config)
    while True:
        try:
            method, args, kwargs, last = conn.recv()
        except (EOFError, OSError):
            return  # the daemon closed the pipe or ended
        planner.last_result = last
        try:
            reply = (True, getattr(planner, method)(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - raised again in the daemon, as an in-process search would
            reply = (False, exc)
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):
            return


class PlannerWorker:
    """A Planner whose plan() and replan() run in a worker process (module docstring)."""

    def __init__(self, library: Any, course: Any, config: Any = None):
        from tensegrity_base.planner import Planner, PlannerConfig

        config = config or PlannerConfig()
        ctx = mp.get_context("spawn")  # a fresh interpreter: no threads or locks copied from this one
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, library, course, config), name="planner-worker",
                                 daemon=True)
        self._proc.start()
        child.close()
        object.__setattr__(self, "local", Planner(library, course, config))

    @property
    def last_result(self) -> Any:
        return self.local.last_result

    @last_result.setter
    def last_result(self, value: Any) -> None:
        self.local.last_result = value

    def __getattr__(self, name: str) -> Any:
        return getattr(self.__dict__["local"], name)

    def plan(self, *args: Any, **kwargs: Any) -> Any:
        return self._call("plan", args, kwargs)

    def replan(self, *args: Any, **kwargs: Any) -> Any:
        return self._call("replan", args, kwargs)

    def _call(self, method: str, args: tuple, kwargs: dict) -> Any:
        try:
            self._conn.send((method, args, kwargs, self.local.last_result))
            ok, value = self._conn.recv()
        except (EOFError, BrokenPipeError, ConnectionResetError) as exc:
            raise RuntimeError(f"the planner's worker process ended (exit code {self._proc.exitcode})") from exc
        if not ok:
            raise value
        self.local.last_result = value
        return value

    def close(self) -> None:
        self._conn.close()
        self._proc.join(timeout=2.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=2.0)
