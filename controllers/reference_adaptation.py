r"""Reference adaptation (section 3.2): learn the trajectory parameter theta from measured trial
costs V(theta) of (3.9) only; the environment is never read.

``trial`` is any callable theta -> V (one closed-loop run of the robot).  Learners:

* ``"algorithm1"`` (default, thesis-faithful): Algorithm 1 with the update (3.18)
  theta^{j+1} = theta^j - sigma^j V(theta^j), gradient magnitudes from (3.23)/(3.24), the 2^m
  sign trials of steps 3 and 5, and the sigma reset of 3.5.2.
* ``"cobyqa"``: a derivative-free trust-region method on quadratic models of the measured
  costs (scipy's COBYQA, after Powell), which converges to a stationary point of V.
* ``"quadratic-model"``: ricl's trust-region Newton on a least-squares quadratic model.
* ``"bayesian"``: Bayesian optimisation (efficient global optimisation): a star of runs around
  theta0 and the Newton step it defines, then a Gaussian-process model of log V over a box around
  theta0, expected improvement, and the model's minimum; it looks beyond the basin of theta0,
  which the local learners cannot.

Every learner counts each closed-loop run as a trial and returns every run.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

LEARNERS = ("algorithm1", "quadratic-model", "cobyqa", "bayesian")
#: and the learner that also identifies the environment and the arm from the runs' records
#: (:mod:`ricl.controllers.identified_model`)
ALL_LEARNERS = (*LEARNERS, "identified-model")


@dataclass
class LearningResult:
    """Every trial (theta, V) in the order run; ``accepted`` indexes the iterates theta^j."""

    thetas: list = field(default_factory=list)
    V: list = field(default_factory=list)
    accepted: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def theta(self) -> np.ndarray:
        """The best parameter found (the last accepted iterate for Algorithm 1)."""
        return np.asarray(self.thetas[self.accepted[-1]])

    @property
    def V_final(self) -> float:
        return float(self.V[self.accepted[-1]])

    def record(self, theta, v) -> int:
        self.thetas.append(np.asarray(theta, float).copy())
        self.V.append(float(v))
        return len(self.V) - 1

    def run_keep_best(self, trial: Callable, theta) -> int:
        """Run and record one trial; accept it when it is the best so far (the model-based learners)."""
        i = self.record(theta, trial(theta))
        if not self.accepted or _finite(self.V[i]) < _finite(self.V[self.accepted[-1]]):
            self.accepted.append(i)
        return i


def algorithm1(trial: Callable, theta0, trials: int, *, probe: float = 0.05, eta: float = 1.0,
               reset_threshold: float = 1e-6, sigma_reset: float = 0.01) -> LearningResult:
    """Algorithm 1 of section 3.2.3 with a budget of ``trials`` closed-loop runs.

    Step 1 runs theta^0 and theta^1 = theta^0 + probe (every component, so (3.23) is defined).
    Steps 2-5: |g_k| from (3.24); for each of the 2^m sign vectors s, sigma_k = eta s_k / (m |g_k|)
    (|1 - g sigma| = |1 - eta| < 1 when the signs are right, (3.21)-(3.22)); every candidate
    theta^j - sigma V(theta^j) is run and the one with the smallest V is accepted.  When
    |V^{j-1} - V^{j-2}| < reset_threshold V^{j-1}, sigma_k = s_k sigma_reset (3.5.2).
    """
    theta = validate.vector("theta0", theta0)
    trials = _budget(trials)
    eta = _rate(eta)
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
            sigma = s * sigma_reset if reset else eta * s / (m * np.maximum(g, 1e-300))
            cand = th - sigma * res.V[b]
            cands.append(res.record(cand, trial(cand)))
        if reset:
            res.notes.append(f"iteration {len(res.accepted)}: sigma reset (|dV| = {abs(dV):.3g})")
        best = min(cands, key=lambda i: _finite(res.V[i]))
        if not np.isfinite(res.V[best]):
            res.notes.append(f"iteration {len(res.accepted)}: every sign trial failed (non-finite V: the arm "
                             "left its workspace); Algorithm 1 cannot continue")
            break
        res.accepted.append(best)
    return res


#: the most closed-loop runs one learning may take (each is a whole trial; the thesis uses 10-16)
MAX_TRIALS = 10_000
#: the Bayesian learner refits its kriging model to every run before each new one (O(n^3)); the
#: identified-model learner, which fits and searches its model after every run, has the same cap
BAYESIAN_MAX_TRIALS = 200


def _budget(trials, most: int = MAX_TRIALS) -> int:
    """The trials budget, an integer in [2, most]."""
    trials = validate.integer("trials", trials, 2)
    if trials > most:
        raise InputError("trials", f"expected at most {most} closed-loop runs for this learner, got {trials}")
    return trials


def _rate(eta) -> float:
    """Algorithm 1's rate scale eta, in (0, 2) so that |1 - g sigma| = |1 - eta| < 1 ((3.21)-(3.22))."""
    eta = validate.number("eta", eta)
    if not 0 < eta < 2:
        raise InputError("eta", f"must be in (0, 2) so that |1 - g sigma| < 1, got {eta}")
    return eta


def _finite(v: float) -> float:
    """Failed trials (non-finite V) rank last."""
    return v if np.isfinite(v) else np.inf


def cobyqa(trial: Callable, theta0, trials: int, *, radius: float = 0.1) -> LearningResult:
    """Derivative-free trust-region minimisation of the measured cost (scipy COBYQA).

    ``radius`` is the initial trust-region radius in theta's units; ``trials`` caps the runs.
    Every run is recorded; accepted iterates are the running best.
    """
    from scipy.optimize import minimize

    theta = validate.vector("theta0", theta0)
    trials = _budget(trials)
    radius = validate.positive("radius", radius)
    res = LearningResult()

    def f(th):
        i = res.run_keep_best(trial, th)
        return _finite(res.V[i]) if np.isfinite(res.V[i]) else 1e30

    minimize(f, theta, method="COBYQA", options={"maxfev": trials, "initial_tr_radius": radius})
    return res


def learn(name: str, trial: Callable, theta0, trials: int, **options) -> LearningResult:
    """Run learner ``name`` (one of LEARNERS)."""
    if name not in LEARNERS:
        raise InputError("learner", f"must be one of {', '.join(LEARNERS)}; got {name!r}")
    return {"algorithm1": algorithm1, "cobyqa": cobyqa, "quadratic-model": quadratic_model, "bayesian": bayesian}[name](
        trial, theta0, trials, **options)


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
    """
    theta = validate.vector("theta0", theta0)
    trials = _budget(trials)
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
    """
    from scipy.optimize import minimize
    from scipy.stats import qmc

    from . import kriging

    theta0 = validate.vector("theta0", theta0)
    trials = _budget(trials, BAYESIAN_MAX_TRIALS)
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


class ReferenceAdaptation:
    """A reference-adaptation learner (section 3.2) for a user's trials.

    ``run(trial)`` calls ``trial(theta) -> V`` (one closed-loop run of the robot, its measured
    cost (3.9)) at most ``trials`` times and returns the :class:`LearningResult`.  For
    ``"identified-model"``, ``trial(theta)`` returns the run's record instead (its ``V`` and the samples
    the model identifies from), and ``run`` also takes ``model=`` (see
    :func:`ricl.controllers.identified_model.identified_model`; for the arm, :class:`ricl.verify.ch3_model.TrialModel`).

    Parameters: ``learner`` (one of ALL_LEARNERS; "algorithm1" is the thesis's), ``theta0`` (the
    initial trajectory parameter), ``trials`` (closed-loop runs), and the learner's options:
    ``eta`` (Algorithm 1's rate scale, 0 < eta < 2), ``probe`` (its first step), ``radius`` (the
    model-based learners' initial trust radius, in theta's units; the Bayesian learner searches
    theta0 +- 4 radius, the identified-model learner's first step too), ``seed`` (the Bayesian
    learner's candidate sets).
    """

    def __init__(self, learner: str = "algorithm1", theta0=(0.2, 0.3), trials: int = 10, eta: float = 1.0,
                 probe: float = 0.05, radius: float = 0.1, seed: int = 0):
        if learner not in ALL_LEARNERS:
            raise InputError("learner", f"must be one of {', '.join(ALL_LEARNERS)}; got {learner!r}")
        self.learner, self.theta0 = learner, validate.vector("theta0", theta0)
        self.trials = _budget(trials, MAX_TRIALS if learner in ("algorithm1", "quadratic-model", "cobyqa")
                              else BAYESIAN_MAX_TRIALS)
        eta = _rate(eta)   # every option is checked, also those this learner leaves unused
        probe, radius = validate.positive("probe", probe), validate.positive("radius", radius)
        seed = validate.integer("seed", seed, 0)
        if learner == "algorithm1":
            self.options = {"eta": eta, "probe": probe}
        else:
            self.options = {"radius": radius, **({"seed": seed} if learner == "bayesian" else {})}

    def run(self, trial: Callable, *, model=None) -> LearningResult:
        if self.learner != "identified-model":
            return learn(self.learner, trial, self.theta0, self.trials, **self.options)
        if not (callable(getattr(model, "identify", None)) and callable(getattr(model, "costs", None))):
            raise InputError("model", "the identified-model learner needs model= with identify(records) (the numbers "
                             "the runs so far determine) and costs(thetas, fitted) (V predicted from them), e.g. "
                             f"verify.ch3_model.TrialModel(trial); got {model!r}")
        from .identified_model import identified_model

        return identified_model(trial, model, self.theta0, self.trials, **self.options)
