r"""Adaptive impedance control in Cartesian space (section 3.3, (3.25)-(3.35)).

Target impedance (3.7): M_D x'' + C_D x' + G_D (x - x_r) = f.  With K_C = M_D^{-1} C_D,
K_G = M_D^{-1} G_D, K_F = M_D^{-1} and positive definite Lambda, Gamma with
Lambda + Gamma = K_C, Lambda Gamma = K_G:

.. math::
    \dot x_l = K_G x_r + K_F f - \Lambda x_l \;(3.26),\quad x_v = -\Gamma x + x_l \;(3.32),\quad
    z = \dot x - x_v \;(3.33),

    u = -f - K z + Y(\dot x_v, x_v, \dot q, q)\hat\Psi \;(3.34),\quad
    \dot{\hat\Psi} = -\Gamma_\Psi^{-1} Y^T z \;(3.35).

The thesis writes Gamma for both the factor of (3.26) and the adaptation gain of (3.35);
here they are ``Gamma`` and ``Gamma_psi``.  With W of (3.36), W' = -z^T K z (3.42).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .discrete import DiscreteLaw, estimate_bounds


@dataclass(frozen=True)
class ImpedanceGains:
    """Target impedance M_D, C_D, G_D [kg, N s/m, N/m], its factors Lambda, Gamma (3.26), the
    feedback K (3.34) and the adaptation gain Gamma_psi (3.35).

    Parameters
    ----------
    M_D : (n, n) ndarray
        Target inertia [kg], SPD.
    C_D : (n, n) ndarray
        Target damping [N s/m], SPD.
    G_D : (n, n) ndarray
        Target stiffness [N/m], SPD.
    K : (n, n) ndarray
        Feedback gain of (3.34) [N s/m], SPD.
    Gamma_psi : (n_psi, n_psi) ndarray
        Adaptation gain of (3.35), SPD.
    Lambda, Gamma : (n, n) ndarray
        Factors of (3.26) [1/s].
    """

    M_D: np.ndarray
    C_D: np.ndarray
    G_D: np.ndarray
    K: np.ndarray
    Gamma_psi: np.ndarray
    Lambda: np.ndarray
    Gamma: np.ndarray

    @property
    def K_C(self):
        return np.linalg.solve(self.M_D, self.C_D)

    @property
    def K_G(self):
        return np.linalg.solve(self.M_D, self.G_D)

    @property
    def K_F(self):
        return np.linalg.inv(self.M_D)


def factorise(K_C: np.ndarray, K_G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positive definite Lambda, Gamma with Lambda + Gamma = K_C, Lambda Gamma = K_G (3.26).

    Solved mode by mode when K_C, K_G are symmetric and commute (a common orthonormal eigenbasis):
    lambda, gamma are the roots of s^2 - k_c s + k_g, Lambda takes the smaller.  Refuses, naming
    the mode, when k_c^2 < 4 k_g (complex roots: an under-damped target impedance) or a root <= 0.

    Parameters
    ----------
    K_C : (n, n) ndarray
        M_D^-1 C_D [1/s].
    K_G : (n, n) ndarray
        M_D^-1 G_D [1/s^2].
    """
    K_C = validate.symmetric("K_C = M_D^-1 C_D", K_C)
    K_G = validate.symmetric("K_G = M_D^-1 G_D", K_G)
    if np.abs(K_C @ K_G - K_G @ K_C).max() > 1e-9 * max(1.0, np.abs(K_C).max() * np.abs(K_G).max()):
        raise InputError("M_D, C_D, G_D", "K_C = M_D^-1 C_D and K_G = M_D^-1 G_D do not commute: no symmetric "
                                          "factorisation Lambda, Gamma of (3.26)")
    _, S = np.linalg.eigh(K_C + np.pi * K_G)
    kc, kg = np.diag(S.T @ K_C @ S), np.diag(S.T @ K_G @ S)
    disc = kc**2 - 4 * kg
    with np.errstate(all="ignore"):   # k_c^2 >= 4 k_g judged as k_c / sqrt(k_g) >= 2: free of the scale
        ratio = np.where(kg > 0, kc / np.sqrt(np.abs(kg)), np.inf)
    bad = np.where((ratio < 2 * (1 - 1e-12)) | (kc <= 0) | (kg <= 0))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError("M_D, C_D, G_D", f"Lambda + Gamma = K_C, Lambda Gamma = K_G has no positive definite "
                         f"solution: mode {i} has k_c = {kc[i]:.4g}, k_g = {kg[i]:.4g}, needs k_c^2 >= 4 k_g > 0 "
                         "(raise C_D or lower G_D)")
    root = np.sqrt(np.maximum(disc, 0.0))
    lam, gam = (kc - root) / 2, (kc + root) / 2
    return S @ np.diag(lam) @ S.T, S @ np.diag(gam) @ S.T


def gains(M_D, C_D, G_D, K, Gamma_psi, Lambda=None, Gamma=None, n_psi: int = 5) -> ImpedanceGains:
    """Validated :class:`ImpedanceGains`; Lambda, Gamma from :func:`factorise` unless given
    (given ones are checked against (3.26)).

    Parameters
    ----------
    M_D, C_D, G_D : float or (n, n) array_like
        Target inertia [kg], damping [N s/m] and stiffness [N/m] (a scalar is that multiple of I).
    K : float or (n, n) array_like
        Feedback gain of (3.34) [N s/m].
    Gamma_psi : float or (n_psi, n_psi) array_like
        Adaptation gain of (3.35).
    Lambda, Gamma : (n, n) array_like, optional
        Factors of (3.26) [1/s]; default from :func:`factorise`.
    n_psi : int, optional
        Number of arm parameters.
    """
    M_D = validate.positive_definite("M_D", validate.square("M_D", M_D, 2))
    C_D = validate.positive_definite("C_D", validate.square("C_D", C_D, 2))
    G_D = validate.positive_definite("G_D", validate.square("G_D", G_D, 2))
    K = validate.positive_definite("K", validate.square("K", K, 2))
    Gp = validate.positive_definite("Gamma_psi", validate.square("Gamma_psi", Gamma_psi, n_psi))
    K_C, K_G = np.linalg.solve(M_D, C_D), np.linalg.solve(M_D, G_D)
    if Lambda is None and Gamma is None:
        Lam, Gam = factorise(K_C, K_G)
    else:
        Lam = validate.positive_definite("Lambda", validate.square("Lambda", Lambda, 2))
        Gam = validate.positive_definite("Gamma", validate.square("Gamma", Gamma, 2))
        err = max(np.abs(Lam + Gam - K_C).max(), np.abs(Lam @ Gam - K_G).max())
        if err > 1e-9 * max(1.0, np.abs(K_G).max()):
            raise InputError("Lambda, Gamma", f"violate Lambda + Gamma = K_C, Lambda Gamma = K_G (3.26) by {err:.3g}")
    return ImpedanceGains(M_D, C_D, G_D, K, Gp, Lam, Gam)


def law(g: ImpedanceGains, regressor: ca.Function, q, qd, x, xd, x_r, f, x_l, psi_hat):
    """Symbolic (3.26), (3.32)-(3.35): returns (x_l', Psi_hat', u, z, x_v).

    Parameters
    ----------
    g : ImpedanceGains
        The gains.
    regressor : casadi.Function
        The arm's Cartesian regressor Y of (3.31).
    q, qd : casadi.SX
        Joint positions [rad] and velocities [rad/s].
    x, xd : casadi.SX
        End-effector position [m] and velocity [m/s].
    x_r : casadi.SX
        Reference position X_r of (3.26) [m].
    f : casadi.SX
        Measured interaction force [N].
    x_l : casadi.SX
        State of the target-impedance filter (3.26) [m/s] (x_v = -Gamma x + x_l is a velocity, (3.32)).
    psi_hat : casadi.SX
        Parameter estimate Psi_hat.
    """
    D = ca.DM
    xl_dot = ca.mtimes(D(g.K_G), x_r) + ca.mtimes(D(g.K_F), f) - ca.mtimes(D(g.Lambda), x_l)
    x_v = -ca.mtimes(D(g.Gamma), x) + x_l
    xv_dot = -ca.mtimes(D(g.Gamma), xd) + xl_dot
    z = xd - x_v
    Y = regressor(xv_dot, x_v, qd, q)
    u = -f - ca.mtimes(D(g.K), z) + ca.mtimes(Y, psi_hat)
    psi_dot = -ca.solve(D(g.Gamma_psi), ca.mtimes(Y.T, z))
    return xl_dot, psi_dot, u, z, x_v


def lyapunov(z, M_R, psi_tilde, Gamma_psi):
    """The Lyapunov function of Theorem 1, (3.36): W = z' M_R(q) z / 2 + psi_tilde' Gamma_psi psi_tilde / 2,
    with the Cartesian inertia M_R of (3.4), the impedance error z of (3.33) and the parameter error
    psi_tilde = psi_hat - psi.

    Parameters
    ----------
    z : casadi.SX
        Impedance error of (3.33) [m/s].
    M_R : casadi.SX
        Cartesian inertia of (3.4) [kg].
    psi_tilde : casadi.SX
        Parameter error psi_hat - psi.
    Gamma_psi : ndarray
        Adaptation gain of (3.35).
    """
    return 0.5 * ca.mtimes([z.T, M_R, z]) + 0.5 * ca.mtimes([psi_tilde.T, ca.DM(Gamma_psi), psi_tilde])


class AdaptiveImpedanceController(DiscreteLaw):
    """The adaptive Cartesian impedance controller (3.25)-(3.35) of a 2-link arm, for a user's loop.

    ``step(t, q, qd, f, x_r, dt)`` returns the joint torques tau = J' u (3.34) for the measured
    joint state (q, q'), interaction force f [N] and reference x_r [m] (relative to ``x_home``),
    and advances the filtered reference x_l and the estimate Psi_hat (3.35) by dt.  Its :attr:`law` (state
    [x_l, Psi_hat]) records the Cartesian command ``u`` (3.34), the impedance error ``z`` (3.33) and ``x_v`` (3.32).

    Parameters
    ----------
    arm : "table-3.1" (default), "table-3.2", "chapter-2" or a :class:`ricl.ocp.arm.TwoLinkArm`.
    M_D : target inertia of (3.25) [kg], 2 x 2 or a scalar (that multiple of I); 3.4.1: 0.1.
    C_D : target damping of (3.25) [N s/m], 2 x 2 or a scalar; 3.4.1: 0.7.
    G_D : target stiffness of (3.25) [N/m], 2 x 2 or a scalar; 3.4.1: 1.
    K : feedback gain of (3.34) [N s/m], 2 x 2 or a scalar; default 5.
    Gamma_psi : adaptation gain of Psi_hat in (3.35) [dimensionless], a scalar or 5 x 5; default 0.1.
    psi_hat0_scale : Psi_hat(0) = psi_hat0_scale Psi [dimensionless]; default 0.5.
    x_home : origin of x and x_r [m] (2,); default [0, 0] (absolute).
    psi_bounds : [lower, upper] of Psi_hat (each a number or one per entry, -inf/inf for a free side), or None
        (default: the thesis's law, unprojected); the rate is projected onto that box and each step clipped to it
        (:mod:`ricl.controllers.projection`: the Lyapunov inequality stands if the true Psi lies inside; needs a
        diagonal Gamma_psi).
    """

    def __init__(self, arm="table-3.1", M_D=0.1, C_D=0.7, G_D=1.0, K=5.0, Gamma_psi=0.1,
                 psi_hat0_scale: float = 0.5, x_home=(0.0, 0.0), psi_bounds=None):
        from ricl.ocp.arm import resolve

        arm = resolve(arm)
        self._build(arm, gains(M_D, C_D, G_D, K, Gamma_psi),
                    validate.positive("psi_hat0_scale", psi_hat0_scale, allow_zero=True) * arm.psi,
                    validate.vector("x_home", x_home, 2), psi_bounds)

    @classmethod
    def of(cls, arm, gains: ImpedanceGains, psi_hat0, x_home) -> AdaptiveImpedanceController:
        """The controller of validated ``gains`` (:func:`gains`) on the :class:`ricl.ocp.arm.TwoLinkArm` ``arm``,
        Psi_hat(0) = ``psi_hat0``, positions relative to ``x_home`` [m] (a scenario's trial setup)."""
        self = cls.__new__(cls)
        self._build(arm, gains, validate.vector("psi_hat0", psi_hat0, arm.psi.size), validate.vector("x_home",
                                                                                                       x_home, 2))
        return self

    def _build(self, arm, g: ImpedanceGains, psi_hat0, home, psi_bounds=None) -> None:
        self.arm, self.gains = arm, g
        q, qd, f, x_r = (ca.SX.sym(n, 2) for n in ("q", "qd", "f", "x_r"))
        J = arm.jacobian(q)
        x = arm.fk(q) - ca.DM(home)

        def control(t, w):
            xl_dot, psi_dot, u, z, x_v = law(g, arm.regressor, q, qd, x, ca.mtimes(J, qd), x_r, f, w[0:2], w[2:7])
            return ca.mtimes(J.T, u), ca.vertcat(xl_dot, psi_dot), {"u": u, "z": z, "x_v": x_v}

        w0 = np.concatenate([np.zeros(2), psi_hat0])
        self._compile("impedance_step", [q, qd, f, x_r], w0, control,
                      bounds=estimate_bounds("psi_bounds", psi_bounds, g.Gamma_psi, w0, slice(2, None), "Gamma_psi"))

    @property
    def psi_hat(self) -> np.ndarray:
        return self.state[2:7]

    def step(self, t: float, q, qd, f, x_r, dt: float = 1e-3) -> np.ndarray:
        return self._call(t, dt, ("q", q, 2), ("qd", qd, 2), ("f", f, 2), ("x_r", x_r, 2))
