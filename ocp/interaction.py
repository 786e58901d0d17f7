"""The augmented interaction problems of chapter 2.

Mass-damping-stiffness (2.16)-(2.19):  xi = [x'; x; z],  cost (2.15)
Damping-stiffness (2.25)-(2.27):       xi = [x; z],      cost (2.25)

``A``, ``B``, ``Q`` and ``R`` are obtained by differentiating the symbolic model and the
symbolic cost integrand, never typed by hand.  Gains follow f = -K xi (2.20)/(2.28).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import validate
from .environment import KINDS, Environment
from .errors import InputError
from .reference import Exosystem


@dataclass(frozen=True)
class Weights:
    """Weights of (2.15)/(2.25): Q1 on x' (mass-damping-stiffness only), Q2 on x - x_d, R on f.

    Parameters
    ----------
    Q2 : (n, n) array_like
        Weight on the tracking error x - x_d [1/m^2 in cost units], symmetric PSD.
    R : (n, n) array_like
        Weight on the interaction force f [1/N^2 in cost units], symmetric PD.
    Q1 : (n, n) array_like, optional
        Weight on the velocity x' [s^2/m^2 in cost units], symmetric PSD; mass-damping-stiffness
        environments only (``None`` for damping-stiffness ones).
    """

    Q2: np.ndarray
    R: np.ndarray
    Q1: np.ndarray | None = None


@dataclass(frozen=True)
class Impedance:
    """The robot's impedance, as the force it applies to the environment (-f in (2.4)/(2.5)).

    -f = -damping x' - stiffness (x) + feedforward x_d   (damping = 0 for (2.5)),
    with the feed-forward also given on the exosystem state, ``feedforward_z`` z = feedforward x_d.
    ``feedforward`` is ``None`` when x_d does not determine z (V without full column rank).

    Parameters
    ----------
    damping : (n, n) ndarray or None
        Damping of the robot's impedance [N s/m]; ``None`` for a damping-stiffness environment (2.5).
    stiffness : (n, n) ndarray
        Stiffness of the robot's impedance [N/m].
    feedforward_z : (n, m) ndarray
        Feed-forward gain on the exosystem state z [N per unit of z].
    feedforward : (n, n) ndarray or None
        Feed-forward gain on the desired position x_d [N/m]; ``None`` when x_d does not determine z.
    """

    damping: np.ndarray | None
    stiffness: np.ndarray
    feedforward_z: np.ndarray
    feedforward: np.ndarray | None

    def as_dict(self) -> dict:
        def lst(a):
            return None if a is None else np.asarray(a).tolist()

        return {
            "damping": lst(self.damping),
            "stiffness": lst(self.stiffness),
            "feedforward": lst(self.feedforward),
            "feedforward_z": lst(self.feedforward_z),
        }


class BuiltProblem:
    """The CasADi Functions a problem builds once into ``_built``: its dynamics ``ode`` ``(xi, f) -> xi'``
    ((2.19)/(2.27), or A x + B u) and its ``running_cost`` ``(xi, f) -> l`` ((2.15)/(2.25), or x'Qx + u'Ru)."""

    _built: dict

    @property
    def ode(self) -> ca.Function:
        return self._built["ode"]

    @property
    def running_cost(self) -> ca.Function:
        return self._built["cost"]

    #: the inputs an unstabilisable (A, B) comes from, as the user gives them
    PLANT_FIELDS = "A, B"

    def plant_fields(self, modes) -> str:
        """The fields to name for the unstabilisable modes of (A, B) (default :data:`PLANT_FIELDS`).

        Parameters
        ----------
        modes : list of complex
            The eigenvalues of A with Re >= 0 that the input does not affect.
        """
        return self.PLANT_FIELDS


@dataclass(frozen=True)
class InteractionProblem(BuiltProblem):
    """Environment + exosystem + weights, with A, B, Q, R derived symbolically.

    Parameters
    ----------
    environment : the (learner-unknown) environment.
    reference : the exosystem (2.17); ``reference.n`` must equal ``environment.n``.
    weights : Q1 (n, n) PSD, required for (2.4), absent or ignored for (2.5); Q2 (n, n) PSD;
        R (n, n) PD.
    x0, xdot0 : initial environment position [m] / velocity [m/s]; default x0 = V z0, 0.
    """

    environment: Environment
    reference: Exosystem
    weights: Weights
    x0: np.ndarray | None = None
    xdot0: np.ndarray | None = None
    _built: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        env, ref = self.environment, self.reference
        n = env.n
        if ref.n != n:
            raise InputError("reference.V", f"must have {n} rows (the environment dimension), got {ref.n}")
        ref.check_hurwitz()
        w = self.weights
        Q2 = validate.positive_semidefinite("weights.Q2", validate.square("weights.Q2", w.Q2, n))
        R = validate.positive_definite("weights.R", validate.square("weights.R", w.R, n))
        if self.mass:
            Q1 = validate.positive_semidefinite(
                "weights.Q1", validate.square("weights.Q1", 0.0 if w.Q1 is None else w.Q1, n)
            )
        else:
            Q1 = None
        object.__setattr__(self, "weights", Weights(Q2=Q2, R=R, Q1=Q1))
        x0 = ref.V @ ref.z0 if self.x0 is None else validate.vector("environment.x0", self.x0, n)
        object.__setattr__(self, "x0", x0)
        if self.mass:
            v0 = np.zeros(n) if self.xdot0 is None else validate.vector("environment.xdot0", self.xdot0, n)
        else:
            if self.xdot0 is not None:
                raise InputError("environment.xdot0", "not a state of a damping-stiffness environment")
            v0 = None
        object.__setattr__(self, "xdot0", v0)
        object.__setattr__(self, "_built", self._build())

    # -- structure -------------------------------------------------------------------------
    @property
    def mass(self) -> bool:
        return self.environment.kind == KINDS[0]

    @property
    def n(self) -> int:
        return self.environment.n

    @property
    def m(self) -> int:
        return self.reference.m

    @property
    def p(self) -> int:
        """State dimension of xi: 2n + m (2.16) or n + m."""
        return self.environment.state_size + self.m

    @property
    def q(self) -> int:
        """Input dimension (the interaction force f)."""
        return self.n

    @property
    def noisy_states(self) -> int:
        """The leading states a sensor measures with noise: the environment's (z is the robot's own)."""
        return self.environment.state_size

    def outputs(self, xi, f) -> dict:
        """Signals of a run besides the force: the desired position x_d = V z (2.17)."""
        return {"x_d": ca.mtimes(ca.DM(self.reference.V), xi[self.environment.state_size:])}

    @property
    def state_names(self) -> list[str]:
        n, m = self.n, self.m
        names = [f"x{i}" for i in range(n)] + [f"z{j}" for j in range(m)]
        return ([f"xdot{i}" for i in range(n)] + names) if self.mass else names

    @property
    def xi0(self) -> np.ndarray:
        """Initial augmented state."""
        parts = ([self.xdot0] if self.mass else []) + [self.x0, self.reference.z0]
        return np.concatenate(parts)

    def plant_fields(self, modes) -> str:
        """reference.U where an unstabilisable mode is one of U's (not Hurwitz, (2.17)); else the environment (a
        mode of the environment the force cannot move).

        Parameters
        ----------
        modes : list of complex
            The eigenvalues of A with Re >= 0 that the input does not affect.
        """
        eig_u = np.linalg.eigvals(np.asarray(self.reference.U, float))
        if any(np.min(np.abs(eig_u - m)) <= 1e-9 * max(1.0, abs(m)) for m in modes):
            return "reference.U"
        return "environment"

    def _build(self) -> dict:
        env, ref, w = self.environment, self.reference, self.weights
        n = self.n
        xi = ca.SX.sym("xi", self.p)
        f = ca.SX.sym("f", n)
        ne = env.state_size
        e, z = xi[:ne], xi[ne:]
        rhs = ca.vertcat(env.dynamics(e, f), ca.mtimes(ca.DM(ref.U), z))
        x = e[n:] if self.mass else e
        err = x - ca.mtimes(ca.DM(ref.V), z)
        cost = ca.mtimes([err.T, ca.DM(w.Q2), err]) + ca.mtimes([f.T, ca.DM(w.R), f])
        if self.mass:
            cost += ca.mtimes([e[:n].T, ca.DM(w.Q1), e[:n]])
        ode = ca.Function("interaction", [xi, f], [rhs], ["xi", "f"], ["xidot"])
        running_cost = ca.Function("running_cost", [xi, f], [cost], ["xi", "f"], ["l"])
        lin = ca.Function("AB", [xi, f], [ca.jacobian(rhs, xi), ca.jacobian(rhs, f)])
        hess = ca.Function(
            "QRN", [xi, f],
            [0.5 * ca.hessian(cost, xi)[0], 0.5 * ca.hessian(cost, f)[0], 0.5 * ca.jacobian(ca.gradient(cost, xi), f)],
        )
        zero_xi, zero_f = np.zeros(self.p), np.zeros(n)
        A, B = (np.array(M) for M in lin(zero_xi, zero_f))
        Q, R, N = (np.array(M) for M in hess(zero_xi, zero_f))
        if np.abs(N).max() > 0:  # (2.15) has no cross term; a nonzero one means a modelling bug
            raise AssertionError("unexpected cross term in the interaction cost")
        return {"ode": ode, "cost": running_cost, "A": A, "B": B, "Q": 0.5 * (Q + Q.T), "R": 0.5 * (R + R.T)}

    @property
    def A(self) -> np.ndarray:
        return self._built["A"]

    @property
    def B(self) -> np.ndarray:
        return self._built["B"]

    @property
    def Q(self) -> np.ndarray:
        return self._built["Q"]

    @property
    def R(self) -> np.ndarray:
        return self._built["R"]

    # -- gains -----------------------------------------------------------------------------
    def gain_from_impedance(self, damping, stiffness, feedforward_z) -> np.ndarray:
        """K such that f = -K xi realises -f = -damping x' - stiffness x + feedforward_z z."""
        n, m = self.n, self.m
        blocks = []
        if self.mass:
            blocks.append(-validate.square("damping", damping, n))
        blocks.append(-validate.square("stiffness", stiffness, n))
        blocks.append(validate.matrix("feedforward_z", feedforward_z, (n, m)))
        return np.hstack(blocks)

    def default_K0(self) -> np.ndarray:
        """Unit damping and stiffness about x_d: -f = -x' - (x - x_d) (the thesis's f0, translated)."""
        V = self.reference.V
        return self.gain_from_impedance(np.eye(self.n), np.eye(self.n), V)

    def impedance(self, K) -> Impedance:
        """Physical impedance of f = -K xi (2.24)/(2.32), with the B factor kept (see deviations)."""
        n, m = self.n, self.m
        K = validate.matrix("K", K, (n, self.p))
        off = n if self.mass else 0
        damping = -K[:, :n] if self.mass else None
        stiffness = -K[:, off:off + n]
        ff_z = K[:, off + n:]
        V = self.reference.V
        ff = ff_z @ np.linalg.pinv(V) if np.linalg.matrix_rank(V) == m else None
        return Impedance(damping, stiffness, ff_z, ff)

    def closed_loop_env_eigenvalues(self, K) -> np.ndarray:
        """Eigenvalues of the environment block of A - B K (z is uncontrollable and excluded)."""
        ne = self.environment.state_size
        Acl = self.A - self.B @ K
        return np.linalg.eigvals(Acl[:ne, :ne])
