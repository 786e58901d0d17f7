r"""Impedance adaptation by adaptive dynamic programming (sections 2.1.3 and 2.2): the learner.

The robot runs the environment under the exploration impedance f = -K0 xi + nu (Step 1) and
records what it can measure (:class:`AdpData`, formed by :func:`data_from_samples` from any loop
that integrates :func:`measurement_integrands`; ricl's simulated world is
:mod:`ricl.verify.adp_world`).  The learner (:func:`learn`) sees only those measurements, Q, R and
K0, never A or B, and runs the off-policy policy iteration (2.12)-(2.14):

.. math::

    \Theta_k = [\delta_\xi,\ -2 I_\xi (I_p \otimes K_k^T R) - 2 I_u (I_p \otimes R)],\quad
    \Xi_k = -I_\xi \operatorname{vec}(Q + K_k^T R K_k),\quad
    \Theta_k [\hat P_k; \operatorname{vec} K_{k+1}] = \Xi_k .

Here u = f, the measured interaction force, with f = -K xi as in (2.20).  The interval
integrals are extra ODE states integrated with the plant by the same RK4 step.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.simulate import Trace

ESTIMATORS = ("lstsq", "window", "overlap")


@dataclass(frozen=True)
class AdpSettings:
    """Settings of Steps 1-3 (defaults from section 2.3.1).

    Parameters
    ----------
    K0 : (q, p) array_like, optional
        Initial stabilising gain, f = -K0 xi [N per unit of xi]; default: unit damping and stiffness
        about x_d (the thesis's f0 translated to (2.4)/(2.5) as printed, docs/deviations.md).
    explore_time : float, optional
        Length of Step 1 [s]; ``None``: 2 s (section 2.3.1), or 2 (p(p+1)/2 + pq) intervals when
        (2.11) needs more (n > 1).
    interval : float, optional
        Length of one data interval [s].
    exploration_scale : float, optional
        Multiplies nu of 2.3.1 (dimensionless; 0 = no exploration).
    noise_std : float, optional
        Standard deviation of Gaussian measurement noise on x [m], x' [m/s] and f [N], sampled every dt.
    tol : float, optional
        Stop rule ||P_k - P_{k-1}||_F < tol.
    max_iter : int, optional
        Iteration cap.
    P0_scale : float, optional
        P_{-1} = P0_scale I for the first stop test (P0 = 10 I in 2.3.1).
    seed : int, optional
        Seed of the noise generator.
    dt : float, optional
        RK4 step and sensor sample period [s]; ``None`` picks min(1 ms, 0.05 / |lambda|_max)
        of the loop under K0 and under the LQR gain, rounded to divide ``interval``
        (a stiff environment needs it: C_E = 0.001 gives a 2000 1/s pole).
    estimator : {"lstsq", "window", "overlap"}, optional
        How the data of (2.13) are formed: "lstsq" (point samples at the interval
        ends, as printed) or "window": every interval end is replaced by the average over the
        ``window`` seconds that follow it, on both sides of the identity
        xibar(t_b)'P_hat - xibar(t_a)'P_hat = int_{t_a}^{t_b} (...) dt, which therefore stays
        exact while the endpoint measurement noise -- the dominant error of (2.12) under noise --
        is averaged over window/dt samples.  The last interval is shortened by ``window``.
        "overlap" (ricl's): as "window", with rows over spans of 2 intervals that start every half
        interval, so that each row's identity spans a larger change of xibar (the averaged endpoint
        noise weighs less against it) while the record still gives as many rows per second; the
        rows share samples, so the jackknife's spread (which assumes independent rows) is a lower
        bound there (benchmarks/bench_adp_noise.py measures bias and spread over seeds).
    window : float, optional
        Averaging length [s] of "window" and "overlap" (default interval / 2).
    """

    K0: np.ndarray | None = None
    explore_time: float | None = None
    interval: float = 0.1
    exploration_scale: float = 1.0
    noise_std: float = 0.0
    tol: float = 1e-10
    max_iter: int = 20
    P0_scale: float = 10.0
    seed: int = 0
    dt: float | None = None
    estimator: str = "lstsq"
    window: float | None = None

    def __post_init__(self):
        if self.dt is not None:
            object.__setattr__(self, "dt", validate.positive("adp.dt", self.dt))
        if self.explore_time is not None:
            object.__setattr__(self, "explore_time", validate.positive("adp.explore_time", self.explore_time))
        for name in ("interval", "tol", "P0_scale"):
            object.__setattr__(self, name, validate.positive(f"adp.{name}", getattr(self, name)))
        for name in ("exploration_scale", "noise_std"):
            object.__setattr__(self, name, validate.positive(f"adp.{name}", getattr(self, name), allow_zero=True))
        object.__setattr__(self, "max_iter", validate.integer("adp.max_iter", self.max_iter, 1))
        object.__setattr__(self, "seed", validate.integer("adp.seed", self.seed, 0))
        if self.window is not None:
            object.__setattr__(self, "window", validate.positive("adp.window", self.window))
            if self.window >= self.interval:
                raise InputError("adp.window", f"must be shorter than adp.interval = {self.interval:g} s")
        if self.estimator not in ESTIMATORS:
            raise InputError("adp.estimator", f"must be one of {', '.join(ESTIMATORS)}; got {self.estimator!r}")

    def steps(self, duration: float, field_name: str, dt: float) -> int:
        """Number of dt steps in ``duration``; refuses durations that are not multiples of dt."""
        k = duration / dt
        if round(k) < 1:
            raise InputError(f"adp.{field_name}, adp.dt", f"{duration:g} s is shorter than one step of dt = {dt:g} s; "
                                                          f"give adp.dt <= adp.{field_name}")
        if abs(k - round(k)) > 1e-6 * max(1.0, k):
            raise InputError(f"adp.{field_name}", f"must be a multiple of dt = {dt:g} s, got {duration}")
        return int(round(k))


@dataclass
class AdpData:
    """What the robot measured in Step 1 (2.13), one row per interval.

    Attributes
    ----------
    dxi : (l, p(p+1)/2) ndarray
        delta_xi of (2.13) (squared units of xi).
    Ixx : (l, p^2) ndarray
        I_xi of (2.13) (squared units of xi times s).
    Ixu : (l, p q) ndarray
        I_u of (2.13) (units of xi times N s).
    Iff : (l, q) ndarray
        int f_m,j^2 dt [N^2 s] (the force's energy, for the noise floor of the rank test).
    noise_std : float
        The sensor's noise level (as :class:`AdpSettings` states it).
    dt : float
        Sample period [s].
    interval : float
        Length of one data interval [s].
    trace : Trace, optional
        The exploration run the data came from, when recorded.
    """

    dxi: np.ndarray
    Ixx: np.ndarray
    Ixu: np.ndarray
    Iff: np.ndarray
    noise_std: float
    dt: float
    interval: float
    trace: Trace | None = None

    @property
    def l(self) -> int:
        return self.dxi.shape[0]


@dataclass
class AdpIteration:
    """One policy-iteration step: P_k evaluates K_k; K_{k+1} is the improved gain.

    Attributes
    ----------
    k : int
        Iteration index.
    K : (q, p) ndarray
        The gain K_k evaluated.
    P : (p, p) ndarray
        P_k of (2.12).
    K_next : (q, p) ndarray
        The improved gain K_{k+1}.
    cond : float
        Condition number of Theta_k, the least-squares matrix of (2.12).
    residual : float
        Relative residual of that least-squares fit.
    uncertain : bool, optional
        lambda_min(P_k) within 3 standard errors of 0.
    dP : float, optional
        ||P_k - P_{k-1}||_F.
    """

    k: int
    K: np.ndarray
    P: np.ndarray
    K_next: np.ndarray
    cond: float
    residual: float
    uncertain: bool = False
    dP: float = float("nan")


@dataclass
class AdpResult:
    """Outcome of :func:`learn`.

    Attributes
    ----------
    K : (q, p) ndarray
        Final gain.
    P : (p, p) ndarray
        Final P_k.
    converged : bool
        Stop rule met within max_iter, either ||P_k - P_k-1|| < tol
        (``diagnostics["stop_reason"] == "tolerance"``) or the change stopped decreasing below
        1e-6 ||P_k||, the accuracy floor of the data (``"stagnation"``).
    iterations : list of AdpIteration
        Every step.
    rank : dict
        The (2.11) test.
    diagnostics : dict
        The numbers behind ``warnings``.
    warnings : list of str
        Empty when the result is trustworthy.
    """

    K: np.ndarray
    P: np.ndarray
    converged: bool
    iterations: list[AdpIteration]
    rank: dict
    diagnostics: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


# -- Step 1: the measurements ---------------------------------------------------------------


def measurement_integrands(xi_m, f_m):
    """The integrands of (2.13) and of the force energy: [xi_m (x) xi_m, xi_m (x) f_m, f_m^2].

    Any loop that integrates these as extra ODE states can hand its trace to
    :func:`data_from_samples`.

    Parameters
    ----------
    xi_m : (p,) array_like or casadi.SX
        Measured xi.
    f_m : (q,) array_like or casadi.SX
        Measured force [N].
    """
    return ca.vertcat(ca.kron(xi_m, xi_m), ca.kron(xi_m, f_m), f_m * f_m)


def data_from_samples(xi_m: np.ndarray, cumulative: np.ndarray, per: int, q: int, settings: AdpSettings,
                      dt: float, trace: Trace | None = None) -> AdpData:
    """(2.13) from sampled measurements: xi_m (N+1, p) and the cumulative integrals of
    :func:`measurement_integrands` (N+1, p^2 + pq + q); one row per ``per`` samples.

    Parameters
    ----------
    xi_m : (N+1, p) ndarray
        Measured xi at every sample (units of xi).
    cumulative : (N+1, p^2 + p q + q) ndarray
        Running integrals of :func:`measurement_integrands` from the first sample.
    per : int
        Samples per interval.
    q : int
        Number of force components.
    settings : AdpSettings
        Its ``estimator`` and ``window`` shape the rows.
    dt : float
        Sample period [s].
    trace : Trace, optional
        The run, kept with the data.
    """
    p = xi_m.shape[1]
    n_steps = xi_m.shape[0] - 1
    iu = np.triu_indices(p)
    # every sample: [xibar_m, cumulative I_xi, I_u, int f^2] -- differences of these give (2.13)
    samples = np.hstack([(xi_m[:, :, None] * xi_m[:, None, :])[:, iu[0], iu[1]], cumulative])
    idx = np.arange(0, n_steps + 1, per)
    span = per
    if settings.estimator in ("window", "overlap"):
        width = settings.steps(settings.window or settings.interval / 2, "window", dt)
        if width < 1:
            raise InputError("adp.window", f"must be at least one step dt = {dt:g} s, got {settings.window}")
        samples = _moving_average(samples, width + 1)
        idx = np.minimum(idx, samples.shape[0] - 1)
    if settings.estimator == "overlap":   # spans of 2 intervals every half interval
        span = 2 * per
        idx = np.arange(0, samples.shape[0] - span, max(per // 2, 1))
        rows = samples[idx + span] - samples[idx]
    else:
        rows = np.diff(samples[idx], axis=0)
    c = p * (p + 1) // 2
    return AdpData(rows[:, :c], rows[:, c:c + p * p], rows[:, c + p * p:c + p * p + p * q],
                   rows[:, c + p * p + p * q:], settings.noise_std, dt, span * dt, trace)


def _moving_average(a: np.ndarray, width: int) -> np.ndarray:
    """Forward moving averages of ``width`` consecutive rows (len(a) - width + 1 rows)."""
    c = np.cumsum(np.vstack([np.zeros((1, a.shape[1])), a]), axis=0)
    return (c[width:] - c[:-width]) / width


# -- Step 2: the learner --------------------------------------------------------------------
def unknowns(p: int, q: int) -> int:
    """p(p+1)/2 + pq, the rank required by (2.11).

    Parameters
    ----------
    p : int
        Dimension of xi.
    q : int
        Dimension of f.
    """
    return p * (p + 1) // 2 + p * q


def rank_condition(data: AdpData, p: int, q: int) -> dict:
    """(2.11) with a noise-aware threshold.

    The columns of [I_xibar, I_u] are normalised; a singular value counts only if it exceeds
    3x an estimate of ||E||_F, the Frobenius norm of what measurement noise adds to the
    (normalised) matrix (Weyl: singular values move by at most ||E||_2).  Without noise the
    floor is the integration-accuracy one, 1e-9 sigma_max.

    Parameters
    ----------
    data : AdpData
        Measurements of Step 1.
    p : int
        Dimension of xi.
    q : int
        Dimension of f.
    """
    iu = np.triu_indices(p)
    cols_xx = iu[0] * p + iu[1]
    D = np.hstack([data.Ixx[:, cols_xx], data.Ixu])
    need = unknowns(p, q)
    norms = np.linalg.norm(D, axis=0)
    norms[norms == 0] = 1.0
    Dn = D / norms
    sv = np.linalg.svd(Dn, compute_uv=False)
    # RK4 at the automatic dt reproduces the integrals to ~1e-10 relative: below 1e-9 a singular
    # value cannot be told from integration error.
    floor = max(1e-9, max(Dn.shape) * np.finfo(float).eps) * (sv[0] if sv.size else 1.0)
    if data.noise_std > 0:
        # (noise is applied to every column, z included, which only makes the floor conservative)
        # per-entry std of int (a + n_a)(b + n_b) - int a b  ~  sig sqrt(dt) (||a|| + ||b||)
        # + sig^2 sqrt(dt T), plus the bias sig^2 T on squares (||a|| = sqrt(int a^2 dt)).
        sig, dt, T = data.noise_std, data.dt, data.interval
        rx = np.sqrt(np.abs(data.Ixx[:, np.arange(p) * (p + 1)]))
        rf = np.sqrt(np.abs(data.Iff))
        E_xx = sig * np.sqrt(dt) * (rx[:, iu[0]] + rx[:, iu[1]]) + sig**2 * (np.sqrt(dt * T) + T * (iu[0] == iu[1]))
        E_xu = sig * np.sqrt(dt) * (np.repeat(rx, q, axis=1) + np.tile(rf, p)) + sig**2 * np.sqrt(dt * T)
        E = np.hstack([E_xx, E_xu]) / norms
        floor = max(floor, 3.0 * float(np.linalg.norm(E)))
    rank = int(np.sum(sv > floor))
    return {"rank": rank, "required": need, "intervals": data.l,
            "sigma_min": float(sv[-1]) if sv.size else 0.0, "sigma_max": float(sv[0]) if sv.size else 0.0,
            "floor": float(floor), "holds": rank >= need}


@functools.cache
def _packing(p: int) -> tuple[np.ndarray, np.ndarray]:
    """The packing of P_hat in (2.14): the index in P_hat of each entry of P (p x p, symmetric) and its factor (1 on
    the diagonal, 1/2 off it: P_hat holds 2 P_ij), read-only."""
    iu = np.triu_indices(p)
    at = np.empty((p, p), dtype=np.intp)
    at[iu] = at[iu[1], iu[0]] = np.arange(iu[0].size)
    factor = np.where(np.eye(p, dtype=bool), 1.0, 0.5)
    at.flags.writeable = factor.flags.writeable = False
    return at, factor


def _unpack_P(x: np.ndarray, p: int) -> np.ndarray:
    """P from P_hat = [P11, 2P12, ..., 2P1p, P22, ...] of (2.14); ``x`` (c,) gives P (p, p), ``x`` (c, n) the n
    matrices of its columns (n, p, p)."""
    at, factor = _packing(p)
    return (x[at] if x.ndim == 1 else np.moveaxis(x[at], -1, 0)) * factor


class _Evaluator:
    """Builds Theta_k, Xi_k of (2.14) and solves (2.12); the only place the data enter."""

    def __init__(self, data: AdpData, Q: np.ndarray, R: np.ndarray, rows: np.ndarray | None = None):
        sel = slice(None) if rows is None else rows
        self.dxi, self.Ixx, self.Ixu = data.dxi[sel], data.Ixx[sel], data.Ixu[sel]
        self.Q, self.R = Q, R
        self.p, self.q = Q.shape[0], R.shape[0]
        self.IuR = -2.0 * self.Ixu @ np.kron(np.eye(self.p), R)

    def theta_xi(self, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, R = self.p, self.R
        Theta = np.hstack([self.dxi, -2.0 * self.Ixx @ np.kron(np.eye(p), K.T @ R) + self.IuR])
        Xi = -self.Ixx @ (self.Q + K.T @ R @ K).ravel(order="F")
        return Theta, Xi

    def solve(self, K: np.ndarray):
        Theta, Xi = self.theta_xi(K)
        sol, *_ = np.linalg.lstsq(Theta, Xi, rcond=None)
        c = self.p * (self.p + 1) // 2
        P = _unpack_P(sol[:c], self.p)
        K_next = sol[c:].reshape(self.q, self.p, order="F")
        return P, K_next, Theta, Xi, sol


def _min_eig_std(Theta, resid_vec, P, p) -> tuple[float, float]:
    """lambda_min(P) and its least-squares standard error (0 without redundant rows)."""
    lam, vecs = np.linalg.eigh(P)
    l, c = Theta.shape
    c_p = p * (p + 1) // 2
    if l <= c:
        return float(lam[0]), 0.0
    s2 = float(resid_vec @ resid_vec) / (l - c)
    cov = s2 * np.linalg.pinv(Theta.T @ Theta)[:c_p, :c_p]
    v = vecs[:, 0]
    iu = np.triu_indices(p)
    g = v[iu[0]] * v[iu[1]]
    return float(lam[0]), float(np.sqrt(max(g @ cov @ g, 0.0)))


def _iterate(ev: _Evaluator, K0, tol, max_iter, P0):
    """Steps 2-3; raises on a P_k that is not positive definite (trap: non-stabilising K_k).

    With noisy data, lambda_min(P_k) is compared with its least-squares standard error:
    below -3 std the iteration is refused, within +-3 std it goes on and the step is marked
    ``uncertain`` (a warning follows).
    """
    K, P_prev = K0, P0
    its = []
    for k in range(max_iter):
        P, K_next, Theta, Xi, sol = ev.solve(K)
        sv = np.linalg.svd(Theta, compute_uv=False)
        if sv[-1] <= 1e-12 * sv[0]:
            raise InputError(
                "adp", f"policy evaluation is singular (Theta_k loses rank: sigma_min / sigma_max = "
                f"{sv[-1] / sv[0]:.2g}) although the rank condition (2.11) holds: either the reference "
                "generator U has eigenvalues with lambda_i + lambda_j ~ 0 (e.g. U = 0 or an undamped "
                "oscillator: use a slightly damped U), or the data span more than 12 orders of magnitude "
                "(an initial state far larger than the exploration: scale it down or raise exploration_scale)",
            )
        r = Theta @ sol - Xi
        resid = float(np.linalg.norm(r) / max(np.linalg.norm(Xi), 1e-300))
        lam, std = _min_eig_std(Theta, r, P, ev.p)
        if lam <= -3.0 * std or (std == 0.0 and lam <= 0):
            raise InputError(
                "adp.K0", f"policy evaluation gave P_{k} with eigenvalue {lam:.3g} <= 0 (standard "
                f"error {std:.2g}): K_{k} does not stabilise the environment, or the data are too "
                "noisy to tell",
            )
        it = AdpIteration(k, K, P, K_next, float(sv[0] / sv[-1]), resid)
        it.uncertain = lam <= 3.0 * std
        it.dP = np.linalg.norm(P - P_prev)
        its.append(it)
        dP = it.dP
        if dP < tol:
            return its, "tolerance"
        # Kleinman's iteration decreases ||P_k - P_k-1|| (quadratically, once close); a change
        # that grows again while already below 1e-6 ||P_k|| is the data's accuracy floor
        if k >= 2 and dP >= its[-2].dP and dP <= 1e-6 * np.linalg.norm(P):
            return its, "stagnation"
        K, P_prev = K_next, P
    return its, "max_iter"


def learn(data: AdpData, Q, R, K0, settings: AdpSettings | None = None) -> AdpResult:
    """Steps 2-3: off-policy policy iteration (2.12)-(2.14) from measured data only.

    Parameters
    ----------
    data : AdpData
        Measurements of Step 1.
    Q : (p, p) array_like
        State weight of (2.10), symmetric PSD.
    R : (q, q) array_like
        Force weight of (2.10), symmetric PD.
    K0 : (q, p) array_like
        The gain used in Step 1 (the first policy evaluated) [N per unit of xi].
    settings : AdpSettings, optional
        Stop rule and estimator (default :class:`AdpSettings`).
    """
    settings = settings or AdpSettings()
    R = validate.positive_definite("weights.R", validate.square("weights.R", R))
    q = R.shape[0]
    Q = validate.positive_semidefinite("Q", validate.square("Q", Q))
    p = Q.shape[0]
    K0 = validate.matrix("adp.K0", K0, (q, p))
    rank = rank_condition(data, p, q)
    if not rank["holds"]:
        need, l = rank["required"], data.l
        if l < need:
            more = f"need at least {need} intervals, have {l}: explore_time >= {need * data.interval:.3g} s"
        else:
            more = (f"excitation is missing in {need - rank['rank']} direction(s) (smallest normalised "
                    f"singular value {rank['sigma_min']:.3g} vs noise floor {rank['floor']:.3g}): "
                    "raise exploration_scale or explore_time; a reference generator with repeated "
                    "eigenvalues (U = u I) keeps z on a line and can never meet (2.11): give U "
                    "distinct eigenvalues")
        raise InputError("adp", f"rank condition (2.11) fails: rank {rank['rank']} < {need}; {more}")
    ev = _Evaluator(data, Q, R)
    its, reason = _iterate(ev, K0, settings.tol, settings.max_iter, settings.P0_scale * np.eye(p))
    last = its[-1]
    result = AdpResult(last.K_next, last.P, reason != "max_iter", its, rank)
    result.diagnostics["stop_reason"] = reason
    _diagnose(result, data, Q, R, settings)
    return result


def jackknife(data: AdpData, Q, R, K) -> tuple[np.ndarray, int, int]:
    """Leave-one-interval-out gains of the last policy step (2.12) at K, in closed form.

    For each interval i the least-squares solution of (2.12) without row i is the full one
    corrected by the deleted row's residual r_i and leverage h_i (Theta = Q_T R_T, QR):
    x_(i) = x + R_T^-1 Q_T,i^T r_i / (1 - h_i), with h_i = ||Q_T,i||^2.  Policy iteration is
    Newton's method on (2.22), so re-iterating on the reduced data from K moves K_(i) only to second
    order in its distance from K: the one step stands for the re-fit.  Returns the (l - failed, q p)
    array of K_(i) (column-major, as ``K.ravel("F")``), the number ``failed`` of intervals whose
    removal gives a P_(i) that policy iteration would refuse (lambda_min(P_(i)) below -3 standard
    errors of the full fit's, or <= 0 without redundancy, as in :func:`_iterate`) and the number
    ``skipped`` of intervals that alone determine a direction of (2.12) (h_i = 1 to 1e-9: without
    them the step is undetermined, and no re-fit exists to compare).

    Parameters
    ----------
    data : AdpData
        Measurements of Step 1.
    Q, R : ndarray
        The weights of (2.10), as :func:`learn` takes them.
    K : (q, p) ndarray
        The final gain [N per unit of xi].
    """
    ev = _Evaluator(data, Q, R)
    Theta, Xi = ev.theta_xi(K)
    QT, RT = np.linalg.qr(Theta)
    x = np.linalg.solve(RT, QT.T @ Xi)
    r = Theta @ x - Xi
    h = np.sum(QT * QT, axis=1)
    ok = h < 1.0 - 1e-9
    X = x[:, None] + np.linalg.solve(RT, (QT[ok] * (r[ok] / (1.0 - h[ok]))[:, None]).T)   # (c, l - skipped)
    c = ev.p * (ev.p + 1) // 2
    _, std = _min_eig_std(Theta, r, _unpack_P(x[:c], ev.p), ev.p)
    lam = np.linalg.eigvalsh(_unpack_P(X[:c], ev.p))[:, 0]
    pd = lam > -3.0 * std if std > 0 else lam > 0
    return X[c:, pd].T, int(np.sum(~pd)), int(np.sum(~ok))


def _diagnose(result: AdpResult, data: AdpData, Q, R, settings: AdpSettings) -> None:
    """Numbers a user can trust the result by, and warnings when they say not to.

    residual : relative least-squares residual of the last (2.12) (noise-free data are
    consistent to ~1e-9);  cond : condition number of Theta;  jackknife : relative std of K
    over leave-one-interval-out re-fits (needs l > unknowns, see :func:`jackknife`).
    """
    p, q = Q.shape[0], R.shape[0]
    last = result.iterations[-1]
    d = result.diagnostics
    d["residual"], d["cond"] = last.residual, last.cond
    need, l = unknowns(p, q), data.l
    if l > need:
        Ks, failed, d["jackknife_skipped"] = jackknife(data, Q, R, last.K)
        d["jackknife_failed"] = failed
        if len(Ks) > 1:
            spread = np.sqrt((len(Ks) - 1) / len(Ks) * np.sum((Ks - Ks.mean(0)) ** 2, axis=0))
            d["jackknife"] = float(np.linalg.norm(spread) / max(np.linalg.norm(result.K), 1e-300))
        else:
            d["jackknife"] = None
    else:
        d["jackknife"], d["jackknife_failed"], d["jackknife_skipped"] = None, 0, 0
    w = result.warnings
    if not result.converged:
        its = result.iterations
        dP = np.linalg.norm(its[-1].P - its[-2].P) if len(its) > 1 else float("nan")
        nP = np.linalg.norm(its[-1].P)
        w.append(f"stop rule ||P_k - P_k-1|| < {settings.tol:g} not met in {settings.max_iter} iterations "
                 f"(last ||P_k - P_k-1|| = {dP:.2g} with ||P_k|| = {nP:.3g}, relative {dP / nP:.2g}; the "
                 "tolerance is absolute, as in 2.3.1)")
    if d["jackknife_failed"]:
        w.append(f"{d['jackknife_failed']} of {l} leave-one-interval-out re-fits gave a P_k that is "
                 "not positive definite: the data barely determine the gain")
    if d["jackknife"] is None and l <= need:
        w.append(f"no redundancy: {l} intervals for {need} unknowns, so noise cannot be detected; "
                 "collect more intervals")
    elif d["jackknife"] is not None and d["jackknife"] > 1e-3:
        w.append(f"gain uncertain: leave-one-interval-out re-fits spread by {100 * d['jackknife']:.3g} % "
                 "of ||K|| (measurement noise or inner-loop error); collect longer data")
    n_unc = sum(it.uncertain for it in result.iterations)
    d["uncertain_iterations"] = n_unc
    if n_unc:
        w.append(f"{n_unc} iteration(s) had a P_k whose smallest eigenvalue is within 3 standard "
                 "errors of 0: positive definiteness (a stabilising K_k) is not certain")
    if d["residual"] > 1e-6:
        w.append(f"data inconsistent with a linear time-invariant loop: relative least-squares "
                 f"residual {d['residual']:.3g} of (2.12)")
    if d["cond"] > 1e8:
        w.append(f"policy evaluation ill-conditioned: cond(Theta) = {d['cond']:.3g} (a reference "
                 "generator U that is very slow, very fast or has close real eigenvalues, or weak "
                 "excitation); errors in the data are amplified up to that factor")


