"""ricl's trust-region Newton on a least-squares quadratic model of the measured costs V (3.9)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ricl.ocp import validate

from .result import LearningResult, budget


def _quadratic_basis(D: np.ndarray) -> np.ndarray:
    """Rows [1, d, upper-triangle of d d'] for displacements D (k, m)."""
    m = D.shape[1]
    iu = np.triu_indices(m)
    return np.hstack([np.ones((D.shape[0], 1)), D, (D[:, :, None] * D[:, None, :])[:, iu[0], iu[1]]])


def _trust_region_step(g: np.ndarray, H: np.ndarray, radius: float) -> np.ndarray:
    """argmin g'd + 1/2 d'Hd over |d| <= radius (eigen-decomposition and a scalar search)."""
    lam, U = np.linalg.eigh(H)
    gt = U.T @ g
    if lam.min() > 0:
        d = -gt / lam
        if np.linalg.norm(d) <= radius:
            return U @ d

    def norm(mu):
        return np.linalg.norm(gt / (lam + mu))

    lo = max(0.0, -lam.min()) + 1e-12
    hi = lo + np.linalg.norm(g) / radius + 1.0
    while norm(hi) > radius:
        hi *= 2
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if norm(mid) > radius else (lo, mid)
    return U @ (-gt / (lam + hi))


def quadratic_model(trial: Callable, theta0, trials: int, *, radius: float = 0.1,
                    local: float = 1.5) -> LearningResult:
    """Derivative-free trust-region Newton on a least-squares quadratic model of the measured costs.

    The first 1 + 2m + m(m-1)/2 runs sample theta0, theta0 +- radius e_i and the diagonal
    points; then every run minimises the current model within the trust radius Delta around the
    best point.  The model is refitted by least squares to the ceil(local n_coef) runs nearest the
    best point (the others weigh 1e-3), so that it stays local; Delta doubles when the model predicts well (ratio of
    actual to predicted decrease > 0.75 at the boundary) and halves when it predicts badly
    (< 0.25).  Failed runs (non-finite V) shrink Delta and are excluded from the fit.  The learner
    stops early, with a note, once Delta < 1e-9 radius.

    Parameters
    ----------
    trial : callable
        theta -> V (3.9) of one closed-loop run.
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    radius : float, optional
        Sampling step and initial trust radius, theta's units.
    local : float, optional
        The fit uses the ceil(local n_coef) runs nearest the best point.
    """
    theta = validate.vector("theta0", theta0)
    trials = budget(trials)
    delta = validate.positive("radius", radius)
    m = theta.size
    res = LearningResult()
    E = np.eye(m)
    design = [theta] + [theta + s * delta * E[i] for i in range(m) for s in (1, -1)]
    design += [theta + delta * (E[i] + E[j]) for i in range(m) for j in range(i + 1, m)]
    for th in design[:trials]:
        res.run_keep_best(trial, th)
    n_coef = 1 + m + m * (m + 1) // 2
    rng = np.random.default_rng(0)
    while len(res.V) < trials:
        if delta < 1e-9 * radius:   # further runs could not move theta by a meaningful amount
            res.notes.append(f"stopped after {len(res.V)} runs: the trust radius fell below 1e-9 of its start")
            break
        best = res.accepted[-1]
        tb, Vb = res.thetas[best], res.V[best]
        ok = [k for k in range(len(res.V)) if np.isfinite(res.V[k])]
        if not ok:
            res.notes.append("every run failed (non-finite V): no model can be fitted")
            break
        if len(ok) < n_coef:  # failed runs left too few points: sample closer to the best one
            delta *= 0.5
            res.run_keep_best(trial, tb + delta * rng.uniform(-1, 1, m))
            continue
        D = np.array([res.thetas[k] - tb for k in ok])
        A = _quadratic_basis(D)
        dist = np.linalg.norm(D, axis=1)
        k = min(len(dist), int(np.ceil(local * A.shape[1])))  # the fit is local: the k nearest runs
        w = np.where(dist <= np.sort(dist)[k - 1], 1.0, 1e-3)
        coef, *_ = np.linalg.lstsq(A * w[:, None], np.array([res.V[k] for k in ok]) * w, rcond=None)
        g = coef[1:1 + m]
        Hu = np.zeros((m, m))
        Hu[np.triu_indices(m)] = coef[1 + m:]
        H = Hu + Hu.T  # d'Hd/2 = sum_{i<=j} c_ij d_i d_j
        d = _trust_region_step(g, H, delta)
        pred = -(g @ d + 0.5 * d @ H @ d)
        Vn = res.V[res.run_keep_best(trial, tb + d)]
        if not np.isfinite(Vn):
            delta *= 0.5
            continue
        rho = (Vb - Vn) / pred if pred > 0 else -1.0
        if rho > 0.75 and np.linalg.norm(d) > 0.99 * delta:
            delta *= 2.0
        elif rho < 0.25:
            delta *= 0.5
    return res

