"""Table III-style aggregation of run folders: per group (mode, platform, terrain ...) the number of
runs, success rate with its Wilson 95 % interval, collision and short-of-goal rates, primitives
and time per run. Formats: Markdown, CSV, JSON.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tensegrity_base.errors import InputError
from tensegrity_base.view.runs import RunRow, run_row

GROUP_KEYS = ("mode", "platform", "terrain", "robot", "course", "loss")


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of k successes in n trials (scipy's binomtest)."""
    from scipy.stats import binomtest

    if n == 0:
        return (float("nan"), float("nan"))
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


@dataclass
class GroupRow:
    group: dict[str, str]
    runs: int
    successes: int
    success_rate: float
    success_ci95: tuple[float, float]
    collision_rate: float
    short_of_goal_rate: float
    incomplete: int
    primitives_mean: float
    primitives_std: float
    time_mean_s: float

    def to_dict(self) -> dict[str, Any]:
        return {**self.group, "runs": self.runs, "successes": self.successes, "success_rate": self.success_rate,
                "success_ci95": list(self.success_ci95), "collision_rate": self.collision_rate,
                "short_of_goal_rate": self.short_of_goal_rate, "incomplete": self.incomplete,
                "primitives_mean": self.primitives_mean, "primitives_std": self.primitives_std,
                "time_mean_s": self.time_mean_s}


def parse_by(text: str) -> list[str]:
    keys = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in keys if k not in GROUP_KEYS]
    if bad or not keys:
        raise InputError(f"--by {text!r}: group by some of {', '.join(GROUP_KEYS)} (comma separated)")
    return keys


def find_runs(paths: list[str]) -> list[Path]:
    """Run folders among `paths`: a folder with log.jsonl, or a folder of such folders (one level)."""
    found: list[Path] = []
    for text in paths:
        p = Path(text)
        if (p / "log.jsonl").is_file():
            found.append(p)
        elif p.is_dir():
            inner = sorted(d for d in p.iterdir() if (d / "log.jsonl").is_file())
            if not inner:
                raise InputError(f"{p}: neither a run folder (no log.jsonl) nor a folder of run folders")
            found.extend(inner)
        else:
            raise InputError(f"{p}: no such run folder")
    return found


def load_rows(paths: list[str]) -> tuple[list[RunRow], list[str]]:
    """RunRows of every run folder found, and the problems met (a folder without a usable log is
    reported and left out; a damaged one is used as far as it reads)."""
    rows, problems = [], []
    for d in find_runs(paths):
        try:
            row = run_row(d)
        except InputError as exc:
            problems.append(f"{exc} (left out)")
            continue
        rows.append(row)
        problems.extend(row.problems)
    return rows, problems


def aggregate(rows: list[RunRow], by: list[str]) -> list[GroupRow]:
    groups: dict[tuple[str, ...], list[RunRow]] = {}
    for r in rows:
        groups.setdefault(tuple(r.group_value(k) for k in by), []).append(r)
    out = []
    for key in sorted(groups):
        g = groups[key]
        n = len(g)
        k = sum(r.success for r in g)
        prims = np.array([r.primitives for r in g], dtype=float)
        out.append(GroupRow(group=dict(zip(by, key, strict=True)), runs=n, successes=k, success_rate=k / n,
                            success_ci95=wilson(k, n), collision_rate=sum(r.collided for r in g) / n,
                            short_of_goal_rate=sum(r.short_of_goal for r in g) / n,
                            incomplete=sum(not r.complete for r in g), primitives_mean=float(prims.mean()),
                            primitives_std=float(prims.std()),
                            time_mean_s=float(np.mean([r.duration_s for r in g]))))
    return out


def _pct(v: float) -> str:
    return f"{100 * v:.0f} %"


def format_table(groups: list[GroupRow], by: list[str], fmt: str) -> str:
    if fmt == "json":
        return json.dumps([g.to_dict() for g in groups], indent=1)
    head = [*by, "runs", "success", "success 95 % CI (Wilson)", "collisions", "short of goal", "primitives",
            "time (s)"]
    body = [[*g.group.values(), str(g.runs), _pct(g.success_rate),
             f"{_pct(g.success_ci95[0])} - {_pct(g.success_ci95[1])}", _pct(g.collision_rate),
             _pct(g.short_of_goal_rate), f"{g.primitives_mean:.1f} +- {g.primitives_std:.1f}",
             f"{g.time_mean_s:.1f}"] for g in groups]
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow([*by, "runs", "successes", "success_rate", "success_ci95_low", "success_ci95_high",
                    "collision_rate", "short_of_goal_rate", "primitives_mean", "primitives_std", "time_mean_s"])
        for g in groups:
            w.writerow([*g.group.values(), g.runs, g.successes, f"{g.success_rate:.4f}", f"{g.success_ci95[0]:.4f}",
                        f"{g.success_ci95[1]:.4f}", f"{g.collision_rate:.4f}", f"{g.short_of_goal_rate:.4f}",
                        f"{g.primitives_mean:.3f}", f"{g.primitives_std:.3f}", f"{g.time_mean_s:.3f}"])
        return buf.getvalue().rstrip("\n")
    if fmt != "md":
        raise InputError(f"--format {fmt!r}: choose md, csv or json")
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)
