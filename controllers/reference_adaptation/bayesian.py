"""Bayesian optimisation (efficient global optimisation) of the measured costs V (3.9): a star of
runs around theta0 and the Newton step it defines, then a Gaussian-process model of log V over a box
around theta0, expected improvement, and the model's minimum."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ricl.ocp import validate

from .result import BAYESIAN_MAX_TRIALS, LearningResult, budget


def _star_step(V: np.ndarray, radius: float) -> np.ndarray:
    """Newton step on the star V = [V(theta0), V(theta0 + r e_0), V(theta0 - r e_0), ...]: per component,
    the minimiser of the parabola through the three runs on its axis, clipped to +-r; +-r toward the
    lower run where the parabola is not convex; 0 on an axis with a failed run."""
    step = np.zeros((V.size - 1) // 2)
    for i in range(step.size):
        vp, vm = V[1 + 2 * i], V[2 + 2 * i]
        if not np.isfinite([V[0], vp, vm]).all():
            continue
        g, h = (vp - vm) / (2 * radius), (vp - 2 * V[0] + vm) / radius**2
        step[i] = np.clip(-g / h, -radius, radius) if h > 0 else (radius if vp < vm else -radius)
    return step


def bayesian(trial: Callable, theta0, trials: int, *, radius: float = 0.1, half_width: float | None = None,
             polish: int = 4, seed: int = 0, reach: float = 0.5) -> LearningResult:
    """Bayesian optimisation of the measured cost over the box theta0 +- half_width (default 4 radius).

    The first 1 + 2m runs are theta0 and theta0 +- radius e_i; the next is the Newton step those
    runs define (:func:`_star_step`, a separable quadratic model, as a trust-region method's first
    step: it finds the optimum of theta0's basin early when there is one).  Every later run refits a
    :class:`~ricl.controllers.kriging.Kriging` model of log V to all runs (a failed run, non-finite
    V, counts as the worst cost seen; the prior mean is that worst cost) and runs the point of
    largest expected improvement, the first of them (run 2m + 3) only within ``reach`` half-widths
    of the best run, since 2m + 2 runs say little about the far box; the last ``polish`` runs go to
    the minimum of the model's mean instead.  Both are found on 1280 seeded candidates (a scrambled
    Sobol set over the box and a cloud around the best run), the best five refined by L-BFGS-B
    within the box.

    Parameters
    ----------
    trial : callable
        theta -> V (3.9) of one closed-loop run.
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    radius : float, optional
        Step of the first probes, theta's units.
    half_width : float, optional
        Half-width of the search box, theta's units (default 4 radius).
    polish : int, optional
        Last runs spent at the model's minimum.
    seed : int, optional
        Seed of the candidate set.
    reach : float, optional
        The first expected-improvement run stays within this many half-widths of the best run.
    """
    from scipy.optimize import minimize
    from scipy.stats import qmc

    from . import kriging

    theta0 = validate.vector("theta0", theta0)
    trials = budget(trials, BAYESIAN_MAX_TRIALS)
    radius = validate.positive("radius", radius)
    half = validate.positive("half_width", 4.0 * radius if half_width is None else half_width)
    polish = validate.integer("polish", polish, 0)
    reach = validate.positive("reach", reach)
    m = theta0.size
    res = LearningResult()

    for u in ([np.zeros(m)] + [s * radius / half * e for e in np.eye(m) for s in (1.0, -1.0)])[:trials]:
        res.run_keep_best(trial, theta0 + half * u)
    if len(res.V) == 1 + 2 * m < trials:
        step = _star_step(np.array(res.V), radius)
        if np.min(np.linalg.norm(np.array(res.thetas) - (theta0 + step), axis=1)) > 1e-12 * radius:
            res.run_keep_best(trial, theta0 + step)   # (not a repeat of theta0 or of a star run)
    rng = np.random.default_rng(seed)
    sobol = 2.0 * qmc.Sobol(m, seed=rng).random(1024) - 1.0
    while len(res.V) < trials:
        U = (np.array(res.thetas) - theta0) / half
        V = np.array(res.V)
        ok = np.isfinite(V)
        if not ok.any():
            res.notes.append("every run failed (non-finite V): no model can be fitted")
            break
        y = np.log(np.where(ok, np.maximum(V, 1e-300), 1.0))
        y[~ok] = y[ok].max()
        model = kriging.Kriging(U, y, mean=y.max())
        best = int(np.argmin(np.where(ok, y, np.inf)))
        exploit = len(res.V) >= trials - polish

        def score(X, model=model, yb=y[best], exploit=exploit):
            mu, sd = model.predict(X)
            return mu if exploit else -kriging.expected_improvement(mu, sd, yb)

        lo, hi, space = -np.ones(m), np.ones(m), sobol
        if not exploit and len(res.V) == 2 + 2 * m:   # the first after the star and its step: stay near
            lo, hi = np.maximum(U[best] - reach, -1.0), np.minimum(U[best] + reach, 1.0)
            space = lo + (hi - lo) * (sobol + 1.0) / 2.0
        bounds = list(zip(lo, hi, strict=True))
        cands = np.clip(np.vstack([space, U[best] + 0.05 * rng.standard_normal((256, m))]), lo, hi)
        vals = score(cands)
        order = np.argsort(vals)[:5]
        u_next, f_next = cands[order[0]], vals[order[0]]
        for u in cands[order]:
            r = minimize(lambda x: score(x[None])[0], u, method="L-BFGS-B", bounds=bounds)
            if r.fun < f_next:
                u_next, f_next = r.x, r.fun
        if np.min(np.linalg.norm(U - u_next, axis=1)) < 1e-6:   # nothing new to learn there: perturb
            u_next = np.clip(u_next + 1e-3 * rng.standard_normal(m), -1.0, 1.0)
        res.run_keep_best(trial, theta0 + half * u_next)
    return res

