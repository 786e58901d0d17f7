r"""Adaptive Cartesian impedance control of a redundant arm: a joint-space reading of (3.25)-(3.35).

The printed law (3.34) acts through the Cartesian model M_R = J^{-T} M J^{-1} of (3.4), which needs a
square, invertible J.  For an arm with more joints than task coordinates (a 7-joint arm, a 3-D position
task) ricl keeps the target impedance, the filter (3.26) and x_v of (3.32), and maps x_v to a joint
reference velocity with a null-space posture term:

.. math::
    \dot q_v = J^+ x_v + (I - J^+ J)\,(-k_0 (q - q_0)),\qquad s = \dot q - \dot q_v,

    \tau = -J^T f - K_q s + Y_j(\ddot q_v, \dot q_v, \dot q, q)\hat\Psi,\qquad
    \dot{\hat\Psi} = -\Gamma_\Psi^{-1} Y_j^T s,

with J^+ = J^T (J J^T)^{-1} and Y_j Psi = M a + C b + G (Property 3 in joint space).  Then
W = s'M s / 2 + Psi~' Gamma_Psi Psi~ / 2 (the Slotine-Li function, :func:`ricl.controllers.slotine_li.lyapunov`)
has W' = -s'K_q s (Property 2), the analogue of (3.42), and
J s = x' - x_v = z, the impedance error of (3.33): s -> 0 gives z -> 0, Theorem 1's conclusion.  q''_v is
the derivative of q'_v by differentiation (along q' and x_v' = -Gamma x' + x_l').
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .discrete import DiscreteLaw, estimate_bounds
from .impedance import ImpedanceGains, factorise


def gains(M_D, C_D, G_D, K_q, Gamma_psi, n: int, n_psi: int, m: int = 3) -> tuple[ImpedanceGains, np.ndarray]:
    """The target impedance (m x m; a scalar is that multiple of I), its factors (3.26), the joint feedback
    K_q (n x n SPD) and the adaptation gain Gamma_psi (n_psi x n_psi SPD); returns (ImpedanceGains with K the
    joint feedback, K_q).

    Parameters
    ----------
    M_D, C_D, G_D : float or (m, m) array_like
        Target inertia [kg], damping [N s/m] and stiffness [N/m] (a scalar is that multiple of I).
    K_q : float or (n, n) array_like
        Joint feedback [N m s/rad], SPD.
    Gamma_psi : float or (n_psi, n_psi) array_like
        Adaptation gain, SPD.
    n : int
        Number of joints.
    n_psi : int
        Number of inertial parameters.
    m : int, optional
        Task dimension.
    """
    def spd(name, value, k):
        return validate.positive_definite(name, validate.square(name, value, k))

    M, C, G = (spd(k, v, m) for k, v in (("M_D", M_D), ("C_D", C_D), ("G_D", G_D)))
    Kq, Gp = spd("K_q", K_q, n), spd("Gamma_psi", Gamma_psi, n_psi)
    Lam, Gam = factorise(np.linalg.solve(M, C), np.linalg.solve(M, G))
    return ImpedanceGains(M, C, G, Kq, Gp, Lam, Gam), Kq


def require_task(arm, field: str) -> None:
    """This law needs J J' (3 x 3) invertible: at least 3 moving joints for the 3-D position task.

    Parameters
    ----------
    arm : SerialArm
        The arm.
    field : str
        The field name quoted in an error.
    """
    if arm.n < 3:
        raise InputError(field, f"the chain has {arm.n} moving joint(s) ({', '.join(arm.joint_names)}); the 3-D "
                                f"position task of this law needs at least 3 (a planar 2-link arm: the "
                                f"'adaptive-impedance' controller and the ch3-* scenarios)")


def task_singular_values(arm, q0) -> np.ndarray:
    """The singular values of the tip's Jacobian at ``q0`` (3 x n), largest first: J+ = J'(JJ')^-1 of this law needs
    three above 1e-9 of the largest (:func:`task_rank_margin`).

    Parameters
    ----------
    arm : SerialArm
        The arm.
    q0 : array_like
        The posture [rad].
    """
    return np.linalg.svd(np.asarray(arm.jacobian(np.asarray(q0, float)), float), compute_uv=False)


def task_rank_margin(sv: np.ndarray) -> float:
    """> 0 where the singular values ``sv`` of :func:`task_singular_values` give the task rank 3.

    Parameters
    ----------
    sv : ndarray
        The singular values, largest first.
    """
    return float(sv[2] - 1e-9 * max(sv[0], 1.0)) if sv.size >= 3 else -1.0


def law(g: ImpedanceGains, arm, q, qd, x, x_r, f, x_l, psi_hat, k_0: float, q_0):
    """Symbolic law of this module: returns (x_l', Psi_hat', tau, s, z, q'_v) for the arm ``arm``
    (:class:`ricl.ocp.urdf.SerialArm`: ``jacobian``, ``inverse_dynamics``).  Y_j Psi_hat is one Newton-Euler
    pass at Psi_hat and Y_j' s its reverse-mode derivative in Psi (Y is never formed).

    Parameters
    ----------
    g : ImpedanceGains
        The gains, with K the joint feedback.
    arm : SerialArm
        The arm.
    q, qd : casadi.SX
        Joint positions [rad] and velocities [rad/s].
    x : casadi.SX
        Tip position [m].
    x_r : casadi.SX
        Reference position X_r of (3.26) [m].
    f : casadi.SX
        Measured interaction force [N].
    x_l : casadi.SX
        State of the target-impedance filter (3.26) [m/s] (x_v = -Gamma x + x_l is a velocity, (3.32)).
    psi_hat : casadi.SX
        Parameter estimate.
    k_0 : float
        Gain of the null-space posture term [1/s].
    q_0 : array_like
        Posture the null space is drawn to [rad].
    """
    D = ca.DM
    J = arm.jacobian(q)
    xd = ca.mtimes(J, qd)
    xl_dot = ca.mtimes(D(g.K_G), x_r) + ca.mtimes(D(g.K_F), f) - ca.mtimes(D(g.Lambda), x_l)     # (3.26)
    x_v = -ca.mtimes(D(g.Gamma), x) + x_l                                                        # (3.32)
    xv_dot = -ca.mtimes(D(g.Gamma), xd) + xl_dot
    X = ca.SX.sym("x_v", x_v.numel())                     # q'_v as a function of (q, x_v), differentiated in both
    Jq = arm.jacobian(q)
    Jp = ca.mtimes(Jq.T, ca.inv(ca.mtimes(Jq, Jq.T)))
    N = ca.SX.eye(q.numel()) - ca.mtimes(Jp, Jq)
    qv = ca.mtimes(Jp, X) + ca.mtimes(N, -k_0 * (q - D(q_0)))
    qv_dot = ca.jtimes(qv, q, qd) + ca.jtimes(qv, X, xv_dot)
    qv, qv_dot = (ca.substitute(e, X, x_v) for e in (qv, qv_dot))
    s = qd - qv
    P = ca.SX.sym("psi", psi_hat.numel())
    Y_psi = arm.inverse_dynamics(q, qd, qv_dot, qv, P)
    Yt_s = ca.substitute(ca.jtimes(Y_psi, P, s, True), P, psi_hat)
    tau = -ca.mtimes(J.T, f) - ca.mtimes(D(g.K), s) + ca.substitute(Y_psi, P, psi_hat)
    psi_dot = -ca.solve(D(g.Gamma_psi), Yt_s)
    return xl_dot, psi_dot, tau, s, xd - x_v, qv


class RedundantImpedanceController(DiscreteLaw):
    """This module's law for any serial arm of a URDF, for a user's loop.

    ``step(t, q, qd, f, x_r, dt)`` returns the joint torques tau (n) for the measured joint state (q, q'),
    the interaction force f [N] at the tip and the reference x_r [m] (both 3-D, relative to ``x_home``), and
    advances x_l and Psi_hat by dt (one RK4 step, compiled).  Its :attr:`law` (state [x_l, Psi_hat]) records the
    joint-velocity error ``s`` and the impedance error ``z`` (3.33).

    Parameters
    ----------
    arm : a :class:`ricl.ocp.urdf.SerialArm`, a URDF path, or a name ricl ships; default "ricl_7dof".
    base, tip : link names of the chain [-]; default the URDF's root and its only leaf.
    M_D : target inertia [kg], 3 x 3 or a scalar (that multiple of I).
    C_D : target damping [N s/m], 3 x 3 or a scalar.
    G_D : target stiffness [N/m], 3 x 3 or a scalar.
    K_q : joint-space feedback [N m s/rad], n x n or a scalar.
    Gamma_psi : adaptation gain of Psi_hat [dimensionless], a scalar or a matrix of the regressor's size.
    posture : k_0 of the null-space posture term [1/s].
    q0 : the posture [rad] (n,); default zeros.
    psi_hat0_scale : Psi_hat(0) = psi_hat0_scale Psi (the URDF's parameters) [dimensionless].
    x_home : origin of x and x_r [m] (3,); default the tip at q0.
    psi_bounds : [lower, upper] of Psi_hat (each a number or one per entry, -inf/inf for a free side), or None
        (default: the thesis's law, unprojected); the rate is projected onto that box and each step clipped to it
        (:mod:`ricl.controllers.projection`: the Lyapunov inequality stands if the true Psi lies inside; needs a
        diagonal Gamma_psi).
    """

    def __init__(self, arm="ricl_7dof", base=None, tip=None, M_D=0.5, C_D=8.0, G_D=20.0, K_q=0.5, Gamma_psi=0.5,
                 posture=2.0, q0=None, psi_hat0_scale: float = 0.5, x_home=None, psi_bounds=None):
        from ricl.ocp.urdf import load

        arm = load(arm, base, tip)
        self.arm, n, npsi = arm, arm.n, arm.psi.size
        require_task(arm, "arm")
        self.gains, _ = gains(M_D, C_D, G_D, K_q, Gamma_psi, n, npsi)
        q0 = np.zeros(n) if q0 is None else validate.vector("q0", q0, n)
        k0 = validate.positive("posture", posture, allow_zero=True)
        home = np.asarray(arm.fk(q0), float).ravel() if x_home is None else validate.vector("x_home", x_home, 3)
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        f, x_r = ca.SX.sym("f", 3), ca.SX.sym("x_r", 3)
        x = arm.fk(q) - ca.DM(home)

        def control(t, w):
            xl_dot, psi_dot, tau, s, z, _ = law(self.gains, arm, q, qd, x, x_r, f, w[0:3], w[3:], k0, q0)
            return tau, ca.vertcat(xl_dot, psi_dot), {"s": s, "z": z}

        s0 = np.concatenate([np.zeros(3), validate.positive("psi_hat0_scale", psi_hat0_scale, allow_zero=True)
                             * arm.psi])
        self._compile("redundant_impedance_step", [q, qd, f, x_r], s0, control, bounds=estimate_bounds(
            "psi_bounds", psi_bounds, self.gains.Gamma_psi, s0, slice(3, None), "Gamma_psi"))

    @property
    def psi_hat(self) -> np.ndarray:
        return self.state[3:]

    def step(self, t: float, q, qd, f, x_r, dt: float = 1e-3) -> np.ndarray:
        n = self.arm.n
        return self._call(t, dt, ("q", q, n), ("qd", qd, n), ("f", f, 3), ("x_r", x_r, 3))
