r"""Adaptive neural dynamic control with actual-velocity constraints (section 5.4, (5.29)-(5.52)).

The velocity error e_z = z - z_c is kept inside the asymmetric barrier (5.29)-(5.32) while
RBF networks estimate M_1^{-1}(p) and P(p, z) = -M_1^{-1}(C_1 z + G_1 + F_1) (5.37)-(5.39):

.. math::
    \hat U = H(e_z) + \dot z_c - \{\hat W_P\}^T\bullet\{\Phi_P\} + \delta_P \;(5.47),\qquad
    \tau = (\{\hat W_M\}^T\bullet\{\Phi_M\} - \delta_M)^{-1}\hat U \;(5.40),

    \dot{\hat W}_{P,i} = \Lambda_i(\phi_P B_{1,i} - \beta_i \hat W_{P,i}),\quad
    \dot{\hat W}_{M,ij} = \Gamma_{ij}(\phi_M \tau_j B_{1,i} - \gamma_{ij}\hat W_{M,ij}) \;(5.52).

Readings (docs/deviations.md): Phi_M takes p and Phi_P takes (p, z) as in (5.38) ((5.52) swaps
them); delta_M's sign needs tau, so tau is computed first without it; the inverse in (5.40) is a
Tikhonov-regularised solve, (A'A + mu I)^{-1} A' U_hat, which equals A^{-1} U_hat when A is well
conditioned and stays bounded when the estimate A of M_1^{-1} becomes singular.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ocp import validate

from . import asymmetric_blf
from .rbf import RBFLayer, gl_product


@dataclass(frozen=True)
class NeuralGains:
    """L_ez (2,), c > 0 of (5.43), Gamma (M weights) and Lambda (P weights) as scalar gains, their
    leakages gamma, beta, robust gains s_M, s_P of (5.49), Tikhonov mu, RBF layers."""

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

    @staticmethod
    def make(L_ez, c, Gamma, Lambda, gamma, beta, s_M, s_P, mu, nodes, low, high, seed) -> NeuralGains:
        pos = validate.positive
        return NeuralGains(validate.vector("L_ez", np.broadcast_to(np.asarray(L_ez, float), (2,))
                                           if np.ndim(L_ez) == 0 else L_ez, 2),
                           pos("c", c), pos("Gamma", Gamma), pos("Lambda", Lambda), pos("gamma", gamma),
                           pos("beta", beta), pos("s_M", s_M, allow_zero=True), pos("s_P", s_P, allow_zero=True),
                           pos("mu", mu), RBFLayer.grid(validate.integer("nodes", nodes, 1), 3, low, high, seed),
                           RBFLayer.grid(nodes, 5, low, high, seed + 1))


def law(g: NeuralGains, k_a, p, z, z_c, zc_dot, W_M, W_P):
    """Returns (tau, W_M', W_P', B_1, V_2) for the 4 x n M-weights and 2 x n P-weights."""
    e_z = z - z_c
    k1, k2 = asymmetric_blf.bounds(k_a, z_c)
    k1d, k2d = -zc_dot, zc_dot
    B1, B2 = asymmetric_blf.derivative_terms(e_z, k1, k2, k1d, k2d)
    ci = ca.sqrt((k1d / k1) ** 2 + (k2d / k2) ** 2) + g.c
    H = -(ca.DM(g.L_ez) + ci) * e_z                                               # (5.43)
    phi_M = g.layer_M.phi(p)
    phi_P = g.layer_P.phi(ca.vertcat(p, z))
    P_hat = ca.sum2(W_P * ca.repmat(phi_P.T, 2, 1))                               # {W_P}' . {Phi_P}
    b = B1.T
    delta_P = -ca.sign(b) * g.s_P
    U_hat = H + zc_dot - P_hat + delta_P                                          # (5.47)
    A0 = gl_product(W_M, ca.repmat(phi_M.T, 4, 1), (2, 2))

    def solve(A):
        return ca.solve(ca.mtimes(A.T, A) + g.mu * ca.DM.eye(2), ca.mtimes(A.T, U_hat))

    tau0 = solve(A0)
    delta_M = -ca.sign(ca.mtimes(b, tau0.T)) * g.s_M                              # (5.49), with tau0
    tau = solve(A0 - delta_M)                                                     # (5.40)
    W_P_dot = g.Lambda * (ca.mtimes(b, phi_P.T) - g.beta * W_P)                   # (5.52)
    coef = ca.vertcat(b[0] * tau[0], b[0] * tau[1], b[1] * tau[0], b[1] * tau[1])  # row-major ij
    W_M_dot = g.Gamma * (ca.mtimes(coef, phi_M.T) - g.gamma * W_M)
    return tau, W_M_dot, W_P_dot, B1, asymmetric_blf.value(e_z, k1, k2)
