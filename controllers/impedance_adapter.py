"""Impedance adaptation for a user's own robot loop: explore, learn, switch (Steps 1-3).

:class:`ImpedanceAdapter` is the discrete counterpart of :mod:`ricl.controllers.adp` for a real
loop: every call of :meth:`ImpedanceAdapter.step` takes the measured augmented state
xi = [x'; x; z] (or [x; z]) and the measured interaction force f, accumulates the interval
integrals (2.13) (trapezoidal in xi, the force held over each sample period), and returns the force the impedance model
prescribes, f = -K0 xi + nu(t) while exploring and f = -K xi once the gain is learned.
The learner never needs A or B.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.controllers.specs import input_limits
from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .adp import AdpData, AdpResult, AdpSettings, learn
from .exploration import exploration


class ImpedanceAdapter:
    """Online off-policy impedance adaptation.

    Parameters
    ----------
    Q : (p, p) PSD state weight of (2.18) (``InteractionProblem.Q``).
    R : (q, q) PD force weight.
    K0 : (q, p) stabilising initial gain, f = -K0 xi.
    explore_time : length of Step 1 [s] (2 s in 2.3.1).
    interval : data interval [s].
    exploration_scale : multiplies nu of 2.3.1 [dimensionless].
    noise_std : the sensor's noise std, in the measured signals' units (for the rank test).
    tol, max_iter, P0_scale : Steps 2-3: stop rule on ||P_k - P_k-1|| [P's units], iteration cap [-],
        P_-1 = P0_scale I (see :class:`ricl.controllers.adp.AdpSettings`).
    """

    def __init__(self, Q, R, K0, explore_time: float = 2.0, interval: float = 0.1,
                 exploration_scale: float = 1.0, noise_std: float = 0.0, tol: float = 1e-10,
                 max_iter: int = 20, P0_scale: float = 10.0):
        self.R = validate.positive_definite("R", validate.square("R", R))
        self.Q = validate.positive_semidefinite("Q", validate.square("Q", Q))
        self.p, self.q = self.Q.shape[0], self.R.shape[0]
        self.K0 = validate.matrix("K0", K0, (self.q, self.p))
        self.settings = AdpSettings(K0=self.K0, explore_time=explore_time, interval=interval,
                                    exploration_scale=exploration_scale, noise_std=noise_std, tol=tol,
                                    max_iter=max_iter, P0_scale=P0_scale)
        self.K = self.K0.copy()
        self.result: AdpResult | None = None
        self._rows: list[tuple] = []
        self._t0 = None
        self._prev = None
        self._acc = None
        self._dt = []
        self._tick = None   # the compiled tick (:func:`tick_function`), built at the first step
        #: the physical range of each measured input (|entry| at most this, in its units; ricl.controllers.specs)
        self.input_limits = input_limits(type(self).__name__)

    @property
    def learning(self) -> bool:
        """True while exploring (Step 1), False once the learned gain is in use."""
        return self.result is None

    def _bar(self, xi):
        iu = np.triu_indices(self.p)
        return np.outer(xi, xi)[iu]

    def step(self, t: float, xi, f, dt: float | None = None) -> np.ndarray:
        """One loop tick at time ``t`` [s] with measured ``xi`` (p,) and force ``f`` (q,).

        ``f`` is the interaction force that acted over the last sample period (in a
        zero-order-hold force loop: the force prescribed at the previous tick); it is ignored
        on the first call.  Returns the prescribed interaction force (q,).  ``dt`` is unused (the spacing of the
        calls is taken from ``t``) and accepted for the common ``step(t, measurement, dt)`` form.
        """
        p, q = self.p, self.q
        # one pass over the inputs (finite, their sizes, within their physical ranges): a glitch is refused by name
        # before it enters the learner's integrals
        bound = [float(self.input_limits.get("xi", np.inf))] * p + [float(self.input_limits.get("f", np.inf))] * q
        arg = validate.step_arguments(t, 1.0, (("xi", xi, p), ("f", f, q)), np.zeros(0), bound)
        t, xi, f = float(arg[0]), arg[2:2 + p], arg[2 + p:]
        if not self.learning:
            return -self.K @ xi
        if self._tick is None:
            from ricl.ocp.native import NativeFunction

            self._tick = NativeFunction(tick_function(self.K0, self.settings.exploration_scale))
        if self._t0 is None:   # a tick over h = 0 from xi itself: the integrals stay 0, the command is nu(0)'s
            self._t0, self._bar0 = t, self._bar(xi)
            self._acc = np.zeros(p * p + p * q + q)
            h, xp = 0.0, xi
        else:
            tp, xp = self._prev
            h = t - tp
            if not h > 0:
                raise InputError("t", f"must increase from call to call (the integrals (2.13) step by it); got {t} "
                                 f"after {tp}")
            self._dt.append(h)
        out = self._tick(np.concatenate([(h, t - self._t0), xi, xp, f, self._acc]))
        n = self._acc.size
        self._acc = out[:n]
        if h > 0:
            s = self.settings
            if t - self._t0 >= (len(self._rows) + 1) * s.interval - 1e-9:
                bar = self._bar(xi)
                acc = self._acc
                self._rows.append((bar - self._bar0, acc[:p * p].copy(), acc[p * p:p * p + p * q].copy(),
                                   acc[p * p + p * q:].copy()))
                self._bar0 = bar
                acc[:] = 0.0
            if t - self._t0 >= s.explore_time - 1e-9:
                self._learn()
                return -self.K @ xi
        self._prev = (t, xi)
        return out[n:]

    def _learn(self) -> None:
        cols = list(zip(*self._rows, strict=True))
        data = AdpData(*(np.array(c) for c in cols), noise_std=self.settings.noise_std,
                       dt=float(np.median(self._dt)), interval=self.settings.interval)
        self.result = learn(data, self.Q, self.R, self.K0, self.settings)
        self.K = self.result.K


def tick_function(K0: np.ndarray, scale: float) -> ca.Function:
    """One tick of :class:`ImpedanceAdapter` while it explores, one call: [h, tau, xi, xp, f, acc] -> [acc', f_cmd],
    the interval integrals (2.13) advanced over the sample period h by the trapezoid in xi (the force f held),
    acc = [int xi (x) xi; int xi (x) f; int f^2] (Kronecker products, as :class:`ricl.controllers.adp.AdpData`
    stores them), and the command f_cmd = -K0 xi + nu(tau) of Step 1 (nu of 2.3.1, tau the time since the start).

    Parameters
    ----------
    K0 : (q, p) ndarray
        The initial gain.
    scale : float
        The exploration's amplitude factor.
    """
    q, p = K0.shape
    h, tau = ca.SX.sym("h"), ca.SX.sym("tau")
    xi, xp, f = ca.SX.sym("xi", p), ca.SX.sym("xp", p), ca.SX.sym("f", q)
    acc = ca.SX.sym("acc", p * p + p * q + q)
    a, b = p * p, p * p + p * q
    new = ca.vertcat(acc[:a] + 0.5 * h * (ca.kron(xp, xp) + ca.kron(xi, xi)),
                     acc[a:b] + 0.5 * h * ca.kron(xp + xi, f), acc[b:] + h * f * f)
    command = -ca.mtimes(ca.DM(K0), xi) + exploration(tau, q, scale)
    return ca.Function("impedance_adaptation_tick", [ca.vertcat(h, tau, xi, xp, f, acc)], [ca.vertcat(new, command)])
