r"""Reference adaptation on an identified model: ricl's addition to section 3.2, not the thesis's.

Algorithm 1 and the learners of :mod:`ricl.controllers.reference_adaptation` see only the measured
cost V(theta) of (3.9).  A robot records more in each trial: the interaction force f (the control
law (3.34) uses it), its joint angles, velocities and torques.  This learner uses them, and never
reads the environment or the arm:

1. the records of every trial so far identify the environment's numbers and the arm's dynamic
   parameters (``model.identify``; for the 2-link arm, the trial model of ``ricl.verify.scenarios``
   fits the joint equation (3.2) by least squares);
2. the model, the same closed loop in the identified environment with the identified arm
   (``model.costs``), predicts V(theta); the next trial is its minimum (a 9^m grid, then
   Nelder-Mead, or Brent's method for a scalar theta, from the two best grid points) over the
   search box theta0 +- half_width at the first step, and over the trust region around the best
   trial after it (which starts as large, and may reach beyond the box);
3. a trial that gains less than a quarter of the predicted decrease halves the trust region (to
   half that step).  At the second such trial, or when the model proposes a parameter already
   run, the model has told what it can, and the remaining runs go to COBYQA on the measured cost,
   started at the best trial with radius ``polish_radius``.

A failed trial (V non-finite: the arm left its workspace) halves the trust region but does not
count as a model failure.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ricl.ocp import validate

from .cobyqa import cobyqa
from .result import BAYESIAN_MAX_TRIALS, LearningResult, budget, finite

#: predicted-to-actual decrease ratio below which a model step counts as a failure (trust-region rule)
ACCEPT = 0.25
#: model failures before the measured-cost polish takes over
FAILURES = 2
#: a proposal this close to a run (in radii) is that run: Nelder-Mead places the model's minimum to 1e-4
SAME = 1e-3
#: the model's V where its run fails (finite, so that Nelder-Mead's simplex tests stay defined)
FAILED = 1e300


def identified_model(measure: Callable, model, theta0, trials: int, *, radius: float = 0.1,
                     half_width: float | None = None, polish_radius: float | None = None,
                     grid: int = 9) -> LearningResult:
    """Learn theta in ``trials`` closed-loop runs (see the module docstring).

    Parameters
    ----------
    measure : callable
        theta -> a trial's record, with its cost ``V`` (3.9) and whatever ``model.identify`` reads.
    model : object
        Has ``identify(records) -> fitted`` (None: the runs identify nothing, and learning stops
        with a note) and ``costs(thetas, fitted) -> V`` for rows ``thetas`` (non-finite where a run
        would fail).
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    radius : float, optional
        The scale of theta [its units].
    half_width : float, optional
        The first step searches theta0 +- half_width [theta's units] (default 4 radius).
    polish_radius : float, optional
        The polish's first trust radius [theta's units] (default 0.1 radius).
    grid : int, optional
        Points per axis of the region the model is searched over at each step.
    """
    from scipy.optimize import minimize, minimize_scalar

    theta0 = validate.vector("theta0", theta0)
    trials = budget(trials, BAYESIAN_MAX_TRIALS)
    radius = validate.positive("radius", radius)
    half = validate.positive("half_width", 4.0 * radius if half_width is None else half_width)
    polish = validate.positive("polish_radius", 0.1 * radius if polish_radius is None else polish_radius)
    grid = validate.integer("grid", grid, 2)
    m = theta0.size
    res, records = LearningResult(), []

    def run(theta) -> int:
        rec = measure(theta)
        records.append(rec)
        i = res.record(theta, rec.V)
        if not res.accepted or finite(res.V[i]) < finite(res.V[res.accepted[-1]]):
            res.accepted.append(i)
        return i

    run(theta0)
    unit = np.stack(np.meshgrid(*[np.linspace(-1.0, 1.0, grid)] * m), axis=-1).reshape(-1, m)
    delta, failures, fitted = half, 0, None
    while len(res.V) < trials:
        b = res.accepted[-1]
        if not np.isfinite(res.V[b]):
            res.notes.append("every run failed (non-finite V): no trial to model")
            break
        fitted, n_fit = model.identify(records), len(records)
        if fitted is None:
            res.notes.append("the runs so far identify no model")
            break
        tb = res.thetas[b]
        if len(res.V) == 1:   # the first step searches the box; later ones the trust region, wherever it is
            lo, hi = theta0 - half, theta0 + half
        else:
            lo, hi = tb - delta, tb + delta

        def predicted(th, fitted=fitted):
            v = model.costs(th, fitted)
            return np.where(np.isfinite(v), v, FAILED)

        cands = lo + (hi - lo) * (unit + 1.0) / 2.0
        vals = predicted(cands)
        th_new, v_new = cands[np.argmin(vals)], float(np.min(vals))
        spacing, bounds = (hi - lo) / (grid - 1), list(zip(lo, hi, strict=True))
        for c in cands[np.argsort(vals)[:2]]:   # refined from the two best: Nelder-Mead, its first simplex one
            if m == 1:                          # grid cell; Brent's method on the cells either side for a scalar
                r = minimize_scalar(lambda t: predicted(np.array([[t]]))[0], method="bounded",
                                    bounds=(max(lo[0], c[0] - spacing[0]), min(hi[0], c[0] + spacing[0])),
                                    options={"xatol": 1e-4 * radius})
                r.x = np.atleast_1d(r.x)
            else:
                simplex = np.vstack([c, c + np.diag(np.where(c + spacing <= hi, spacing, -spacing))])
                r = minimize(lambda th: predicted(th[None])[0], c, method="Nelder-Mead", bounds=bounds,
                             options={"xatol": 1e-4 * radius, "fatol": 1e-7 * abs(v_new), "maxfev": 200,
                                      "initial_simplex": simplex})
            if r.fun < v_new:
                th_new, v_new = np.clip(r.x, lo, hi), float(r.fun)
        if np.min(np.linalg.norm(np.array(res.thetas) - th_new, axis=1)) < SAME * radius:
            failures, why = FAILURES, "the model's minimum had been run already"
        else:
            decrease = float(predicted(tb[None])[0]) - v_new
            i = run(th_new)
            if not np.isfinite(res.V[i]):
                delta = 0.5 * np.linalg.norm(th_new - tb)
            elif decrease <= 0 or (res.V[b] - res.V[i]) / decrease < ACCEPT:
                delta = 0.5 * np.linalg.norm(th_new - tb)
                failures += 1
                why = f"{failures} model steps gained < {ACCEPT:g} of their predicted decrease"
        if failures >= FAILURES and len(res.V) < trials:
            tb, Vb, start = res.thetas[res.accepted[-1]], res.V[res.accepted[-1]], len(res.V)

            def again(th, tb=tb, Vb=Vb):   # COBYQA's first evaluation is its start, already run
                if np.array_equal(np.asarray(th, float), tb):
                    return Vb
                return res.V[run(th)] if len(res.V) < trials else np.inf

            cobyqa(again, tb, trials - len(res.V) + 1, radius=polish)
            res.notes.append(f"runs {start + 1}-{len(res.V)}: COBYQA on the measured cost from the best run "
                             f"(radius {polish:.3g}): {why}")
            break
    if fitted is not None:
        res.notes.append(f"the model's last fit, from runs 1-{n_fit}: {fitted}")
    return res
