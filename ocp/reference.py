"""The reference exosystem (2.17): z' = U z, x_d = V z."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import validate
from .errors import InputError


@dataclass(frozen=True)
class Exosystem:
    """Desired-trajectory generator (2.17).

    Parameters
    ----------
    U : (m, m) generator matrix; must be Hurwitz for the interaction problem to be
        stabilisable (z is not affected by f, Remark 8).
    V : (n, m) output matrix, x_d = V z [m].
    z0 : (m,) initial state.
    """

    U: np.ndarray
    V: np.ndarray
    z0: np.ndarray

    def __post_init__(self):
        U = validate.square("reference.U", self.U)
        m = U.shape[0]
        V = validate.matrix("reference.V", self.V, (None, m))
        z0 = validate.vector("reference.z0", self.z0, m)
        for name, val in (("U", U), ("V", V), ("z0", z0)):
            object.__setattr__(self, name, val)

    @property
    def m(self) -> int:
        return self.U.shape[0]

    @property
    def n(self) -> int:
        return self.V.shape[0]

    def x_d(self, t) -> np.ndarray:
        """Desired trajectory x_d(t) = V expm(U t) z0, shape (len(t), n)."""
        from scipy.linalg import expm

        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.array([self.V @ expm(self.U * ti) @ self.z0 for ti in t])

    def check_hurwitz(self, field: str = "reference.U") -> None:
        """Refuse U with an eigenvalue of real part >= 0 (Remark 8 needs a stable exosystem)."""
        lam = np.linalg.eigvals(self.U)
        bad = lam[lam.real >= -1e-9]
        if bad.size:
            raise InputError(
                field,
                f"eigenvalue(s) {np.array2string(bad, precision=4)} have real part >= 0; z is not "
                "affected by f, so the interaction problem is not stabilisable and its cost is "
                "infinite. Use a slightly damped generator, e.g. U = -0.05 for a near-constant "
                "reference or [[-0.05, w], [-w, -0.05]] for a near-sinusoid",
            )


def decaying(x0, rate: float) -> Exosystem:
    """x_d(t) = x0 e^{-rate t} in every direction (m = n, U = -rate I, V = I).

    Parameters
    ----------
    x0 : array_like, shape (n,)
        Initial desired position [m].
    rate : float
        Decay rate [1/s], > 0.
    """
    x0 = validate.vector("reference.z0", x0)
    rate = validate.positive("reference.rate", rate)
    n = x0.size
    return Exosystem(-rate * np.eye(n), np.eye(n), x0)


def damped_sinusoid(amplitude: float, omega: float, decay: float) -> Exosystem:
    """Scalar x_d(t) = amplitude e^{-decay t} cos(omega t) (m = 2, n = 1).

    Parameters
    ----------
    amplitude : float
        Initial amplitude [m].
    omega : float
        Angular frequency [rad/s].
    decay : float
        Decay rate [1/s], >= 0.
    """
    omega = validate.positive("reference.omega", omega)
    decay = validate.positive("reference.decay", decay)
    U = np.array([[-decay, omega], [-omega, -decay]])
    return Exosystem(U, np.array([[1.0, 0.0]]), np.array([float(amplitude), 0.0]))
