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

from ocp import validate


@dataclass(frozen=True)
class SlotineLiGains:
    """Lambda_q [1/s] (position error -> reference velocity), K_D [N m s/rad], Gamma (adaptation)."""

    Lambda_q: np.ndarray
    K_D: np.ndarray
    Gamma: np.ndarray

    @staticmethod
    def make(Lambda_q, K_D, Gamma, n_psi: int = 5) -> SlotineLiGains:
        return SlotineLiGains(validate.positive_definite("Lambda_q", validate.square("Lambda_q", Lambda_q, 2)),
                              validate.positive_definite("K_D", validate.square("K_D", K_D, 2)),
                              validate.positive_definite("Gamma", validate.square("Gamma", Gamma, n_psi)))


def law(g: SlotineLiGains, joint_regressor: ca.Function, q, qd, q_d, qd_d, qdd_d, psi_hat):
    """Symbolic Slotine-Li law: returns (tau, psi_hat', s)."""
    L = ca.DM(g.Lambda_q)
    qd_r = qd_d - ca.mtimes(L, q - q_d)
    qdd_r = qdd_d - ca.mtimes(L, qd - qd_d)
    s = qd - qd_r
    Y = joint_regressor(qdd_r, qd_r, qd, q)
    tau = ca.mtimes(Y, psi_hat) - ca.mtimes(ca.DM(g.K_D), s)
    psi_dot = -ca.solve(ca.DM(g.Gamma), ca.mtimes(Y.T, s))
    return tau, psi_dot, s
