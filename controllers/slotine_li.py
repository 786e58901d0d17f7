r"""Slotine-Li adaptive joint-space position control, the inner loop of chapter 2 ([86]).

.. math::
    \dot q_r = \dot q_d - \Lambda_q (q - q_d),\quad s = \dot q - \dot q_r,\quad
    \tau = Y(\ddot q_r, \dot q_r, \dot q, q)\hat\Psi - K_D s,\quad
    \dot{\hat\Psi} = -\Gamma^{-1} Y^T s,

with Y the joint-space regressor M a + C(q, q') b + G = Y(a, b, q', q) Psi; the Lyapunov
function 1/2 s'Ms + 1/2 Psi~' Gamma Psi~ then decreases as -s' K_D s (Ṁ - 2C skew).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .discrete import DiscreteLaw, estimate_bounds


@dataclass(frozen=True)
class SlotineLiGains:
    """Lambda_q [1/s] (position error -> reference velocity), K_D [N m s/rad], Gamma (adaptation).

    Parameters
    ----------
    Lambda_q : (n, n) ndarray
        Position-error gain [1/s].
    K_D : (n, n) ndarray
        Damping on s [N m s/rad].
    Gamma : (n_psi, n_psi) ndarray
        Adaptation gain.
    """

    Lambda_q: np.ndarray
    K_D: np.ndarray
    Gamma: np.ndarray

    @staticmethod
    def make(Lambda_q, K_D, Gamma, n_psi: int = 5, n: int = 2) -> SlotineLiGains:
        return SlotineLiGains(validate.positive_definite("Lambda_q", validate.square("Lambda_q", Lambda_q, n)),
                              validate.positive_definite("K_D", validate.square("K_D", K_D, n)),
                              validate.positive_definite("Gamma", validate.square("Gamma", Gamma, n_psi)))


def law(g: SlotineLiGains, joint_regressor: ca.Function, q, qd, q_d, qd_d, qdd_d, psi_hat):
    """Symbolic Slotine-Li law: returns (tau, psi_hat', s).

    Parameters
    ----------
    g : SlotineLiGains
        The gains.
    joint_regressor : casadi.Function
        Y_j with M a + C b + G = Y_j Psi.
    q, qd : casadi.SX
        Joint positions [rad] and velocities [rad/s].
    q_d, qd_d, qdd_d : casadi.SX
        Desired joint position [rad], velocity [rad/s] and acceleration [rad/s^2].
    psi_hat : casadi.SX
        Parameter estimate.
    """
    L = ca.DM(g.Lambda_q)
    qd_r = qd_d - ca.mtimes(L, q - q_d)
    qdd_r = qdd_d - ca.mtimes(L, qd - qd_d)
    s = qd - qd_r
    Y = joint_regressor(qdd_r, qd_r, qd, q)
    tau = ca.mtimes(Y, psi_hat) - ca.mtimes(ca.DM(g.K_D), s)
    psi_dot = -ca.solve(ca.DM(g.Gamma), ca.mtimes(Y.T, s))
    return tau, psi_dot, s


def lyapunov(s, M, psi_tilde, Gamma):
    """W = s'M(q)s / 2 + Psi~' Gamma Psi~ / 2 ([86]), with Psi~ = Psi_hat - Psi: W' = -s'K_D s along the law.

    Parameters
    ----------
    s : casadi.SX
        Joint-velocity error q' - q'_r [rad/s].
    M : casadi.SX
        Joint inertia at the arm's true parameters [kg m^2].
    psi_tilde : casadi.SX
        Parameter error Psi_hat - Psi.
    Gamma : ndarray
        Adaptation gain.
    """
    return 0.5 * ca.mtimes([s.T, M, s]) + 0.5 * ca.mtimes([psi_tilde.T, ca.DM(Gamma), psi_tilde])


class SlotineLiController(DiscreteLaw):
    """Slotine-Li adaptive joint-space position control of an arm, for a user's loop.

    ``step(t, q, qd, q_d, qd_d, qdd_d, dt)`` returns tau for the desired joint trajectory and
    advances Psi_hat by one RK4 step over dt.  Its :attr:`law` records the sliding variable ``s``.

    The sampled loop is stable only for a short enough period: on the chapter-2 arm with the defaults (fast
    adaptation, Gamma^-1 = 20), holding q_d 0.1 rad from the start, a step of 0.5 ms settles and 0.6 ms or 1 ms
    diverges within 20 ms; Gamma = 1 settles at 1 ms.  ch2-mds-arm integrates the loop continuously.

    Parameters
    ----------
    arm : a 2-link arm as :class:`ricl.controllers.impedance.AdaptiveImpedanceController` takes, or a URDF
        arm (:class:`ricl.ocp.urdf.SerialArm`, a URDF path or a name ricl ships); default "chapter-2".
    Lambda_q : the sliding variable's gain, s = qd_e + Lambda_q q_e [1/s], n x n or a scalar; ch2-mds-arm: 20.
    K_D : feedback gain on s [N m s/rad], n x n or a scalar; ch2-mds-arm: 2.
    Gamma : adaptation gain of Psi_hat [dimensionless], a scalar or a matrix; ch2-mds-arm: 0.05.
    psi_hat0_scale : Psi_hat(0) = psi_hat0_scale Psi [dimensionless]; default 0.5.
    base, tip : link names of a URDF arm's chain [-]; default its root and only leaf.
    psi_bounds : [lower, upper] of Psi_hat (each a number or one per entry, -inf/inf for a free side), or None
        (default: the thesis's law, unprojected); the rate is projected onto that box and each step clipped to it
        (:mod:`ricl.controllers.projection`: the Lyapunov inequality stands if the true Psi lies inside; needs a
        diagonal Gamma).
    """

    def __init__(self, arm="chapter-2", Lambda_q=20.0, K_D=2.0, Gamma=0.05, psi_hat0_scale: float = 0.5,
                 base=None, tip=None, psi_bounds=None):
        from ricl.ocp.arm import NAMED, TwoLinkArm, resolve
        from ricl.ocp.urdf import load


        planar = isinstance(arm, TwoLinkArm) or (isinstance(arm, str) and arm in NAMED)
        for key, v in (("base", base), ("tip", tip)):
            if planar and v is not None:
                raise InputError(key, f"names a link of a URDF arm; the 2-link arm {arm!r} has none (got {v!r})")
        self.arm = resolve(arm) if planar else load(arm, base, tip)
        n = self._n = 2 if planar else self.arm.n
        self.gains = SlotineLiGains.make(Lambda_q, K_D, Gamma, self.arm.psi.size, n)
        q, qd, q_d, qd_d, qdd_d = (ca.SX.sym(k, n) for k in ("q", "qd", "q_d", "qd_d", "qdd_d"))

        def control(t, w):
            tau, psi_dot, s = law(self.gains, self.arm.joint_regressor, q, qd, q_d, qd_d, qdd_d, w)
            return tau, psi_dot, {"s": s}

        psi0 = validate.positive("psi_hat0_scale", psi_hat0_scale, allow_zero=True) * self.arm.psi
        self._compile("slotine_li_step", [q, qd, q_d, qd_d, qdd_d], psi0, control,
                      bounds=estimate_bounds("psi_bounds", psi_bounds, self.gains.Gamma, psi0, slice(None), "Gamma"))

    @property
    def psi_hat(self) -> np.ndarray:
        return self.state

    def step(self, t: float, q, qd, q_d, qd_d, qdd_d, dt: float = 1e-3) -> np.ndarray:
        return self._call(t, dt, *((name, v, self._n) for name, v in (
            ("q", q), ("qd", qd), ("q_d", q_d), ("qd_d", qd_d), ("qdd_d", qdd_d))))
