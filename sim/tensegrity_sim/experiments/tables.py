"""Trial results into the paper's tables: success per row with Wilson intervals (Tables III, Figures
10 and 12-14) and per-primitive prediction error (Table II's columns), as Markdown, JSON and plots."""
from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tensegrity_base.view.table import wilson


def _rows_in_order(results: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    seen: list[tuple[str, str]] = []
    for r in results:
        key = (r["experiment"], r["row"])
        if key not in seen:
            seen.append(key)
    return seen


def success_rows(results: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (experiment, row): trials, successes, rate, Wilson 95 %, collision rate, medians, wall time."""
    out = []
    for exp, row in _rows_in_order(results):
        rs = [r for r in results if (r["experiment"], r["row"]) == (exp, row)]
        k, n = sum(r["success"] for r in rs), len(rs)
        lo, hi = wilson(k, n)
        rtf = [r["real_time_factor"] for r in rs if r.get("real_time_factor") is not None]
        out.append({"experiment": exp, "row": row, "trials": n, "successes": k, "rate": round(k / n, 3),
                    "wilson95": [round(lo, 3), round(hi, 3)],
                    "collision_rate": round(sum(1 for r in rs if r.get("collisions")) / n, 3),
                    "crashed": sum(1 for r in rs if r["exit"] not in (0, 1)),
                    "median_primitives": statistics.median(r["primitives"] for r in rs),
                    "median_real_time_factor": round(statistics.median(rtf), 3) if rtf else None,
                    "wall_s": round(sum(r["wall_s"] for r in rs), 1)})
    return out


def _mean_sd(v: list[float]) -> tuple[float, float]:
    return (statistics.fmean(v), statistics.stdev(v) if len(v) > 1 else 0.0) if v else (float("nan"), float("nan"))


def primitive_error_rows(results: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table II's columns per (experiment, row): positional error (m) and angular error (deg), mean and
    standard deviation over every completed primitive of its runs, all and the runs' first ones."""
    out = []
    for exp, row in _rows_in_order(results):
        errs = [e for r in results if (r["experiment"], r["row"]) == (exp, row) for e in r["primitive_errors"]]
        if not errs:
            continue
        pos, ang = _mean_sd([e["position_m"] for e in errs]), _mean_sd([e["heading_deg"] for e in errs])
        later = [e for e in errs if not e["first"]]
        lpos, lang = _mean_sd([e["position_m"] for e in later]), _mean_sd([e["heading_deg"] for e in later])
        out.append({"experiment": exp, "row": row, "primitives": len(errs),
                    "position_error_m": [round(pos[0], 4), round(pos[1], 4)],
                    "angular_error_deg": [round(ang[0], 2), round(ang[1], 2)],
                    "later_primitives": len(later), "later_position_error_m": [round(lpos[0], 4), round(lpos[1], 4)],
                    "later_angular_error_deg": [round(lang[0], 2), round(lang[1], 2)]})
    return out


def markdown(success: list[dict[str, Any]], errors: list[dict[str, Any]]) -> str:
    lines = ["| experiment | row | trials | successes | rate | Wilson 95 % | collisions | median primitives | "
             "median real-time factor | wall s |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in success:
        lines.append(f"| {r['experiment']} | {r['row']} | {r['trials']} | {r['successes']} | {r['rate']:.2f} | "
                     f"{r['wilson95'][0]:.2f}-{r['wilson95'][1]:.2f} | {r['collision_rate']:.2f} | "
                     f"{r['median_primitives']} | {r['median_real_time_factor']} | {r['wall_s']} |")
    if errors:
        lines += ["", "Per-primitive prediction error (Table II's columns: mean +- sd over completed primitives; "
                  "the physics' end pose against the library's prediction):", "",
                  "| experiment | row | primitives | positional error (m) | angular error (deg) | "
                  "after the first: positional (m) | angular (deg) |", "|---|---|---|---|---|---|---|"]
        for e in errors:
            lines.append(f"| {e['experiment']} | {e['row']} | {e['primitives']} | {e['position_error_m'][0]:.3f} +- "
                         f"{e['position_error_m'][1]:.3f} | {e['angular_error_deg'][0]:.1f} +- "
                         f"{e['angular_error_deg'][1]:.1f} | {e['later_position_error_m'][0]:.3f} +- "
                         f"{e['later_position_error_m'][1]:.3f} | {e['later_angular_error_deg'][0]:.1f} +- "
                         f"{e['later_angular_error_deg'][1]:.1f} |")
    return "\n".join(lines) + "\n"


def plot(success: list[dict[str, Any]], path: Path) -> None:
    """Success rate per row with its Wilson interval, one panel per experiment."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exps = list(dict.fromkeys(r["experiment"] for r in success))
    fig, axes = plt.subplots(1, len(exps), figsize=(4.2 * len(exps), 3.4), squeeze=False)
    for ax, exp in zip(axes[0], exps, strict=True):
        rows = [r for r in success if r["experiment"] == exp]
        x = range(len(rows))
        rate = [r["rate"] for r in rows]
        err = [[r["rate"] - r["wilson95"][0] for r in rows], [r["wilson95"][1] - r["rate"] for r in rows]]
        ax.bar(x, rate, yerr=err, capsize=4, color="#4c72b0")
        ax.set_xticks(list(x), [f"{r['row']}\n{r['successes']}/{r['trials']}" for r in rows], fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_title(exp)
        ax.set_ylabel("success (Wilson 95 %)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(results: Sequence[dict[str, Any]], out_dir: Path, meta: dict[str, Any]) -> dict[str, Any]:
    """results.json, tables.md and success.png into `out_dir`; returns what results.json holds."""
    out_dir.mkdir(parents=True, exist_ok=True)
    success, errors = success_rows(results), primitive_error_rows(results)
    doc = {**meta, "success": success, "primitive_errors": errors, "trials": list(results)}
    (out_dir / "results.json").write_text(json.dumps(doc, indent=1))
    head = "".join(f"- {k}: `{v}`\n" if k == "command" else f"- {k}: {v}\n"
                   for k, v in meta.items() if k in ("command", "where", "finished", "wall_s"))
    (out_dir / "tables.md").write_text((head + "\n" if head else "") + markdown(success, errors))
    plot(success, out_dir / "success.png")
    return doc
