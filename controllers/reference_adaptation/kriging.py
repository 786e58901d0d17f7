r"""Gaussian-process regression (kriging) of a deterministic cost, for surrogate-based learners.

Model: :math:`y(u) = m_0 + Z(u)`, :math:`Z \sim GP(0, s^2 k)` with the Matern-5/2 kernel

.. math:: k(u, u') = (1 + \sqrt5 d + 5 d^2/3) e^{-\sqrt5 d},\quad d = \|(u - u')/\ell\|

and one length scale per input (ARD).  The prior mean :math:`m_0` is fixed by the caller (a
pessimistic choice, the worst cost seen, keeps unexplored regions from looking attractive by
default); :math:`s^2` has its closed-form maximum-likelihood value and :math:`\ell` maximises the
profiled likelihood (a log grid, then L-BFGS-B).  Inputs are expected in a unit box, shape (n, m).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize
from scipy.special import ndtr

NUGGET = 1e-8            # relative jitter on k(u, u): the costs are deterministic, this only keeps K invertible
LOG_ELL_BOUNDS = (-3.0, 3.0)


def matern52(A: np.ndarray, B: np.ndarray, ell: np.ndarray) -> np.ndarray:
    """Kernel matrix k(A_i, B_j) for A (n, m), B (p, m), length scales ell (m,).

    Parameters
    ----------
    A : (n, m) ndarray
        First points.
    B : (p, m) ndarray
        Second points.
    ell : (m,) ndarray
        Length scales, the points' units.
    """
    s = np.sqrt(5.0 * (((A[:, None, :] - B[None, :, :]) / ell) ** 2).sum(-1))
    return (1.0 + s + s * s / 3.0) * np.exp(-s)


class Kriging:
    """GP posterior of y at inputs U (n, m); ``predict(X) -> (mean, std)`` for X (p, m).

    Parameters
    ----------
    U : (n, m) ndarray
        Inputs.
    y : (n,) ndarray
        Observations.
    mean : float
        Prior mean.
    """

    def __init__(self, U: np.ndarray, y: np.ndarray, mean: float):
        self.U, self.y, self.mean = np.asarray(U, float), np.asarray(y, float), float(mean)
        m = self.U.shape[1]
        axis = np.linspace(-2.5, 2.5, 6)
        grid = np.array(np.meshgrid(*[axis] * m)).reshape(m, -1).T
        vals = [self._nll(g) for g in grid]
        start = grid[int(np.argmin(vals))]
        r = minimize(self._nll, start, method="L-BFGS-B", bounds=[LOG_ELL_BOUNDS] * m)
        self._fit(np.exp(r.x if r.fun < min(vals) else start))

    def _factor(self, ell: np.ndarray):
        K = matern52(self.U, self.U, ell) + NUGGET * np.eye(len(self.y))
        c = cho_factor(K, lower=True)
        alpha = cho_solve(c, self.y - self.mean)
        s2 = max(float((self.y - self.mean) @ alpha) / len(self.y), 1e-300)
        return c, alpha, s2

    def _nll(self, log_ell: np.ndarray) -> float:
        """Negative profiled log-likelihood (constants dropped)."""
        try:
            c, _, s2 = self._factor(np.exp(log_ell))
        except np.linalg.LinAlgError:
            return 1e10
        return 0.5 * len(self.y) * np.log(s2) + float(np.log(np.diag(c[0])).sum())

    def _fit(self, ell: np.ndarray) -> None:
        self.ell = ell
        self._c, self._alpha, self.s2 = self._factor(ell)

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = matern52(np.atleast_2d(X), self.U, self.ell)
        var = 1.0 - np.einsum("ij,ji->i", k, cho_solve(self._c, k.T))
        return self.mean + k @ self._alpha, np.sqrt(np.maximum(self.s2 * var, 1e-300))


def expected_improvement(mu: np.ndarray, sd: np.ndarray, best: float) -> np.ndarray:
    """E[max(best - y, 0)] for y ~ N(mu, sd^2) (Jones, Schonlau and Welch 1998).

    Parameters
    ----------
    mu : ndarray
        Posterior means.
    sd : ndarray
        Posterior standard deviations, >= 0.
    best : float
        Best value so far.
    """
    z = (best - mu) / sd
    return sd * (z * ndtr(z) + np.exp(-0.5 * z * z) / np.sqrt(2.0 * np.pi))
