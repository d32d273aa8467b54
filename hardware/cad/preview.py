"""Contact sheet of rendered STLs (matplotlib, shaded facets), for a look without a CAD viewer.

OpenSCAD's own PNG export needs an OpenGL context, which headless machines lack; matplotlib's 3-D
axes are enough to see that a part has the right shape and holes.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np


def _triangles(stl: Path) -> np.ndarray:
    """(N, 3, 3) vertex array of an ASCII STL, millimetres."""
    pts = [[float(x) for x in m.groups()]
           for m in re.finditer(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", stl.read_text())]
    return np.asarray(pts, dtype=float).reshape(-1, 3, 3)


def contact_sheet(stls: list[Path], out: Path) -> Path:
    """Draw each STL in its own 3-D panel (equal axes, simple Lambert shading) and save a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(3.2 * len(stls), 3.6))
    light = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    for i, stl in enumerate(stls):
        tri = _triangles(stl)
        ax = fig.add_subplot(1, len(stls), i + 1, projection="3d")
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-12
        shade = 0.25 + 0.65 * np.clip(normal @ light, 0.0, 1.0)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=plt.cm.Greys(shade), edgecolor="none"))
        lo, hi = tri.reshape(-1, 3).min(0), tri.reshape(-1, 3).max(0)
        centre, half = (lo + hi) / 2, (hi - lo).max() / 2
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
            setter(c - half, c + half)
        size = " x ".join(f"{s:.0f}" for s in hi - lo)
        ax.set_title(f"{stl.stem}\n{size} mm", fontsize=9)
        ax.view_init(25, -60)
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
