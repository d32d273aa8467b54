"""The observers a run's log gets (daemon.session builds them from its RunSpec)."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any


def run_observers(spec: Any, run_dir: Path) -> list[Any]:
    """run.mcap's recorder (unless spec.mcap is False; with spec.foxglove_ws it also serves Foxglove
    live) followed by spec.observers (the live view, the console progress lines ...)."""
    out: list[Any] = []
    if getattr(spec, "mcap", True):
        try:
            from tensegrity_base.view.record import FoxgloveRecorder

            out.append(FoxgloveRecorder(run_dir, ws=getattr(spec, "foxglove_ws", None)))
        except Exception as exc:  # noqa: BLE001 - no recording is no reason to leave the robot unrun
            print(f"run.mcap: not recorded ({exc}); log.jsonl is written as always", file=sys.stderr)
    out.extend(getattr(spec, "observers", None) or [])
    return out
