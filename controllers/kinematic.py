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

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.unicycle import H_matrix, kanayama_terms

KANAYAMA_GAINS = (10.0, 64.0, 16.0)  # k_x [1/s], k_y [1/m^2], k_th [1/m]: Kanayama et al. 1990


def kanayama(e, z_r, gains=KANAYAMA_GAINS):
    """Kanayama's tracking law [77] (no velocity limits); ``gains`` = (k_x, k_y, k_theta) > 0."""
    kx, ky, kth = (validate.positive(f"kanayama.{n}", k) for n, k in zip(("k_x", "k_y", "k_theta"), gains, strict=True))
    return ca.vertcat(z_r[0] * ca.cos(e[2]) + kx * e[0], z_r[1] + z_r[0] * (ky * e[1] + kth * ca.sin(e[2])))


@dataclass(frozen=True)
class SaturatedGains:
    """L1, L2, L3 (3x3 SPD), chi > 0 (dead zone of (4.27)), limits k = [v_max, omega_max]."""

    L1: np.ndarray
    L2: np.ndarray
    L3: np.ndarray
    chi: float
    k: np.ndarray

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


def rho_condition(L1, L2, L3, factor: float = 0.5, samples: int = 4001) -> dict:
    """Decay rate rho of (4.33) over sigma > 0 with the factor 0.5 of (4.33) (``factor=1``:
    the conditions (4.34) as printed): sigma interval where both minima are positive, the best
    sigma and rho = min(2 lambda_min(L1 - f sigma^-1 L3'L3), 2 lambda_min(L2 - f sigma)).
    Closed-form intervals; rho maximised on a log grid refined by bisection."""
    L1, L2, L3 = (np.asarray(a, float) for a in (L1, L2, L3))
    S = L3.T @ L3

    def terms(s):
        return (np.linalg.eigvalsh(L1 - factor / s * S).min(), np.linalg.eigvalsh(L2 - factor * s * np.eye(3)).min())

    grid = np.logspace(-6, 6, samples)
    vals = np.array([min(2 * a, 2 * b) for a, b in map(terms, grid)])
    ok = vals > 0
    if not ok.any():
        return {"holds": False, "sigma_interval": None, "sigma_best": None, "rho": float(vals.max())}
    i = int(np.argmax(vals))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    for _ in range(200):  # golden-section refinement of the concave-ish maximum
        a, b = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        fa, fb = (min(2 * x, 2 * y) for x, y in (terms(a), terms(b)))
        lo, hi = (a, hi) if fa < fb else (lo, b)
    s_best = 0.5 * (lo + hi)
    idx = np.where(ok)[0]

    def edge(a, b):  # bisect the sign change of rho between grid points a (one side) and b
        good_b = min(terms(b)) > 0
        for _ in range(100):
            mid = np.sqrt(a * b)
            a, b = (mid, b) if (min(terms(mid)) > 0) != good_b else (a, mid)
        return b
    left = edge(grid[idx[0] - 1], grid[idx[0]]) if idx[0] > 0 else grid[0]
    right = edge(grid[idx[-1] + 1], grid[idx[-1]]) if idx[-1] < grid.size - 1 else grid[-1]
    return {"holds": True, "sigma_interval": [float(left), float(right)],
            "sigma_best": float(s_best), "rho": float(min(2 * v for v in terms(s_best)))}


def sine_saturation(z0, limit):
    """(5.8), continuous reading: limit sin(pi z0 / (2 limit)) for |z0| <= limit, +-limit beyond.

    As printed the outer branch is limit sin(z0), which jumps at |z0| = limit (limit sin(limit)
    instead of limit); the reading here is C^1 (both one-sided slopes vanish at the joint)."""
    lim = ca.DM(limit)
    inner = lim * ca.sin(np.pi * z0 / (2 * lim))
    return ca.if_else(ca.fabs(z0) <= lim, inner, lim * ca.sign(z0))


def barrier_terms(e, G_e, F_e, constraints, S):
    """h and n of (5.13) and (5.15) for a sum of barriers, V1 = (1/2 + sum_k 1/(2 g_k)) e'e + eta'eta/2:
    the terms of V1' = eta'eta' + e'(h z + n) in (5.14), one barrier's derivative per zone.

    ``constraints``: list of (g_k, dg_k/dxi (1x2), dg_k/dxi_p xi_p' (scalar)) expressions.
    """
    inv = sum(1 / gk for gk, _, _ in constraints)
    h = (1 + inv) * G_e - sum(ca.mtimes(e, ca.mtimes(dg, S)) / (2 * gk**2) for gk, dg, _ in constraints)
    n = -sum(e * dgp / (2 * gk**2) for gk, _, dgp in constraints) + (1 + inv) * F_e
    return h, n


def lyapunov(e, eta):
    """The Lyapunov candidate of Theorem 2, (4.28): V1 = e'e/2 + eta'eta/2."""
    return 0.5 * ca.dot(e, e) + 0.5 * ca.dot(eta, eta)


def barrier_lyapunov_candidate(e, eta, gs):
    """The barrier-Lyapunov candidate of Theorem 4, (5.11): V1 = (1/2 + sum_k 1/(2 g_k)) e'e
    + eta'eta/2 for the barriers ``gs`` = [g_k(xi, t)] of (5.9), one term per zone (no zone: (4.28))."""
    return (0.5 + sum(0.5 / g for g in gs)) * ca.dot(e, e) + 0.5 * ca.dot(eta, eta)


def barrier_lyapunov(g: SaturatedGains, t, p, e, eta, z_r, gs):
    """(5.12)-(5.17): the barrier-Lyapunov kinematic law for the pose ``p`` (symbolic), the Kanayama
    error ``e`` (4.21), the auxiliary state ``eta`` and the barriers ``gs`` = [g_k(xi, t)] of (5.9),
    expressions of the position xi = p[0:2] and the time t.  The terms h (5.13) and n (5.15) come
    from the barriers by differentiation; returns (z_c, eta', z_0, residual of (5.17)) as
    :func:`saturated` does, with the sine saturation (5.8).  With (5.12), V1' of (5.14) becomes the bound
    (5.16), which z_0 of (5.17) makes -eta'L_1 eta - e'L_2 e - e'L_3 eta."""
    xi = p[0:2]
    F_e, G_e = kanayama_terms(e, z_r)
    S = ca.mtimes(ca.horzcat(ca.DM.eye(2), ca.DM.zeros(2, 1)), H_matrix(p[2]))   # xi' = S z
    h, n = barrier_terms(e, G_e, F_e, [(gk, ca.jacobian(gk, xi), ca.jacobian(gk, t)) for gk in gs], S)
    return saturated(g, e, eta, z_r, h=h, n=n, saturation=lambda z0: sine_saturation(z0, g.k))
