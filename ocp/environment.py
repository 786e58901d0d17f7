"""Linear environments of chapter 2, written once as CasADi expressions.

Mass-damping-stiffness (2.4):  M_E x'' + C_E x' + G_E x = -f
Damping-stiffness (2.5):       C_E x' + G_E x = -f

``f`` is the interaction force of (2.3); as printed, the environment is driven by ``-f``
(see docs/deviations.md, "the sign of f").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError

KINDS = ("mass-damping-stiffness", "damping-stiffness")


@dataclass(frozen=True)
class Environment:
    """An unknown linear environment of dimension ``n``.

    Parameters
    ----------
    kind : ``"mass-damping-stiffness"`` (2.4) or ``"damping-stiffness"`` (2.5).
    M : (n, n) mass matrix M_E [kg], symmetric positive definite; ``None`` for (2.5).
    C : (n, n) damping matrix C_E [N s/m]; nonsingular for (2.5).
    G : (n, n) stiffness matrix G_E [N/m].
    """

    kind: str
    C: np.ndarray
    G: np.ndarray
    M: np.ndarray | None = None
    _fn: ca.Function = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InputError("environment.kind", f"must be one of {', '.join(KINDS)}; got {self.kind!r}")
        C = validate.square("environment.C", self.C)
        n = C.shape[0]
        G = validate.square("environment.G", self.G, n)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "G", G)
        if self.kind == KINDS[0]:
            if self.M is None:
                raise InputError("environment.M", "required for a mass-damping-stiffness environment")
            M = validate.positive_definite("environment.M", validate.square("environment.M", self.M, n))
            object.__setattr__(self, "M", M)
        else:
            if self.M is not None:
                raise InputError("environment.M", "not allowed for a damping-stiffness environment")
            if abs(np.linalg.det(C)) < 1e-12 * max(1.0, np.abs(C).max()) ** n:
                raise InputError("environment.C", "must be nonsingular for a damping-stiffness environment")
        object.__setattr__(self, "_fn", self._build())

    @property
    def n(self) -> int:
        """Dimension of the interaction (number of Cartesian directions)."""
        return self.C.shape[0]

    @property
    def state_size(self) -> int:
        """2n for (2.4) (state [x'; x]), n for (2.5) (state x)."""
        return 2 * self.n if self.kind == KINDS[0] else self.n

    def _build(self) -> ca.Function:
        n = self.n
        f = ca.SX.sym("f", n)
        if self.kind == KINDS[0]:
            xdot, x = ca.SX.sym("xdot", n), ca.SX.sym("x", n)
            e = ca.vertcat(xdot, x)
            xddot = ca.solve(ca.DM(self.M), -ca.mtimes(ca.DM(self.C), xdot) - ca.mtimes(ca.DM(self.G), x) - f)
            rhs = ca.vertcat(xddot, xdot)
        else:
            e = ca.SX.sym("x", n)
            rhs = ca.solve(ca.DM(self.C), -ca.mtimes(ca.DM(self.G), e) - f)
        return ca.Function("environment", [e, f], [rhs], ["e", "f"], ["edot"])

    @property
    def dynamics(self) -> ca.Function:
        """CasADi Function ``(e, f) -> edot`` of (2.4)/(2.5); e = [x'; x] or x."""
        return self._fn
