"""COBYQA on the measured costs: scipy's derivative-free trust-region method on quadratic models
(after Powell), which converges to a stationary point of V (3.9)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ricl.ocp import validate

from .result import LearningResult, budget, finite


def cobyqa(trial: Callable, theta0, trials: int, *, radius: float = 0.1) -> LearningResult:
    """Derivative-free trust-region minimisation of the measured cost (scipy COBYQA).

    ``radius`` is the initial trust-region radius in theta's units; ``trials`` caps the runs.
    Every run is recorded; accepted iterates are the running best.

    Parameters
    ----------
    trial : callable
        theta -> V (3.9) of one closed-loop run.
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    radius : float, optional
        Initial trust-region radius, theta's units.
    """
    from scipy.optimize import minimize

    theta = validate.vector("theta0", theta0)
    trials = budget(trials)
    radius = validate.positive("radius", radius)
    res = LearningResult()

    def f(th):
        i = res.run_keep_best(trial, th)
        return finite(res.V[i]) if np.isfinite(res.V[i]) else 1e30

    minimize(f, theta, method="COBYQA", options={"maxfev": trials, "initial_tr_radius": radius})
    return res

