"""A small Levenberg-Marquardt solver for the joint optimisation (18 unknowns, analytic Jacobian).

Hand-written rather than scipy.optimize.least_squares because importing scipy.optimize alone takes
about 0.4 s, most of `tensegrity-base pose`'s start-up budget (issue 18: 0.5 s), and the problem is
tiny and well scaled (metres, residuals divided by their sigmas). It answers like scipy's: an object
with `x`, `status` (> 0 converged, 0 = evaluation budget spent) and `message`.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class LmResult:
    x: np.ndarray
    status: int
    message: str
    cost: float
    nfev: int


def least_squares(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
                  jac: Callable[[np.ndarray], np.ndarray], xtol: float = 1e-10, ftol: float = 1e-10,
                  max_nfev: int = 60, **_ignored) -> LmResult:
    """Minimise 0.5 * |fun(x)|^2 from x0 (Levenberg-Marquardt with Marquardt's diagonal scaling)."""
    x = np.asarray(x0, dtype=float).copy()
    r = fun(x)
    if not np.all(np.isfinite(r)):
        raise ValueError("Residuals are not finite in the initial point.")
    cost = 0.5 * float(r @ r)
    lam, nfev = 1e-3, 1
    while nfev < max_nfev:
        J = jac(x)
        A = J.T @ J
        g = J.T @ r
        diag = np.maximum(np.diag(A), 1e-12)
        while nfev < max_nfev:
            try:
                step = np.linalg.solve(A + lam * np.diag(diag), -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            x_new = x + step
            r_new = fun(x_new)
            nfev += 1
            cost_new = 0.5 * float(r_new @ r_new) if np.all(np.isfinite(r_new)) else np.inf
            if cost_new < cost:
                small_step = np.linalg.norm(step) <= xtol * (xtol + np.linalg.norm(x))
                small_drop = cost - cost_new <= ftol * cost
                x, r, cost = x_new, r_new, cost_new
                lam = max(lam / 3.0, 1e-9)
                if small_step or small_drop:
                    return LmResult(x, 2 if small_step else 3, "converged", cost, nfev)
                break
            lam *= 4.0
            if lam > 1e12:
                return LmResult(x, 2, "converged (no further decrease)", cost, nfev)
        if float(np.max(np.abs(g))) < 1e-12:
            return LmResult(x, 1, "converged (gradient zero)", cost, nfev)
    return LmResult(x, 0, "the maximum number of function evaluations is exceeded", cost, nfev)
