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
W = s'M s / 2 + Psi~' Gamma_Psi Psi~ / 2 has W' = -s'K_q s (Property 2), the analogue of (3.42), and
J s = x' - x_v = z, the impedance error of (3.33): s -> 0 gives z -> 0, Theorem 1's conclusion.  q''_v is
the derivative of q'_v by differentiation (along q' and x_v' = -Gamma x' + x_l').
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import validate

from .impedance import ImpedanceGains, factorise


def gains(M_D, C_D, G_D, K_q, Gamma_psi, n: int, n_psi: int, m: int = 3) -> tuple[ImpedanceGains, np.ndarray]:
    """The target impedance (m x m; a scalar is that multiple of I), its factors (3.26), the joint feedback
    K_q (n x n SPD) and the adaptation gain Gamma_psi (n_psi x n_psi SPD); returns (ImpedanceGains with K the
    joint feedback, K_q)."""
    def mat(name, value, k):
        a = validate.numbers(name, value)
        return float(a) * np.eye(k) if a.ndim == 0 else validate.square(name, a, k)

    M, C, G = (validate.positive_definite(k, mat(k, v, m)) for k, v in (("M_D", M_D), ("C_D", C_D), ("G_D", G_D)))
    Kq = validate.positive_definite("K_q", mat("K_q", K_q, n))
    Gp = validate.positive_definite("Gamma_psi", mat("Gamma_psi", Gamma_psi, n_psi))
    Lam, Gam = factorise(np.linalg.solve(M, C), np.linalg.solve(M, G))
    return ImpedanceGains(M, C, G, Kq, Gp, Lam, Gam), Kq


def law(g: ImpedanceGains, arm, q, qd, x, x_r, f, x_l, psi_hat, k_0: float, q_0):
    """Symbolic law of this module: returns (x_l', Psi_hat', tau, s, z, q'_v) for the arm ``arm``
    (:class:`ricl.ocp.urdf.SerialArm`: ``jacobian``, ``regressor``)."""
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
    Y = arm.regressor(qv_dot, qv, qd, q)
    tau = -ca.mtimes(J.T, f) - ca.mtimes(D(g.K), s) + ca.mtimes(Y, psi_hat)
    psi_dot = -ca.solve(D(g.Gamma_psi), ca.mtimes(Y.T, s))
    return xl_dot, psi_dot, tau, s, xd - x_v, qv


def lyapunov(s, M, psi_tilde, Gamma_psi):
    """W = s'M(q)s / 2 + Psi~' Gamma_psi Psi~ / 2, this law's analogue of (3.36)."""
    return 0.5 * ca.mtimes([s.T, M, s]) + 0.5 * ca.mtimes([psi_tilde.T, ca.DM(Gamma_psi), psi_tilde])
