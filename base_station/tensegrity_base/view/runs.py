"""Run folders read for aggregation: what a run was (mode, platform, terrain ...) and how it
ended, from log.jsonl (and library.json), keeping what is readable when a file is damaged.

`read_log_lenient` differs from daemon.runlog.read_log (which refuses a damaged log) in that a
line that is not JSON is reported with its file and line number and skipped, and a log without
its "end" record (a killed run) is still summarised, marked incomplete.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tensegrity_base.daemon.runlog import LOG_NAME, LOG_VERSION
from tensegrity_base.errors import InputError


def read_log_lenient(run_dir: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """(records, problems) of run_dir/log.jsonl; InputError only when nothing usable is there."""
    path = Path(run_dir) / LOG_NAME
    if not path.is_file():
        raise InputError(f"{path}: no run log here (is {run_dir} a run folder?)")
    records, problems = [], []
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    lines = text.splitlines()
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            last = n == len(lines)
            problems.append(f"{path}: line {n}: not JSON ({exc.msg})" +
                            ("; cut short at the end (the run was killed?)" if last else "; skipped"))
            continue
        if not isinstance(rec, dict) or "kind" not in rec:
            problems.append(f"{path}: line {n}: not a log record (no 'kind'); skipped")
            continue
        records.append(rec)
    if not records or records[0].get("kind") != "start":
        raise InputError(f"{path}: line 1: the first record must be kind 'start'" +
                         (f" ({problems[0]})" if problems else ""))
    if records[0].get("version") != LOG_VERSION:
        raise InputError(f"{path}: line 1: field 'version' is {records[0].get('version')!r}; "
                         f"this reader knows {LOG_VERSION}")
    if not any(r.get("kind") == "end" for r in records):
        problems.append(f"{path}: no 'end' record (the run was killed?): counted as not successful")
    return records, problems


@dataclass
class RunRow:
    """One run folder, summarised for a table."""

    path: Path
    mode: str
    platform: str
    terrain: str
    robot: str
    course: str
    loss: str
    success: bool
    collided: bool
    short_of_goal: bool
    ended_by: str
    primitives: int
    duration_s: float
    complete: bool
    errors_m: dict[str, list[float]] = field(default_factory=dict)  # per primitive: positional errors
    errors_deg: dict[str, list[float]] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    def group_value(self, key: str) -> str:
        return str(getattr(self, key))


def _platform(run_dir: Path, start: dict[str, Any], problems: list[str]) -> str:
    lib = run_dir / "library.json"
    if lib.is_file():
        try:
            return str(json.loads(lib.read_text()).get("platform") or "?")
        except (OSError, ValueError) as exc:
            problems.append(f"{lib}: not readable JSON ({exc}); platform unknown")
    return str(start.get("platform") or "?")


def run_row(run_dir: Path) -> RunRow:
    """Summarise one run folder (InputError if it has no usable log)."""
    run_dir = Path(run_dir)
    records, problems = read_log_lenient(run_dir)
    start = records[0]
    end = next((r for r in reversed(records) if r.get("kind") == "end"), None)
    prims = [r for r in records if r.get("kind") == "primitive"]
    sil = start.get("sil") or {}
    terrain = str((sil.get("noise") or {}).get("name") or start.get("terrain") or ("hardware" if start.get("robot") == "udp" else "?"))
    collisions = (end or {}).get("collisions")
    collided = bool(collisions) if collisions is not None else any(p.get("collided") for p in prims)
    success = bool(end and end.get("success"))
    ended_by = str((end or {}).get("ended_by") or "killed")
    errors_m: dict[str, list[float]] = {}
    errors_deg: dict[str, list[float]] = {}
    for p in prims:
        e = p.get("error")
        if p.get("completed") and e:
            errors_m.setdefault(p["name"], []).append(math.hypot(e[0], e[1]))
            errors_deg.setdefault(p["name"], []).append(abs(math.degrees(e[2])))
    return RunRow(path=run_dir, mode=str(start.get("mode") or "?"), platform=_platform(run_dir, start, problems),
                  terrain=terrain, robot=str(start.get("robot") or "?"),
                  course=str(Path(str(start.get("course_path") or "?")).name), loss=f"{float(start.get('loss') or 0.0):g}",
                  success=success, collided=collided,
                  short_of_goal=not success and not collided, ended_by=ended_by,
                  primitives=int((end or {}).get("primitives") or sum(1 for p in prims if p.get("completed"))),
                  duration_s=float(records[-1].get("t") or 0.0), complete=end is not None,
                  errors_m=errors_m, errors_deg=errors_deg, problems=problems)
