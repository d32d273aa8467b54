"""Aggregate plots of many run folders: success rate per group with its Wilson 95 % interval, and
histograms of the per-primitive prediction error (measured pose after vs the library's
prediction), one panel of positional and one of angular error, one colour per primitive."""
from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tensegrity_base.view.runs import RunRow  # noqa: E402
from tensegrity_base.view.table import GroupRow  # noqa: E402


def plot_aggregate(groups: list[GroupRow], rows: list[RunRow], out: Path) -> Path:
    fig, (ax_s, ax_p, ax_a) = plt.subplots(1, 3, figsize=(15, 4.5))
    labels = [" / ".join(g.group.values()) for g in groups]
    rates = [100 * g.success_rate for g in groups]
    lo = [100 * (g.success_rate - g.success_ci95[0]) for g in groups]
    hi = [100 * (g.success_ci95[1] - g.success_rate) for g in groups]
    xs = range(len(groups))
    ax_s.bar(xs, rates, yerr=[lo, hi], capsize=4, color="tab:blue", alpha=0.8)
    for x, g in zip(xs, groups, strict=True):
        ax_s.text(x, 2, f"n={g.runs}", ha="center", fontsize=8, color="white")
    ax_s.set_xticks(list(xs), labels, rotation=20, ha="right", fontsize=8)
    ax_s.set_ylim(0, 105)
    ax_s.set_ylabel("success (%), Wilson 95 % interval")
    ax_s.set_title("success by group")
    names = sorted({n for r in rows for n in r.errors_m})
    all_pos = [100 * v for r in rows for vs in r.errors_m.values() for v in vs]
    all_ang = [v for r in rows for vs in r.errors_deg.values() for v in vs]
    bins_p = np.histogram_bin_edges(all_pos, bins=12) if all_pos else 12  # one set of bins for every primitive
    bins_a = np.histogram_bin_edges(all_ang, bins=12) if all_ang else 12
    for name in names:
        pos = [100 * v for r in rows for v in r.errors_m.get(name, [])]
        ang = [v for r in rows for v in r.errors_deg.get(name, [])]
        ax_p.hist(pos, bins=bins_p, histtype="step", lw=1.5, label=f"{name} (n={len(pos)})")
        ax_a.hist(ang, bins=bins_a, histtype="step", lw=1.5, label=name)
    ax_p.set_xlabel("positional error (cm)")
    ax_a.set_xlabel("angular error (deg)")
    for ax in (ax_p, ax_a):
        ax.set_ylabel("primitives executed")
    ax_p.set_title("per-primitive prediction error")
    if names:
        ax_p.legend(fontsize=7)
    else:
        ax_p.text(0.5, 0.5, "no completed primitives with a measured error", ha="center", transform=ax_p.transAxes)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
