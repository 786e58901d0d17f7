r"""Adaptive neural dynamic control with actual-velocity constraints (section 5.4, (5.29)-(5.52)).

The velocity error e_z = z - z_c is kept inside the asymmetric barrier (5.29)-(5.32) while
RBF networks estimate M_1^{-1}(p) and P(p, z) = -M_1^{-1}(C_1 z + G_1 + F_1) (5.37)-(5.39):

.. math::
    \hat U = H(e_z) + \dot z_c - \{\hat W_P\}^T\bullet\{\Phi_P\} + \delta_P \;(5.47),\qquad
    \tau = (\{\hat W_M\}^T\bullet\{\Phi_M\} - \delta_M)^{-1}\hat U \;(5.40),

    \dot{\hat W}_{P,i} = \Lambda_i(\phi_P B_{1,i} - \beta_i \hat W_{P,i}),\quad
    \dot{\hat W}_{M,ij} = \Gamma_{ij}(\phi_M \tau_j B_{1,i} - \gamma_{ij}\hat W_{M,ij}) \;(5.52).

Readings (docs/deviations.md): Phi_M takes p and Phi_P takes (p, z) as in (5.38) ((5.52) swaps
them); delta_M's sign needs tau, so tau is computed first without it; the inverse in (5.40) is
guarded: with floor > 0 (default) the symmetric part of the estimate A of M_1^{-1} is raised to
at least floor I before solving (Property 4 bounds M_1^{-1} >= I / lambda_max(M_1), so a floor
below that bound leaves a correct estimate untouched); with floor = 0 a Tikhonov-regularised
solve, (A'A + mu I)^{-1} A' U_hat, which stays bounded but reverses the torque when A passes
through singularity.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from . import asymmetric_blf
from .discrete import DiscreteLaw
from .rbf import RBFLayer, gl_product
from .robust_dynamic import dynamic_inputs

#: the most RBF nodes per network element (the scenario's limit too): 2000 nodes are 12,000 weights in the step
MAX_NODES = 2000


def _nodes(value) -> int:
    """The RBF nodes per element, an integer in [1, :data:`MAX_NODES`] (a limit on the law's size)."""
    n = validate.integer("nodes", value, 1)
    if n > MAX_NODES:
        raise InputError("nodes", f"at most {MAX_NODES} RBF nodes per element (a limit on the law's size); got {n}")
    return n


@dataclass(frozen=True)
class NeuralGains:
    """L_ez (2,), c > 0 of (5.43), Gamma (M weights) and Lambda (P weights) as scalar gains, their
    leakages gamma, beta, robust gains s_M, s_P of (5.49), Tikhonov mu, RBF layers.

    Parameters
    ----------
    L_ez : (2,) ndarray
        Velocity-error gain of (5.43) [1/s].
    c : float
        The constant c > 0 of (5.43) [1/s].
    Gamma : float
        Adaptation gain of the M weights (5.51).
    Lambda : float
        Adaptation gain of the P weights (5.52).
    gamma, beta : float
        Leakages of (5.51), (5.52) [1/s].
    s_M, s_P : float
        Robust gains of (5.49).
    mu : float
        Tikhonov regularisation of the solve for tau.
    layer_M : RBFLayer
        Basis of the M network (inputs: the pose).
    layer_P : RBFLayer
        Basis of the P network (inputs: pose and velocities).
    floor : float, optional
        Eigenvalue floor of :func:`pd_guard`; 0 uses the Tikhonov solve.
    """

    L_ez: np.ndarray
    c: float
    Gamma: float
    Lambda: float
    gamma: float
    beta: float
    s_M: float
    s_P: float
    mu: float
    layer_M: RBFLayer
    layer_P: RBFLayer
    floor: float = 0.0

    @staticmethod
    def make(L_ez, c, Gamma, Lambda, gamma, beta, s_M, s_P, mu, nodes, low, high, seed, floor=0.0) -> NeuralGains:
        pos = validate.positive
        return NeuralGains(validate.vector("L_ez", L_ez, 2, broadcast=True),
                           pos("c", c), pos("Gamma", Gamma), pos("Lambda", Lambda), pos("gamma", gamma),
                           pos("beta", beta), pos("s_M", s_M, allow_zero=True), pos("s_P", s_P, allow_zero=True),
                           pos("mu", mu), RBFLayer.grid(n := _nodes(nodes), 3, low, high, seed),
                           RBFLayer.grid(n, 5, low, high, seed + 1), pos("floor", floor, allow_zero=True))


def pd_guard(A, floor: float):
    """A 2x2 with the eigenvalues of its symmetric part raised to at least ``floor`` and its skew
    part kept: x'Ax >= floor |x|^2, so the result is invertible with |inverse| <= 1/floor, and A
    is returned unchanged when its symmetric part is already >= floor I.

    Parameters
    ----------
    A : (2, 2) casadi.SX
        The matrix.
    floor : float
        Smallest eigenvalue of the symmetric part kept, > 0.
    """
    S, K = 0.5 * (A + A.T), 0.5 * (A - A.T)
    a, b, c = S[0, 0], S[0, 1], S[1, 1]
    m, r = 0.5 * (a + c), ca.sqrt(0.25 * (a - c) ** 2 + b**2)
    eye = ca.DM.eye(2)
    P_max = (S - (m - r) * eye) / (2 * ca.fmax(r, 1e-12))   # projector on the larger eigenvalue's vector
    raised = ca.fmax(floor - (m - r), 0) * (eye - P_max) + ca.fmax(floor - (m + r), 0) * P_max
    return S + raised + K


def basis(g: NeuralGains, p, z):
    """The networks' basis vectors (Phi_M(p), Phi_P(p, z)) of (5.38) (docs/deviations.md: which input each takes).

    Parameters
    ----------
    g : NeuralGains
        The gains (their two RBF layers).
    p : (3,) casadi.SX
        Pose [m, m, rad].
    z : (2,) casadi.SX
        Velocities [v [m/s], omega [rad/s]].
    """
    return g.layer_M.phi(p), g.layer_P.phi(ca.vertcat(p, z))


def law(g: NeuralGains, k_a, p, z, z_c, zc_dot, W_M, W_P, phi: tuple | None = None):
    """Returns (tau, W_M', W_P', B_1, V_2) for the 4 x n M-weights and 2 x n P-weights.

    Parameters
    ----------
    g : NeuralGains
        The gains.
    k_a : (2,) array_like
        Velocity limits [v_max [m/s], omega_max [rad/s]].
    p : (3,) casadi.SX
        Pose [m, m, rad].
    z : (2,) casadi.SX
        Velocities [v [m/s], omega [rad/s]].
    z_c : (2,) casadi.SX
        Kinematic command [m/s, rad/s].
    zc_dot : (2,) casadi.SX
        Its derivative [m/s^2, rad/s^2].
    W_M : (4, n) casadi.SX
        Weights of the M network.
    W_P : (2, n) casadi.SX
        Weights of the P network.
    phi : (casadi.SX, casadi.SX), optional
        The basis vectors (Phi_M(p), Phi_P(p, z)) of (5.38) where a caller evaluates them itself (the discrete step,
        once per step: p and z are held over it); default: evaluated here.
    """
    e_z = z - z_c
    k1, k2 = asymmetric_blf.bounds(k_a, z_c)
    k1d, k2d = -zc_dot, zc_dot
    B1, B2 = asymmetric_blf.derivative_terms(e_z, k1, k2, k1d, k2d)
    ci = ca.sqrt((k1d / k1) ** 2 + (k2d / k2) ** 2) + g.c
    H = -(ca.DM(g.L_ez) + ci) * e_z                                               # (5.43)
    phi_M, phi_P = basis(g, p, z) if phi is None else phi
    P_hat = ca.sum2(W_P * ca.repmat(phi_P.T, 2, 1))                               # {W_P}' . {Phi_P}
    b = B1.T
    delta_P = -ca.sign(b) * g.s_P
    U_hat = H + zc_dot - P_hat + delta_P                                          # (5.47)
    A0 = gl_product(W_M, ca.repmat(phi_M.T, 4, 1), (2, 2))

    def solve(A):
        if g.floor > 0:   # the estimate of M_1^-1 kept invertible: symmetric part >= floor I
            return ca.solve(pd_guard(A, g.floor), U_hat)
        return ca.solve(ca.mtimes(A.T, A) + g.mu * ca.DM.eye(2), ca.mtimes(A.T, U_hat))

    tau0 = solve(A0)
    delta_M = -ca.sign(ca.mtimes(b, tau0.T)) * g.s_M                              # (5.49), with tau0
    tau = solve(A0 - delta_M)                                                     # (5.40)
    # (5.52) with the constant gains folded in: Lambda (b phi' - beta W) = (Lambda b) phi' - (Lambda beta) W
    W_P_dot = ca.mtimes(g.Lambda * b, phi_P.T) - (g.Lambda * g.beta) * W_P
    coef = ca.vertcat(b[0] * tau[0], b[0] * tau[1], b[1] * tau[0], b[1] * tau[1])  # row-major ij
    W_M_dot = ca.mtimes(g.Gamma * coef, phi_M.T) - (g.Gamma * g.gamma) * W_M
    return tau, W_M_dot, W_P_dot, B1, asymmetric_blf.value(e_z, k1, k2)


def lyapunov(V2, sq_M, sq_P, Gamma, Lambda):
    """V3 of (5.51): V2 of (5.33) + 1/2 |W_P~|^2 / Lambda + 1/2 |W_M~|^2 / Gamma.

    Parameters
    ----------
    V2 : float, ndarray or casadi.SX
        The barrier Lyapunov function (5.33) of the velocity errors (per sample, or an expression).
    sq_M, sq_P : float, ndarray or casadi.SX
        Squared Frobenius norms of the weight errors W_hat_M - W_M* and W_hat_P - W_P*.
    Gamma, Lambda : float
        The adaptation gains of (5.52) for W_M and W_P.
    """
    return V2 + 0.5 * sq_P / Lambda + 0.5 * sq_M / Gamma


class NeuralDynamicController(DiscreteLaw):
    """The asymmetric-BLF adaptive neural dynamic controller (5.29)-(5.52) for a user's loop.

    ``step(t, pose, z, z_c, zc_dot, dt)`` returns tau (2,) from (5.40) and advances the network
    weights W_M (4 x nodes), W_P (2 x nodes) by one RK4 step over dt with the inputs held.
    The actual velocities must stay inside the barrier, |z_i| < k_a,i (Theorem 5's precondition);
    ``step`` refuses a z outside it.  z_c' must be the true derivative of the z_c given: feed a
    first-order-filtered command z_f' = omega_f (z_c - z_f) with that z_f' (as ``ch5-sim`` and the
    example do) rather than a differentiated kinematic law, whose derivative grows without bound
    where (5.17)'s least squares nears rank loss (docs/deviations.md).

    The defaults are those of 5.5.

    Parameters
    ----------
    k_a : actual-velocity limits of (5.28), [v, omega] in [m/s, rad/s]; default [0.15, 0.25].
    L_ez : gain of the velocity-error law (5.47) [1/s], a scalar or 2 x 2; default 11.
    c : c of (5.43) [1/s] (ricl's reading of the thesis's unused lambda = 2.7); default 2.7.
    Gamma : adaptation gain of the M-network weights (5.52) [dimensionless]; default 0.02.
    Lambda : adaptation gain of the P-network weights (5.52) [dimensionless]; default 0.02.
    gamma : leakage of the M-network weights (5.52) [dimensionless]; default 0.1.
    beta : leakage of the P-network weights (5.52) [dimensionless]; default 0.1.
    s_M : robust gain of (5.49) on the M-network [dimensionless]; default 0.01.
    s_P : robust gain of (5.49) on the P-network [dimensionless]; default 0.01.
    mu : Tikhonov regularisation of the solve for tau when floor = 0 [dimensionless]; default 1e-4.
    nodes : RBF nodes per network element [-]; default 250.
    low, high : corners of the box of the RBF centres [the networks' input units: m, rad, m/s, rad/s];
        default -10, 10.
    seed : seed of the centres and of the initial weights [-].
    init_scale : initial weights uniform on [0, init_scale] [dimensionless]; default 0.01.
    floor : lower bound kept on the symmetric part of the estimate of M_1^-1 [dimensionless], below
        1/lambda_max(M_1) = 0.5 for the robot of 5.5; default 0.3.
    """

    def __init__(self, k_a=(0.15, 0.25), L_ez=11.0, c: float = 2.7, Gamma: float = 0.02, Lambda: float = 0.02,
                 gamma: float = 0.1, beta: float = 0.1, s_M: float = 0.01, s_P: float = 0.01, mu: float = 1e-4,
                 nodes: int = 250, low: float = -10.0, high: float = 10.0, seed: int = 0, init_scale: float = 0.01,
                 floor: float = 0.3):
        self.k_a = validate.vector("k_a", k_a, 2)
        self._k_a = tuple(self.k_a.tolist())   # the barrier checked on every step, in scalar arithmetic
        self.gains = NeuralGains.make(L_ez, c, Gamma, Lambda, gamma, beta, s_M, s_P, mu, nodes, low, high,
                                      validate.integer("seed", seed, 0), floor)
        n = self.gains.layer_M.n
        pose, z, z_c, zc_dot = (ca.SX.sym(nm, 2 if nm != "pose" else 3) for nm in ("pose", "z", "z_c", "zc_dot"))

        phi = ca.SX.sym("phi_M", n), ca.SX.sym("phi_P", n)

        def rates(t, w):
            tau, WM_dot, WP_dot, _, V2 = law(self.gains, self.k_a, pose, z, z_c, zc_dot,
                                             ca.reshape(w[:4 * n], n, 4).T, ca.reshape(w[4 * n:], n, 2).T, phi)
            return tau, ca.vertcat(ca.vec(WM_dot.T), ca.vec(WP_dot.T)), {"V2": V2}

        rng = np.random.default_rng(validate.integer("seed", seed, 0))
        W0 = validate.positive("init_scale", init_scale, allow_zero=True) * rng.random(6 * n)
        # the law once as SX, called four times by an MX RK4 step: its C code appears once; the pose and velocities
        # are held over the step, so the 2 n Gaussians of the bases are evaluated once, not at each stage
        self._compile("neural_step", [pose, z, z_c, zc_dot], W0, rates, shared=True,
                      held=(ca.vertcat(*phi), ca.vertcat(*basis(self.gains, pose, z))))

    @property
    def W(self) -> np.ndarray:
        """The weights [vec(W_M'), vec(W_P')] (6 n,) of (5.52); :meth:`reset` puts back their seeded start."""
        return self.state

    def step(self, t: float, pose, z, z_c, zc_dot, dt: float = 1e-3) -> np.ndarray:
        from ricl.ocp.errors import InputError

        fields = dynamic_inputs(pose, z, z_c, zc_dot)
        arg = validate.step_arguments(t, dt, fields, self.state, self._bounds(fields))
        z = arg[5:7]
        if abs(arg[5]) >= self._k_a[0] or abs(arg[6]) >= self._k_a[1]:
            raise InputError("z", f"|z| = {np.abs(z).tolist()} is outside the velocity barrier k_a = "
                             f"{self.k_a.tolist()} (Theorem 5 needs |z_i| < k_a,i)")
        return self._advance(arg)
