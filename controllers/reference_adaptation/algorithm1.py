r"""Algorithm 1 of section 3.2, the thesis's learner: the update (3.18)
theta^{j+1} = theta^j - sigma^j V(theta^j), gradient magnitudes from (3.23)/(3.24), the 2^m sign
trials of steps 3 and 5, and the sigma reset of 3.5.2."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .result import LearningResult, budget, finite

#: the sigma reset of 3.5.2, which gives no numbers (ricl's choice; docs/deviations.md has the sensitivity):
#: reset when |V^j - V^j-1| < RESET_THRESHOLD V^j, to sigma_k = s_k RESET_STEP / V(theta^0), a step of about
#: RESET_STEP V(theta^j) / V(theta^0) in theta's units
RESET_THRESHOLD = 0.1
RESET_STEP = 0.01


def algorithm1(trial: Callable, theta0, trials: int, *, probe: float = 0.05, eta: float = 1.0,
               reset_threshold: float = RESET_THRESHOLD, reset_step: float = RESET_STEP) -> LearningResult:
    """Algorithm 1 of section 3.2.3 with a budget of ``trials`` closed-loop runs.

    Step 1 runs theta^0 and theta^1 = theta^0 + probe (every component, so (3.23) is defined).
    Steps 2-5: |g_k| from (3.24); for each of the 2^m sign vectors s, sigma_k = eta s_k / (m |g_k|)
    (|1 - g sigma| = |1 - eta| < 1 when the signs are right, (3.21)-(3.22)); every candidate
    theta^j - sigma V(theta^j) is run and the one with the smallest V is accepted.  When
    |V^{j-1} - V^{j-2}| < reset_threshold V^{j-1}, sigma_k = s_k reset_step / V(theta^0) (3.5.2).

    Parameters
    ----------
    trial : callable
        theta -> V (3.9) of one closed-loop run.
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    probe : float, optional
        Step from theta^0 to theta^1 in every component, theta's units.
    eta : float, optional
        Rate scale in (0, 2).
    reset_threshold : float, optional
        Relative change of V below which sigma is reset.
    reset_step : float, optional
        The reset step, theta's units times V(theta^0).
    """
    theta = validate.vector("theta0", theta0)
    trials = budget(trials)
    eta = rate(eta)
    m = theta.size
    res = LearningResult()
    res.accepted.append(res.record(theta, trial(theta)))
    res.accepted.append(res.record(theta + probe, trial(theta + probe)))
    signs = list(itertools.product((1.0, -1.0), repeat=m))
    while len(res.V) + len(signs) <= trials:
        a, b = res.accepted[-2], res.accepted[-1]
        th_prev, th = res.thetas[a], res.thetas[b]
        dV = res.V[b] - res.V[a]
        dth = th - th_prev
        reset = abs(dV) < reset_threshold * abs(res.V[b]) or np.any(np.abs(dth) < 1e-12)
        g = np.abs(dV) / np.where(np.abs(dth) < 1e-12, np.inf, np.abs(dth))
        cands = []
        for s in signs:
            s = np.array(s)
            scale = max(abs(res.V[0]), np.finfo(float).tiny)
            sigma = s * reset_step / scale if reset else eta * s / (m * np.maximum(g, 1e-300))
            cand = th - sigma * res.V[b]
            cands.append(res.record(cand, trial(cand)))
        if reset:
            res.notes.append(f"iteration {len(res.accepted)}: sigma reset (|dV| = {abs(dV):.3g})")
        best = min(cands, key=lambda i: finite(res.V[i]))
        if not np.isfinite(res.V[best]):
            res.notes.append(f"iteration {len(res.accepted)}: every sign trial failed (non-finite V: the arm "
                             "left its workspace); Algorithm 1 cannot continue")
            break
        res.accepted.append(best)
    return res


def rate(eta) -> float:
    """Algorithm 1's rate scale eta, in (0, 2) so that |1 - g sigma| = |1 - eta| < 1 ((3.21)-(3.22)).

    Parameters
    ----------
    eta : float
        The rate scale.
    """
    eta = validate.number("eta", eta)
    if not 0 < eta < 2:
        raise InputError("eta", f"must be in (0, 2) so that |1 - g sigma| < 1, got {eta}")
    return eta

