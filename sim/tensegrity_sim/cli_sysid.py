"""`tensegrity-sim sysid` and `tensegrity-sim import-runs` (filled in by the sysid module)."""
from __future__ import annotations


def register(sub) -> None:
    return None
