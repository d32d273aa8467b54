"""Grid collision checking of robot footprints, vectorised over many poses.

A :class:`ClearanceGrid` holds, for each cell centre, the exact Euclidean distance (m) to the nearest
obstacle or to the outside of the boundary, capped at a cutoff. It is computed analytically from the
course's boxes and circles, obstacle by obstacle in a window around each (so building one costs
O(cells near obstacles), not O(cells x obstacles)); the cutoff only needs to exceed the footprint's
reach. A distance transform of a rasterised map (scipy.ndimage.distance_transform_edt) would do the
same job for maps given as images; for our shape lists the analytic form is exact at cell centres,
so the only error is the look-up offset, at most ``resolution / sqrt(2)`` (distance is 1-Lipschitz).

:class:`CollisionChecker` tests a footprint at a pose (x, y, heading) in three steps, all numpy:

1. clearance at the pose > circumscribed radius + error: free (most poses end here);
2. clearance at the pose + error < inscribed radius: in collision;
3. otherwise, if every disc of the coarse cover (a few large discs) has clearance > radius + margin:
   free;
4. otherwise every disc of the tight cover must have clearance > radius + margin.

``margin`` = look-up error + half the sampling step along a motion, so that a motion checked at
poses ``step`` apart is collision-free in between too (a body point moves at most ``step`` between
two samples). The result is conservative: a pose reported free is free by exact geometry.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tensegrity_base.course import Box, Course
from tensegrity_base.planner.footprint import Footprint
from tensegrity_base.planner.swept import SweptCovers


@dataclass
class ClearanceGrid:
    """Distance to the nearest obstacle or boundary at cell centres, capped at ``cutoff`` (m).

    ``values`` has shape (ny, nx); cell (i, j) has centre (x0 + (j + 0.5) res, y0 + (i + 0.5) res).
    """

    x0: float
    y0: float
    res: float
    values: np.ndarray
    cutoff: float
    pad: int = 0

    @property
    def error(self) -> float:
        """Largest difference between the stored value and the true clearance at any point (m)."""
        return self.res / math.sqrt(2.0)

    @classmethod
    def build(cls, course: Course, res: float, cutoff: float, pad_m: float = 0.0) -> ClearanceGrid:
        """Grid over the boundary plus ``pad_m`` of zero clearance all round (so callers that stay
        within ``pad_m`` of the boundary may use :meth:`lookup_unchecked`)."""
        b = course.boundary
        nx = max(1, math.ceil((b.xmax - b.xmin) / res))
        ny = max(1, math.ceil((b.ymax - b.ymin) / res))
        xs = b.xmin + (np.arange(nx) + 0.5) * res
        ys = b.ymin + (np.arange(ny) + 0.5) * res
        dx = np.minimum(xs - b.xmin, b.xmax - xs)
        dy = np.minimum(ys - b.ymin, b.ymax - ys)
        values = np.minimum(np.minimum(dy[:, None], dx[None, :]), cutoff).astype(np.float32)
        for obstacle in course.obstacles:
            if isinstance(obstacle, Box):
                reach = 0.5 * math.hypot(*obstacle.size) + cutoff
            else:
                reach = obstacle.radius + cutoff
            cx, cy = obstacle.center
            j0, j1 = max(0, int((cx - reach - b.xmin) / res)), min(nx, int((cx + reach - b.xmin) / res) + 2)
            i0, i1 = max(0, int((cy - reach - b.ymin) / res)), min(ny, int((cy + reach - b.ymin) / res) + 2)
            if j0 >= j1 or i0 >= i1:
                continue
            px, py = np.meshgrid(xs[j0:j1], ys[i0:i1])
            d = obstacle.distance(np.stack([px, py], axis=-1)).astype(np.float32)
            np.minimum(values[i0:i1, j0:j1], d, out=values[i0:i1, j0:j1])
        pad = int(math.ceil(pad_m / res))
        if pad:
            values = np.pad(values, pad)
        return cls(b.xmin - pad * res, b.ymin - pad * res, res, values, cutoff, pad)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Clearance (m) at the cell containing each point; 0 outside the grid. Same shape as x."""
        j = np.floor((x - self.x0) / self.res).astype(np.intp)
        i = np.floor((y - self.y0) / self.res).astype(np.intp)
        ny, nx = self.values.shape
        inside = (i >= 0) & (i < ny) & (j >= 0) & (j < nx)
        out = np.zeros(np.shape(x), dtype=np.float32)
        out[inside] = self.values[i[inside], j[inside]]
        return out

    def lookup_unchecked(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """As :meth:`lookup` for points known to lie on the grid (the search's, thanks to the pad)."""
        j = ((x - self.x0) * (1.0 / self.res)).astype(np.intp)
        i = ((y - self.y0) * (1.0 / self.res)).astype(np.intp)
        return self.values.take(i * self.values.shape[1] + j)


class CollisionChecker:
    """Footprint-against-course checks on a clearance grid (see the module docstring)."""

    def __init__(self, course: Course, footprint: Footprint, resolution_m: float = 0.01,
                 motion_step_m: float = 0.01, max_disc_radius_m: float = 0.0, extra_margin_m: float = 0.0) -> None:
        """``max_disc_radius_m``: the largest disc any caller will test (e.g. a swept area's bounding
        disc); the clearance grid's cutoff is set above it, so such tests can pass at all.
        ``extra_margin_m``: clearance demanded on top of the check's own slack (a hard safety margin)."""
        self.course = course
        self.footprint = footprint
        self.motion_step_m = motion_step_m
        cutoff = max(footprint.cover_reach, max_disc_radius_m) + 2 * resolution_m + motion_step_m + extra_margin_m
        # pad: one primitive plus the footprint beyond the boundary stays on the grid
        self.grid = ClearanceGrid.build(course, resolution_m, cutoff, pad_m=0.5 + footprint.cover_reach)
        self.margin = self.grid.error + 0.5 * motion_step_m + extra_margin_m
        self._free_above = footprint.circumscribed_radius + self.margin
        self._hit_below = footprint.inscribed_radius - self.grid.error
        self._cx, self._cy = footprint.disc_centers[:, 0], footprint.disc_centers[:, 1]
        self._need = (footprint.disc_radii + self.margin).astype(np.float32)
        self._kx, self._ky = footprint.coarse_centers[:, 0], footprint.coarse_centers[:, 1]
        self._kneed = (footprint.coarse_radii + self.margin).astype(np.float32)

    def poses_free(self, poses: np.ndarray) -> np.ndarray:
        """For poses (N, 3) = (x, y, heading), True where the footprint is clear. Shape (N,)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        out = np.zeros(len(poses), dtype=bool)
        on = self.grid.lookup(poses[:, 0], poses[:, 1]) > 0  # off-grid poses are outside the boundary
        out[on] = self.poses_xyz_free(poses[on, 0], poses[on, 1], poses[on, 2])
        return out

    def poses_xyz_free(self, x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        """As :meth:`poses_free` with the coordinates as three arrays of shape (N,); the points must
        lie within the grid's pad of the boundary (any pose one primitive from a free pose does)."""
        c0 = self.grid.lookup_unchecked(x, y)
        free = c0 > self._free_above
        unsure = np.flatnonzero(~free & (c0 >= self._hit_below))
        if not unsure.size:
            return free
        c, s = np.cos(th[unsure])[:, None], np.sin(th[unsure])[:, None]
        ux, uy = x[unsure, None], y[unsure, None]
        coarse = np.all(self.grid.lookup_unchecked(ux + c * self._kx - s * self._ky,
                                                   uy + s * self._kx + c * self._ky) > self._kneed, axis=1)
        free[unsure[coarse]] = True
        fine = ~coarse
        if fine.any():
            c, s, ux, uy = c[fine], s[fine], ux[fine], uy[fine]
            wx = ux + c * self._cx - s * self._cy
            wy = uy + s * self._cx + c * self._cy
            free[unsure[fine]] = np.all(self.grid.lookup_unchecked(wx, wy) > self._need, axis=1)
        return free

    def motions_free(self, x: np.ndarray, y: np.ndarray, th: np.ndarray, swept: SweptCovers) -> np.ndarray:
        """For start poses given as arrays (B,), whether each primitive's swept area is clear: (B, P).

        Same three levels as :meth:`poses_xyz_free`, on the swept area's bounding disc, coarse cover
        and tight cover."""
        B, P = len(x), len(swept.radius)
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        cx = (x[:, None] + c * swept.center[None, :, 0] - s * swept.center[None, :, 1]).ravel()
        cy = (y[:, None] + s * swept.center[None, :, 0] + c * swept.center[None, :, 1]).ravel()
        free = self.grid.lookup_unchecked(cx, cy) > np.tile(swept.radius + self.margin, B)
        unsure = np.flatnonzero(~free)
        if not unsure.size:
            return free.reshape(B, P)
        b, p = unsure // P, unsure % P
        cb, sb, xb, yb = c[b], s[b], x[b, None], y[b, None]
        kc, kr = swept.coarse_c[p], swept.coarse_r[p]
        ok = np.all(self.grid.lookup_unchecked(xb + cb * kc[..., 0] - sb * kc[..., 1],
                                               yb + sb * kc[..., 0] + cb * kc[..., 1]) > kr + self.margin, axis=1)
        free[unsure[ok]] = True
        rest = ~ok
        if rest.any():
            fc, fr = swept.fine_c[p[rest]], swept.fine_r[p[rest]]
            cb, sb, xb, yb = cb[rest], sb[rest], xb[rest], yb[rest]
            free[unsure[rest]] = np.all(
                self.grid.lookup_unchecked(xb + cb * fc[..., 0] - sb * fc[..., 1],
                                           yb + sb * fc[..., 0] + cb * fc[..., 1]) > fr + self.margin, axis=1)
        return free.reshape(B, P)

    def motion_free(self, x: float, y: float, th: float, k: int, swept: SweptCovers) -> bool:
        """Whether primitive ``k``'s swept area from one pose is clear (same levels as motions_free)."""
        c, s = math.cos(th), math.sin(th)
        kc = swept.coarse_c[k]
        cx, cy = x + c * kc[:, 0] - s * kc[:, 1], y + s * kc[:, 0] + c * kc[:, 1]
        if np.all(self.grid.lookup_unchecked(cx, cy) > swept.coarse_r[k] + self.margin):
            return True
        fc = swept.fine_c[k]
        fx, fy = x + c * fc[:, 0] - s * fc[:, 1], y + s * fc[:, 0] + c * fc[:, 1]
        return bool(np.all(self.grid.lookup_unchecked(fx, fy) > swept.fine_r[k] + self.margin))

    def pose_free(self, pose: tuple[float, float, float] | np.ndarray) -> bool:
        """True when the footprint at one pose is clear."""
        return bool(self.poses_free(np.asarray(pose, dtype=float)[None, :])[0])

    def clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Clearance (m) of points, from the grid (error at most ``grid.error``)."""
        return self.grid.lookup(np.asarray(x, dtype=float), np.asarray(y, dtype=float))


class EndpointOnlyChecker(CollisionChecker):
    """The paper's looser check, for benchmarks only (``PlannerConfig.endpoint_check_only``): a
    primitive counts as free when the footprint at its **end pose** is clear, whatever it sweeps on the
    way (the published planner checks collisions only at primitive end points; the packaged
    data/reference/README.md, "Known defects"). Its plans may cut through obstacles between end poses."""

    def __init__(self, course: Course, footprint: Footprint, resolution_m: float, motion_step_m: float,
                 max_disc_radius_m: float, extra_margin_m: float, means: np.ndarray) -> None:
        super().__init__(course, footprint, resolution_m, motion_step_m, max_disc_radius_m, extra_margin_m)
        self._means = np.asarray(means, dtype=float)  # (P, 3) primitive end poses in the start frame

    def motions_free(self, x: np.ndarray, y: np.ndarray, th: np.ndarray, swept: SweptCovers) -> np.ndarray:
        m = self._means
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        ex = (x[:, None] + c * m[None, :, 0] - s * m[None, :, 1]).ravel()
        ey = (y[:, None] + s * m[None, :, 0] + c * m[None, :, 1]).ravel()
        et = (th[:, None] + m[None, :, 2]).ravel()
        return self.poses_xyz_free(ex, ey, et).reshape(len(x), len(m))

    def motion_free(self, x: float, y: float, th: float, k: int, swept: SweptCovers) -> bool:
        return bool(self.motions_free(np.array([x]), np.array([y]), np.array([th]), swept)[0, k])
