r"""How a human moves: the motion law xi_p(t) of a zone's centre, read by the barriers (5.9), the fields (4.14)-(4.15),
the safety filter, the figures and the MuJoCo humans alike.

The thesis's humans walk at constant velocity (4.2.1, 4.4, 5.6): :class:`ConstantVelocity`, xi_p(t) = c + v t.  A
new motion law is one subclass of :class:`Motion`: its position and rate (velocity) at a time (a float, an array
of times, or a CasADi symbol), the numbers that define it, and the same law with those numbers read from a CasADi
vector (so that one compiled loop serves every placement of the zones, :func:`ricl.ocp.proxemics.parametric`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import validate


class Motion(ABC):
    """A zone centre's motion law xi_p(t) [m].

    ``position(t)`` and ``rate(t)`` (its derivative): for a float t a (2,) array, for an array of N times an (N, 2)
    array, for a CasADi symbol a CasADi 2-vector.  ``parameters()`` the numbers that define the law (``size`` of
    them), and ``symbolic(p)`` the same law with them read from the CasADi vector ``p``.
    """

    #: how many numbers :meth:`parameters` returns
    size: int

    @abstractmethod
    def position(self, t):
        """xi_p(t) [m]."""

    @abstractmethod
    def rate(self, t):
        """xi_p'(t) [m/s]."""

    @abstractmethod
    def parameters(self) -> np.ndarray:
        """The ``size`` numbers that define this motion (a compiled loop's run-time input)."""

    @abstractmethod
    def symbolic(self, p) -> Motion:
        """This law with its parameters read from the CasADi vector ``p`` (``size`` entries)."""

    def at_rest(self) -> bool:
        """Whether xi_p is constant (the region checks take the zones at rest)."""
        return False

    def affine(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(a, b) where this motion is xi_p(t) = a + b t exactly (then xi_p' = b), so that a caller evaluating many
        times may precompute; None (the default) for any other law."""
        return None

    @classmethod
    def states(cls, motions: Sequence[Motion]) -> Callable:
        """``t -> (positions, velocities)`` of ``motions`` (all of this class): (H, 2) each for a float t, (N, H, 2)
        for an array of N times (read-only: they may be the law's own arrays).  Subclasses may evaluate the group at
        once; this default asks each motion."""
        def evaluate(t):
            P = np.stack([np.asarray(m.position(t), float) for m in motions], axis=-2)
            V = np.stack([np.asarray(m.rate(t), float) for m in motions], axis=-2)
            return P, V
        return evaluate


def _times(t):
    """t as a float or an (N, 1) column (so that c + v t broadcasts to (N, 2)); a CasADi expression unchanged."""
    if isinstance(t, ca.SX | ca.MX | ca.DM):
        return t
    a = np.asarray(t, float)
    return float(a) if a.ndim == 0 else a[:, None]


@dataclass(frozen=True)
class ConstantVelocity(Motion):
    """xi_p(t) = ``center`` + ``velocity`` t (4.2.1).

    Parameters
    ----------
    center : array_like, shape (2,)
        The centre at t = 0 [m].
    velocity : array_like, shape (2,)
        The walking velocity [m/s].
    """

    center: np.ndarray
    velocity: np.ndarray
    size = 4

    @staticmethod
    def make(center, velocity=(0.0, 0.0), field: str = "humans.0") -> ConstantVelocity:
        return ConstantVelocity(validate.vector(f"{field}.center", center, 2),
                                validate.vector(f"{field}.velocity", velocity, 2))

    def _symbolic(self) -> bool:
        return not isinstance(self.center, np.ndarray)

    def position(self, t):
        if self._symbolic() or isinstance(t, ca.SX | ca.MX):
            c, v = (x if self._symbolic() else ca.DM(x) for x in (self.center, self.velocity))
            return c + v * t
        return self.center + self.velocity * _times(t)

    def rate(self, t):
        if self._symbolic() or isinstance(t, ca.SX | ca.MX):
            return self.velocity if self._symbolic() else ca.DM(self.velocity)
        a = np.asarray(t, float)
        return self.velocity.copy() if a.ndim == 0 else np.broadcast_to(self.velocity, (a.size, 2)).copy()

    def parameters(self) -> np.ndarray:
        return np.r_[self.center, self.velocity]

    def symbolic(self, p) -> ConstantVelocity:
        return ConstantVelocity(p[0:2], p[2:4])

    def at_rest(self) -> bool:
        return not self._symbolic() and not np.any(self.velocity)

    def affine(self) -> tuple[np.ndarray, np.ndarray]:
        return self.center, self.velocity

    @classmethod
    def states(cls, motions: Sequence[ConstantVelocity]) -> Callable:
        C = np.array([m.center for m in motions], float).reshape(-1, 2)
        V = np.array([m.velocity for m in motions], float).reshape(-1, 2)

        def evaluate(t):
            a = np.asarray(t, float)
            if a.ndim == 0:
                return C + V * float(a), V
            return C[None] + V[None] * a[:, None, None], np.broadcast_to(V, (a.size, *V.shape)).copy()
        return evaluate
