r"""Kinematic tracking controllers for the unicycle (section 4.3.2).

* :func:`kanayama`: Kanayama et al. [77], v = v_r cos e_th + k_x e_x,
  omega = omega_r + v_r (k_y e_y + k_th sin e_th) (the unconstrained baseline).
* :func:`saturated`: the control-velocity-constrained law of (4.24)-(4.30): soft saturation
  (4.26) z_c = 2k/pi arctan(z_0), auxiliary system (4.27) and z_0 from (4.30), with the Lyapunov
  candidate V1 of (4.28) (:func:`lyapunov`);
* :func:`barrier_lyapunov`: chapter 5's law (5.12)-(5.17), the same structure with the barrier terms
  h (5.13) and n (5.15) of the keep-out zones g_k (5.9) and the sine saturation (5.8), with the
  barrier-Lyapunov candidate V1 of (5.11) (:func:`barrier_lyapunov_candidate`).

(4.30) asks G_e z_0' = -L_2 e - L_3 eta - F_e with G_e 3x2: three equations in two unknowns.
ricl uses the least-squares solution z_0' = G_e^+ (-L_2 e - L_3 eta - F_e) and reports the
residual, which enters V1' as e' r (docs/deviations.md).  The term z - z_c of (4.30) is left to
the dynamic loop: compensating it with the measured z would make z_c depend on z and, through
z_c' in (4.38)-(4.39), the torque depend on z' (an algebraic loop).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.unicycle import H_matrix, kanayama_terms

KANAYAMA_GAINS = (10.0, 64.0, 16.0)  # k_x [1/s], k_y [1/m^2], k_th [1/m]: Kanayama et al. 1990


def kanayama(e, z_r, gains=KANAYAMA_GAINS):
    """Kanayama's tracking law [77] (no velocity limits); ``gains`` = (k_x, k_y, k_theta) > 0.

    Parameters
    ----------
    e : (3,) casadi.SX
        Tracking error (4.21) in the robot frame [m, m, rad].
    z_r : (2,) casadi.SX
        Reference velocities [v_r [m/s], omega_r [rad/s]].
    gains : tuple of float, optional
        (k_x [1/s], k_y [1/m^2], k_theta [1/m]).
    """
    kx, ky, kth = (validate.positive(f"kanayama.{n}", k) for n, k in zip(("k_x", "k_y", "k_theta"), gains, strict=True))
    return ca.vertcat(z_r[0] * ca.cos(e[2]) + kx * e[0], z_r[1] + z_r[0] * (ky * e[1] + kth * ca.sin(e[2])))


@dataclass(frozen=True)
class SaturatedGains:
    """L1, L2, L3 (3x3 SPD), chi > 0 (dead zone of (4.27)), limits k = [v_max, omega_max].

    Parameters
    ----------
    L1, L2, L3 : (3, 3) ndarray
        Gains of (4.27)-(4.30), L1 and L2 SPD [1/s].
    chi : float
        Dead zone of (4.27), > 0.
    k : (2,) ndarray
        Limits [v_max [m/s], omega_max [rad/s]].
    """

    L1: np.ndarray
    L2: np.ndarray
    L3: np.ndarray
    chi: float
    k: np.ndarray

    @staticmethod
    def from_table(g: dict, v_max, omega_max) -> SaturatedGains:
        """From a table of gains {L1, L2, L3, chi} (a scenario's ``gains``, a gain file's) and the limits."""
        return SaturatedGains.make(g["L1"], g["L2"], g["L3"], g["chi"], v_max, omega_max)

    @staticmethod
    def make(L1, L2, L3, chi, v_max, omega_max) -> SaturatedGains:
        pd = validate.positive_definite
        return SaturatedGains(pd("L1", validate.square("L1", L1, 3)), pd("L2", validate.square("L2", L2, 3)),
                              pd("L3", validate.square("L3", L3, 3)), validate.positive("chi", chi),
                              np.array([validate.positive("v_max", v_max), validate.positive("omega_max", omega_max)]))


def soft_saturation(z0, k, unit_slope: bool = True):
    """(4.26) 2 k / pi arctan(z0), strictly inside (-k, k).

    As printed its slope at 0 is 2k/pi (0.22 for k = 0.35), so z_c != z_0 even far from the
    limits; ``unit_slope`` (default) uses 2 k / pi arctan(pi z0 / (2 k)), which has slope 1 at 0,
    the same limits and smoothness (docs/deviations.md).

    Parameters
    ----------
    z0 : casadi.SX
        Unsaturated command (m/s or rad/s).
    k : casadi.SX or float
        The limit, same units.
    unit_slope : bool, optional
        Rescale (4.26) to slope 1 at 0.
    """
    k = ca.DM(k)
    return 2 * k / np.pi * ca.atan(np.pi * z0 / (2 * k) if unit_slope else z0)


def saturated(g: SaturatedGains, e, eta, z_r, unit_slope: bool = True, nominal=None, h=None, n=None,
              saturation=None):
    """(4.26)-(4.30): returns (z_c, eta', z_0, residual of (4.30)).

    The auxiliary system (4.27) cancels the saturation's effect Delta z = z_c - z_0 in V1' of (4.29),
    and z_0 of (4.30) makes the rest -e'L_2 e - e'L_3 eta; the residual r of the least-squares (4.30)
    is what (4.29) keeps of it, e'r.

    ``nominal``: None for the least-squares z_0 of (4.30); or a nominal law's z_0 (e.g.
    :func:`kanayama`) to saturate instead -- the residual of (4.30) is then reported for it.
    ``h``, ``n``: the barrier-Lyapunov replacements of G_e and F_e ((5.13), (5.15)), which turn
    (4.27)/(4.30) into (5.12)/(5.17).  ``saturation``: a callable z_0 -> z_c replacing (4.26).

    Parameters
    ----------
    g : SaturatedGains
        The gains.
    e : (3,) casadi.SX
        Tracking error (4.21) [m, m, rad].
    eta : (3,) casadi.SX
        State of the auxiliary system (4.27).
    z_r : (2,) casadi.SX
        Reference velocities [m/s, rad/s].
    unit_slope : bool, optional
        Rescale (4.26) to slope 1 at 0.
    nominal : (2,) casadi.SX, optional
        A nominal law's z_0 [m/s, rad/s] to saturate instead of (4.30)'s.
    h : casadi.SX, optional
        Replacement of G_e ((5.13)).
    n : casadi.SX, optional
        Replacement of F_e ((5.15)).
    saturation : callable, optional
        z_0 -> z_c replacing (4.26).
    """
    F_e, G_e = kanayama_terms(e, z_r)
    if h is not None:
        G_e, F_e = h, n
    D = ca.DM
    rhs = -ca.mtimes(D(g.L2), e) - ca.mtimes(D(g.L3), eta) - F_e
    z0 = ca.solve(ca.mtimes(G_e.T, G_e), ca.mtimes(G_e.T, rhs)) if nominal is None else nominal
    residual = ca.mtimes(G_e, z0) - rhs
    z_c = soft_saturation(z0, g.k, unit_slope) if saturation is None else saturation(z0)
    dz = z_c - z0
    n2 = ca.dot(eta, eta)
    push = ca.fabs(ca.mtimes([e.T, G_e, dz])) * eta / ca.fmax(n2, 1e-300)  # (eta^T)^+ |e^T G_e dz|
    eta_dot = ca.if_else(ca.sqrt(n2) >= g.chi, -ca.mtimes(D(g.L1), eta) - push, ca.SX.zeros(3))
    return z_c, eta_dot, z0, residual


SIGMA_RANGE = (1e-6, 1e6)   # the sigma searched by rho_condition


def rho_condition(L1, L2, L3, factor: float = 0.5) -> dict:
    """Decay rate rho of (4.33) over sigma in SIGMA_RANGE with the factor 0.5 of (4.33) (``factor=1``:
    the conditions (4.34) as printed): the sigma interval where both terms are positive, the best
    sigma and rho = max over sigma of min(2 g1(sigma), 2 g2(sigma)), with
    g1 = lambda_min(L1 - f sigma^-1 L3'L3) and g2 = lambda_min(L2) - f sigma (symmetric parts).

    Closed form: g1 never decreases in sigma (L3'L3 >= 0) and g2 falls linearly, so the minimum is
    largest where they cross (found by bisection on log sigma, or at an end of the range); g2 > 0 for
    sigma < lambda_min(L2)/f and g1 > 0 for sigma > f mu, mu the largest eigenvalue of the pencil
    (L3'L3, L1) (never, unless L1 > 0).  Memoised per gain set: scenarios and checks ask it repeatedly.

    Parameters
    ----------
    L1, L2, L3 : (3, 3) array_like
        Gains of (4.27)-(4.30) [1/s].
    factor : float, optional
        The factor f of (4.33) (0.5) or (4.34) as printed (1).
    """
    key = tuple(np.ascontiguousarray(a, float).reshape(3, 3).tobytes() for a in (L1, L2, L3))
    out = dict(_rho_condition(key, float(factor)))
    if out["sigma_interval"] is not None:
        out["sigma_interval"] = list(out["sigma_interval"])
    return out


@functools.lru_cache(maxsize=256)
def _rho_condition(key: tuple[bytes, bytes, bytes], factor: float) -> tuple:
    L1, L2, L3 = (np.frombuffer(b).reshape(3, 3) for b in key)
    L1, L2 = 0.5 * (L1 + L1.T), 0.5 * (L2 + L2.T)
    S = L3.T @ L3
    l2 = float(np.linalg.eigvalsh(L2)[0])

    def g1(s):
        return float(np.linalg.eigvalsh(L1 - factor / s * S)[0])

    lo, hi = SIGMA_RANGE
    if g1(lo) >= l2 - factor * lo:     # g1 >= g2 throughout: the minimum is g2, largest at the low end
        s_best = lo
    elif g1(hi) <= l2 - factor * hi:   # g1 <= g2 throughout: the minimum is g1, largest at the high end
        s_best = hi
    else:
        a, b = np.log(lo), np.log(hi)
        for _ in range(80):            # g1 - g2 increases strictly: one sign change
            m = 0.5 * (a + b)
            a, b = (m, b) if g1(np.exp(m)) < l2 - factor * np.exp(m) else (a, m)
        s_best = float(np.exp(0.5 * (a + b)))
    rho = 2.0 * min(g1(s_best), l2 - factor * s_best)
    try:
        C = np.linalg.cholesky(L1)
        Ci = np.linalg.inv(C)
        left = factor * float(np.linalg.eigvalsh(Ci @ S @ Ci.T)[-1])
    except np.linalg.LinAlgError:      # L1 not positive definite: g1 <= lambda_min(L1) <= 0
        left = np.inf
    left, right = max(left, lo), min(l2 / factor, hi)
    if not left < right:
        return (("holds", False), ("sigma_interval", None), ("sigma_best", None), ("rho", rho))
    return (("holds", True), ("sigma_interval", (left, right)), ("sigma_best", s_best), ("rho", rho))


def sine_saturation(z0, limit):
    """(5.8), continuous reading: limit sin(pi z0 / (2 limit)) for |z0| <= limit, +-limit beyond.

    As printed the outer branch is limit sin(z0), which jumps at |z0| = limit (limit sin(limit)
    instead of limit); the reading here is C^1 (both one-sided slopes vanish at the joint).

    Parameters
    ----------
    z0 : casadi.SX
        Unsaturated command (m/s or rad/s).
    limit : casadi.SX or float
        The limit, same units.
    """
    lim = ca.DM(limit)
    inner = lim * ca.sin(np.pi * z0 / (2 * lim))
    return ca.if_else(ca.fabs(z0) <= lim, inner, lim * ca.sign(z0))


def barrier_terms(e, G_e, F_e, constraints, S):
    """h and n of (5.13) and (5.15) for a sum of barriers, V1 = (1/2 + sum_k 1/(2 g_k)) e'e + eta'eta/2:
    the terms of V1' = eta'eta' + e'(h z + n) in (5.14), one barrier's derivative per zone.

    ``constraints``: list of (g_k, dg_k/dxi (1x2), dg_k/dxi_p xi_p' (scalar)) expressions.

    Parameters
    ----------
    e : (3,) casadi.SX
        Tracking error (4.21) [m, m, rad].
    G_e : casadi.SX
        G_e of (4.22).
    F_e : casadi.SX
        F_e of (4.22).
    constraints : list of tuple
        (g_k, dg_k/dxi (1x2) [1/m], dg_k/dxi_p xi_p' [1/s]) per zone.
    S : casadi.SX
        The map from z to xi' [m/s per unit of z].
    """
    inv = sum(1 / gk for gk, _, _ in constraints)
    h = (1 + inv) * G_e - sum(ca.mtimes(e, ca.mtimes(dg, S)) / (2 * gk**2) for gk, dg, _ in constraints)
    n = -sum(e * dgp / (2 * gk**2) for gk, _, dgp in constraints) + (1 + inv) * F_e
    return h, n


def lyapunov(e, eta):
    """The Lyapunov candidate of Theorem 2, (4.28): V1 = e'e/2 + eta'eta/2.

    Parameters
    ----------
    e : (3,) casadi.SX
        Tracking error (4.21) [m, m, rad].
    eta : (3,) casadi.SX
        State of the auxiliary system (4.27).
    """
    return 0.5 * ca.dot(e, e) + 0.5 * ca.dot(eta, eta)


def barrier_lyapunov_candidate(e, eta, gs):
    """The barrier-Lyapunov candidate of Theorem 4, (5.11): V1 = (1/2 + sum_k 1/(2 g_k)) e'e
    + eta'eta/2 for the barriers ``gs`` = [g_k(xi, t)] of (5.9), one term per zone (no zone: (4.28)).

    Parameters
    ----------
    e : (3,) casadi.SX
        Tracking error (4.21) [m, m, rad].
    eta : (3,) casadi.SX
        State of the auxiliary system (5.12).
    gs : list of casadi.SX
        Barriers g_k(xi, t) of (5.9), dimensionless.
    """
    return (0.5 + sum(0.5 / g for g in gs)) * ca.dot(e, e) + 0.5 * ca.dot(eta, eta)


def barrier_lyapunov(g: SaturatedGains, t, p, e, eta, z_r, gs):
    """(5.12)-(5.17): the barrier-Lyapunov kinematic law for the pose ``p`` (symbolic), the Kanayama
    error ``e`` (4.21), the auxiliary state ``eta`` and the barriers ``gs`` = [g_k(xi, t)] of (5.9),
    expressions of the position xi = p[0:2] and the time t.  The terms h (5.13) and n (5.15) come
    from the barriers by differentiation; returns (z_c, eta', z_0, residual of (5.17)) as
    :func:`saturated` does, with the sine saturation (5.8).  With (5.12), V1' of (5.14) becomes the bound
    (5.16), which z_0 of (5.17) makes -eta'L_1 eta - e'L_2 e - e'L_3 eta.

    Parameters
    ----------
    g : SaturatedGains
        The gains.
    t : casadi.SX
        Time [s].
    p : (3,) casadi.SX
        Pose [x [m], y [m], theta [rad]].
    e : (3,) casadi.SX
        Tracking error (4.21) [m, m, rad].
    eta : (3,) casadi.SX
        State of the auxiliary system (5.12).
    z_r : (2,) casadi.SX
        Reference velocities [m/s, rad/s].
    gs : list of casadi.SX
        Barriers g_k(xi, t) of (5.9), dimensionless.
    """
    xi = p[0:2]
    F_e, G_e = kanayama_terms(e, z_r)
    S = ca.mtimes(ca.horzcat(ca.DM.eye(2), ca.DM.zeros(2, 1)), H_matrix(p[2]))   # xi' = S z
    h, n = barrier_terms(e, G_e, F_e, [(gk, ca.jacobian(gk, xi), ca.jacobian(gk, t)) for gk in gs], S)
    return saturated(g, e, eta, z_r, h=h, n=n, saturation=lambda z0: sine_saturation(z0, g.k))
