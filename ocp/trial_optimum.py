"""Ground truth theta* = argmin V(theta) (3.11) of a simulated closed loop with a known
environment.

V and its exact gradient (forward sensitivities of the same RK4 discretisation) come from the
caller; the minimum is found by a grid over a box (to pick the basins) followed by BFGS from
the best grid points and any extra starting points, and certified by the gradient norm there.  (A CasADi/IPOPT NLP
over the same RK4 chain reaches the same point, at the price of reverse-mode derivatives through
every chained step; see docs/deviations.md, "The ground truth θ*".)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import NumericalError


@dataclass
class Optimum:
    """The minimum :func:`minimise` found.

    Attributes
    ----------
    theta : (m,) ndarray
        The minimiser theta*, theta's units.
    V : float
        V(theta*) of (3.9).
    gradient_norm : float
        |dV/dtheta| at theta* (V per unit of theta).
    starts : int
        Local searches run.
    evaluations : int
        Closed-loop runs spent.
    spread : float, optional
        max |V(theta + h d) - V| / V over the stencil directions d (:func:`spread`, dimensionless).
    spread_step : float, optional
        That h, in theta's units.
    """

    theta: np.ndarray
    V: float
    gradient_norm: float
    starts: int
    evaluations: int
    spread: float = 0.0
    spread_step: float = 0.0


#: the step of :func:`spread`, as a fraction of the box diagonal (1.3e-5 m for chapter 3's box)
SPREAD_STEP = 1e-5


def stencil(m: int) -> np.ndarray:
    """Unit directions +-e_i and +-(e_i +- e_j)/sqrt(2), i < j (2 m^2 rows; the 8 compass points for m = 2).

    Parameters
    ----------
    m : int
        Dimension of theta, >= 1.
    """
    E = np.eye(m)
    rows = [s * E[i] for i in range(m) for s in (1.0, -1.0)]
    rows += [s * (E[i] + t * E[j]) / np.sqrt(2.0) for i in range(m) for j in range(i + 1, m)
             for s in (1.0, -1.0) for t in (1.0, -1.0)]
    return np.array(rows)


def spread(value: Callable[[np.ndarray], float], x, v: float, h: float) -> float:
    """max over the :func:`stencil` directions d of |V(x + h d) - v| / |v| (inf where a run fails;
    absolute where v = 0).

    Near a smooth minimum it is ~ h^2, near a kink ~ h; a value comparable to a gap tolerance
    means V* is fragile: a point that close to theta* already costs that much more (or less).

    Parameters
    ----------
    value : callable
        theta -> V (3.9) of one closed-loop run.
    x : (m,) ndarray
        The point, theta's units.
    v : float
        V at ``x``.
    h : float
        Step along each direction, theta's units.
    """
    vals = np.array([value(x + h * d) for d in stencil(np.size(x))])
    return float(np.max(np.where(np.isfinite(vals), np.abs(vals - v), np.inf)) / (abs(v) or 1.0))


def minimise(value: Callable[[np.ndarray], float], value_and_grad: Callable, lower, upper, *,
             grid: int = 7, starts: int = 3, gtol: float = 1e-8, extra_starts=(), progress=None) -> Optimum:
    """Minimum of V: ``grid`` points per axis over the box [lower, upper] pick the basins, then
    BFGS (unconstrained: the box only seeds the search) from the ``starts`` best grid points and
    from ``extra_starts`` (e.g. the learners' results, so that theta* is never worse than them).
    For a scalar theta, Brent's method (bracketed from each start, no gradients) replaces BFGS:
    about 3x fewer closed-loop runs; the gradient norm is then evaluated once at its minimum.
    :func:`spread` at SPREAD_STEP box diagonals (2 m^2 more runs) says how fragile V* is.

    Parameters
    ----------
    value : callable
        theta -> V (3.9).
    value_and_grad : callable
        theta -> (V, dV/dtheta).
    lower, upper : (m,) array_like
        The box that seeds the search, theta's units.
    grid : int, optional
        Grid points per axis.
    starts : int, optional
        Number of best grid points started from.
    gtol : float, optional
        BFGS's gradient tolerance.
    extra_starts : sequence of (m,) array_like, optional
        Further starting points.
    progress : callable, optional
        Called as ``progress(1)`` after each grid run (the grid has ``grid ** m`` of them).
    """
    from scipy.optimize import minimize, minimize_scalar

    lower, upper = np.atleast_1d(np.asarray(lower, float)), np.atleast_1d(np.asarray(upper, float))
    axes = [np.linspace(lo, hi, grid) for lo, hi in zip(lower, upper, strict=True)]
    pts = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1).T
    vals = np.empty(len(pts))
    for k, p in enumerate(pts):
        vals[k] = value(p)
        if progress:
            progress(1)
    vals[~np.isfinite(vals)] = np.inf
    order = np.argsort(vals)[:starts]
    if not np.isfinite(vals[order[0]]):
        raise NumericalError(f"V is not finite at any of the {len(pts)} ground-truth grid points in "
                             f"[{lower.tolist()}, {upper.tolist()}] (every closed-loop run failed)")

    def guarded_value(th):
        v = value(th)
        return v if np.isfinite(v) else 1e6

    def guarded(th):  # a run that leaves the workspace counts as a very high cost
        v, g = value_and_grad(th)
        return (v, g) if np.isfinite(v) and np.all(np.isfinite(g)) else (1e6, np.zeros_like(th))

    best_x, best_v, best_g, n_eval = pts[order[0]], float(vals[order[0]]), np.full(lower.size, np.nan), pts.shape[0]
    seeds = [pts[i] for i in order] + [np.atleast_1d(np.asarray(s, float)) for s in extra_starts]
    scale = 1e-3 * np.linalg.norm(upper - lower)
    done: list[np.ndarray] = []  # starts and solutions already explored
    for i, x0 in enumerate(seeds):
        if any(np.linalg.norm(x0 - d) < scale for d in done):
            # a start this close to one already explored leads to the same minimum, unless it is an
            # extra start already below the best (e.g. a learner's result 1 mm from a kink's minimum)
            if i < len(order):
                continue
            n_eval += 1
            if not guarded_value(x0) < best_v:
                continue
        if lower.size == 1:
            h = 0.5 * (upper - lower)[0] / max(grid - 1, 1)
            r = minimize_scalar(lambda th: guarded_value(np.array([th])), bracket=(x0[0] - h, x0[0] + h),
                                method="brent", options={"xtol": 1e-10, "maxiter": 200})
            x, fun, n_eval = np.atleast_1d(float(r.x)), float(r.fun), n_eval + r.nfev
            jac = None
        else:
            r = minimize(guarded, x0, jac=True, method="BFGS", options={"gtol": gtol, "maxiter": 200})
            x, fun, jac, n_eval = np.asarray(r.x), float(r.fun), np.asarray(r.jac), n_eval + r.nfev
        done += [x0, x]
        if np.isfinite(fun) and fun < best_v:
            best_x, best_v, best_g = x, fun, jac
    if best_g is None:   # Brent's minimum: its gradient, once
        best_g = guarded(best_x)[1]
    h = SPREAD_STEP * float(np.linalg.norm(upper - lower))
    return Optimum(best_x, best_v, float(np.linalg.norm(best_g)), len(done) // 2,
                   n_eval + 2 * lower.size**2, spread(value, best_x, best_v, h), h)
