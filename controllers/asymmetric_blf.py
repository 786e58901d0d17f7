r"""The asymmetric barrier Lyapunov function of the velocity errors (5.29)-(5.35).

k_1,i = k_a,i - z_c,i and k_2,i = k_a,i + z_c,i (5.30) bound e_z,i = z_i - z_c,i above and below, so
|z_i| < k_a,i while V2 is finite.  mu_i = e_z,i / k_1,i for e_z,i > 0, e_z,i / k_2,i otherwise (5.32);
V2 = 1/2 sum log 1 / (1 - mu_i^2) (5.33); V2' = B_1 e_z' + B_2 (5.34)-(5.35).
"""

from __future__ import annotations

import casadi as ca


def bounds(k_a, z_c):
    """k_1, k_2 of (5.30).

    Parameters
    ----------
    k_a : (2,) array_like or casadi.SX
        Velocity limits [v_max [m/s], omega_max [rad/s]].
    z_c : (2,) casadi.SX
        Kinematic command [v [m/s], omega [rad/s]].
    """
    k_a = ca.DM(k_a)
    return k_a - z_c, k_a + z_c


def mu(e_z, k1, k2):
    """(5.32).

    Parameters
    ----------
    e_z : (2,) casadi.SX
        Velocity error z - z_c [m/s, rad/s].
    k1, k2 : (2,) casadi.SX
        Lower and upper distances of (5.30) [m/s, rad/s].
    """
    return ca.if_else(e_z > 0, e_z / k1, e_z / k2)


def value(e_z, k1, k2):
    """V2 of (5.33).

    Parameters
    ----------
    e_z : (2,) casadi.SX
        Velocity error z - z_c [m/s, rad/s].
    k1, k2 : (2,) casadi.SX
        Lower and upper distances of (5.30) [m/s, rad/s].
    """
    m = mu(e_z, k1, k2)
    return 0.5 * ca.sum1(ca.log(1 / (1 - m**2)))


def derivative_terms(e_z, k1, k2, k1_dot, k2_dot):
    """B_1 (1 x 2) and B_2 (scalar) of (5.35), so that V2' = B_1 e_z' + B_2.

    Parameters
    ----------
    e_z : (2,) casadi.SX
        Velocity error z - z_c [m/s, rad/s].
    k1, k2 : (2,) casadi.SX
        Lower and upper distances of (5.30) [m/s, rad/s].
    k1_dot, k2_dot : (2,) casadi.SX
        Their time derivatives [m/s^2, rad/s^2].
    """
    q = e_z > 0
    m1, m2 = e_z / k1, e_z / k2
    a1 = m1 / (k1 * (1 - m1**2))
    a2 = m2 / (k2 * (1 - m2**2))
    B1 = ca.if_else(q, a1, a2)
    B2 = ca.sum1(ca.if_else(q, a1 * (-e_z * k1_dot / k1), a2 * (-e_z * k2_dot / k2)))
    return B1.T, B2
