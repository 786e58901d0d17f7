"""Ground truth theta* = argmin V(theta) (3.11) of a simulated closed loop with a known
environment.

V and its exact gradient (forward sensitivities of the same RK4 discretisation) come from the
caller; the minimum is found by a grid over a box (to pick the basin) followed by BFGS from
the best grid points, and certified by the gradient norm at the solution.  (A CasADi/IPOPT NLP
over the same RK4 chain reaches the same point but costs ~20 s per start because reverse-mode
derivatives of 4000 chained steps are ~10x a simulation; see docs/deviations.md.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class Optimum:
    theta: np.ndarray
    V: float
    gradient_norm: float
    starts: int
    evaluations: int


def minimise(value: Callable[[np.ndarray], float], value_and_grad: Callable, lower, upper, *,
             grid: int = 7, starts: int = 3, gtol: float = 1e-9) -> Optimum:
    """Global-in-the-box minimum of V: ``grid`` points per axis, BFGS from the ``starts`` best."""
    from scipy.optimize import minimize

    lower, upper = np.atleast_1d(np.asarray(lower, float)), np.atleast_1d(np.asarray(upper, float))
    axes = [np.linspace(lo, hi, grid) for lo, hi in zip(lower, upper, strict=True)]
    pts = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1).T
    vals = np.array([value(p) for p in pts])
    vals[~np.isfinite(vals)] = np.inf
    order = np.argsort(vals)[:starts]
    best, n_eval = None, pts.shape[0]
    for i in order:
        r = minimize(value_and_grad, pts[i], jac=True, method="BFGS", options={"gtol": gtol, "maxiter": 100})
        n_eval += r.nfev
        if np.isfinite(r.fun) and (best is None or r.fun < best.fun):
            best = r
    return Optimum(np.asarray(best.x), float(best.fun), float(np.linalg.norm(best.jac)), len(order), n_eval)
