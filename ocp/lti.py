r"""A user's own linear time-invariant plant, for the LQR ground truth and the ADP learner.

.. math:: \dot x = A x + B u,\qquad y = C x + D u,\qquad J = \int_0^\infty x^T Q x + u^T R u\,dt,
          \qquad u = -K x

:class:`LinearPlant` offers what :class:`ricl.ocp.interaction.InteractionProblem` offers the
chapter-2 machinery (A, B, Q, R, the dynamics and running cost as CasADi Functions, an initial state),
so :func:`ricl.ocp.riccati.solve_care` and the ADP learner of 2.2 (model-free policy iteration,
(2.12)-(2.14)) run on it unchanged: the learner sees only measured x, u and the interval integrals.

python-control's systems are converted only when given (:func:`matrices`): importing ricl does not
import python-control.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError
from .interaction import BuiltProblem


def is_control_system(obj) -> bool:
    """Whether ``obj`` is a python-control system (checked by its module; python-control not imported).

    Parameters
    ----------
    obj : object
        Any object; only its class's module is inspected.
    """
    return type(obj).__module__.split(".")[0] == "control"


def matrices(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of a python-control ``StateSpace`` or ``TransferFunction`` (converted by ``control.ss``).

    Refuses a discrete-time system (dt other than 0 or None): the Riccati equation here is (2.22), the
    continuous one.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A continuous-time python-control system (its units are the user's).
    """
    import control

    if not isinstance(sys, control.StateSpace):
        if not isinstance(sys, control.TransferFunction):
            raise InputError("sys", f"must be a control.StateSpace or control.TransferFunction; got "
                             f"{type(sys).__name__}")
        sys = control.ss(sys)
    if sys.dt not in (0, None):
        raise InputError("sys", f"is discrete-time (dt = {sys.dt}); ricl's LQR is continuous-time (2.22)")
    return tuple(np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))


def weight(name: str, value, n: int) -> np.ndarray:
    """A weight matrix n x n; a scalar stands for that multiple of I.

    Parameters
    ----------
    name : str
        The field name quoted in an error (e.g. ``"weights.Q"``).
    value : float or array_like
        A scalar (that multiple of I) or an (n, n) symmetric matrix.
    n : int
        The matrix size.
    """
    a = validate.numbers(name, value)
    return float(a) * np.eye(n) if a.ndim == 0 else validate.square(name, a, n)


@dataclass(frozen=True)
class LinearPlant(BuiltProblem):
    """x' = A x + B u (y = C x + D u) with the cost weights Q (PSD, p x p) and R (PD, q x q).

    Parameters
    ----------
    A : (p, p) array_like
        State matrix [1/s].
    B : (p, q) array_like
        Input matrix [state units per second per input unit].
    Q : float or (p, p) array_like
        State weight, symmetric PSD (a scalar is that multiple of I).
    R : float or (q, q) array_like
        Input weight, symmetric PD (a scalar is that multiple of I).
    C : (r, p) array_like, optional
        Output matrix: the output y = C x + D u is recorded as a signal.
    D : (r, q) array_like, optional
        Feed-through matrix (default 0).
    x0 : (p,) array_like, optional
        Initial state of a simulated run (default 0: the exploration signal excites the plant).
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    C: np.ndarray | None = None
    D: np.ndarray | None = None
    x0: np.ndarray | None = None
    _built: dict = field(init=False, repr=False, compare=False)
    #: the inputs an unstabilisable (A, B) comes from (:func:`ricl.ocp.riccati.solve_problem`), as ricl's files
    #: name them
    PLANT_FIELDS = "system.A, system.B"

    def __post_init__(self):
        A = validate.square("system.A", self.A)
        p = A.shape[0]
        B = validate.matrix("system.B", self.B, (p, None))
        q = B.shape[1]
        Q = validate.positive_semidefinite("weights.Q", weight("weights.Q", self.Q, p))
        R = validate.positive_definite("weights.R", weight("weights.R", self.R, q))
        C = None if self.C is None else validate.matrix("system.C", self.C, (None, p))
        D = None if self.D is None else validate.matrix("system.D", self.D, (None if C is None else C.shape[0], q))
        if D is not None and C is None:
            raise InputError("system.D", "needs C (the output y = C x + D u)")
        x0 = np.zeros(p) if self.x0 is None else validate.vector("system.x0", self.x0, p)
        for name, value in (("A", A), ("B", B), ("Q", Q), ("R", R), ("C", C), ("D", D), ("x0", x0)):
            object.__setattr__(self, name, value)
        xi, u = ca.SX.sym("x", p), ca.SX.sym("u", q)
        rhs = ca.mtimes(ca.DM(A), xi) + ca.mtimes(ca.DM(B), u)
        cost = ca.mtimes([xi.T, ca.DM(Q), xi]) + ca.mtimes([u.T, ca.DM(R), u])
        y = None if C is None else ca.mtimes(ca.DM(C), xi) + (0 if D is None else ca.mtimes(ca.DM(D), u))
        object.__setattr__(self, "_built", {
            "ode": ca.Function("lti", [xi, u], [rhs], ["xi", "f"], ["xidot"]),
            "cost": ca.Function("running_cost", [xi, u], [cost], ["xi", "f"], ["l"]),
            "y": y, "xi": xi, "u": u})

    @staticmethod
    def from_control(sys, Q, R, x0=None) -> LinearPlant:
        """The plant of a python-control ``StateSpace`` or ``TransferFunction``."""
        A, B, C, D = matrices(sys)
        return LinearPlant(A, B, Q, R, C, D, x0)

    @property
    def p(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def q(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    @property
    def noisy_states(self) -> int:
        """States a sensor measures with noise: all of them."""
        return self.p

    @property
    def state_names(self) -> list[str]:
        return [f"x{i}" for i in range(self.p)]

    @property
    def xi0(self) -> np.ndarray:
        return self.x0

    def outputs(self, xi, u) -> dict:
        """Signals of a run besides the input: the output y = C x + D u when C is given."""
        if self.C is None:
            return {}
        return {"y": ca.substitute(self._built["y"], ca.vertcat(self._built["xi"], self._built["u"]),
                                   ca.vertcat(xi, u))}

    def default_K0(self) -> np.ndarray:
        """K0 = 0 when A is Hurwitz (the open loop is stable); else no default exists."""
        worst = float(np.linalg.eigvals(self.A).real.max())
        if worst >= 0:
            raise InputError("adp.K0", f"A has an eigenvalue with Re = {worst:.4g} >= 0: give a stabilising K0 "
                             f"({self.q} x {self.p}, u = -K0 x)")
        return np.zeros((self.q, self.p))

    def closed_loop_env_eigenvalues(self, K) -> np.ndarray:
        """Eigenvalues of A - B K."""
        return np.linalg.eigvals(self.A - self.B @ K)
