"""Feasibility of the unicycle's CBF filter, certified: over a band around a zone, the best command within the box
meets the barrier condition, so the QP never needs its relaxation there.

The filter's own rows (:attr:`ricl.controllers.safety_filter.SafetyFilter.rows_function`: h, A = L_g h and b, with
A u >= b the condition h' + gamma h >= 0) give the margin of the best command in closed form,
F = max_{u_min <= u <= u_max} A u - b = sum_j (A_j (u_max,j + u_min,j) + |A_j| (u_max,j - u_min,j)) / 2 - b,
and the QP is feasible without slack exactly where F >= 0.  The band is written in coordinates where it is a box:
the look-ahead point at xi_l = c + rho L^-T [cos phi, sin phi] (Q = L L', so |xi_l - c|_Q = rho) with the heading
theta, the robot's centre behind it, so rho in [R_eff + h_lo, R_eff + h_hi] is h in [h_lo, h_hi].  ricl.certify
then proves -F <= 0 over (rho, phi, theta), or returns a state where the filter must relax.

One zone at a time: with several zones the QP needs one command meeting every row, which a zone's own margin does
not decide; that joint feasibility is only sampled (the ``cbf.solver`` claims along runs).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.verify.certify.search import Certificate, certify

#: the names of the band's coordinates, in the order of the certified function's input
BAND_STATE = ["rho", "phi", "theta"]


def best_command_margin(filt, human: int = 0, t: float = 0.0):
    """(F, z, R_eff, pose): the best command's margin F(rho, phi, theta) of human ``human``'s row of the filter
    ``filt`` (a :class:`ricl.controllers.unicycle_cbf.UnicycleSafetyFilter`) at time ``t``, the symbol
    z = [rho, phi, theta], the radius R_eff of |xi_l - c|_Q where h = 0, and the robot's pose as a function of z."""
    p_all = filt.parameters(t)
    size = p_all.size // filt.n_humans
    q = np.asarray(p_all[human * size:(human + 1) * size], float)
    center, Q = q[0:2], np.array([[q[4], q[5]], [q[5], q[6]]])
    radius = float(q[7])
    inflation = filt.lookahead * float(np.sqrt(np.linalg.eigvalsh(Q).max()))
    z = ca.SX.sym("z", 3)
    rho, phi, theta = z[0], z[1], z[2]
    L = np.linalg.cholesky(Q)
    xi_l = ca.DM(center) + rho * ca.mtimes(ca.DM(np.linalg.inv(L).T), ca.vertcat(ca.cos(phi), ca.sin(phi)))
    pose = ca.vertcat(xi_l - filt.lookahead * ca.vertcat(ca.cos(theta), ca.sin(theta)), theta)
    # the packed rows of every zone, [h (k); vec(A) (k x 2, by columns); b (k)]: this zone's are entry ``human``
    rows = filt.qp.rows_function(ca.vertcat(pose, t, ca.DM(p_all)))
    k = filt.n_humans
    A, b = ca.vertcat(rows[k + human], rows[2 * k + human]), rows[3 * k + human]
    lo, hi = filt.qp.u_min, filt.qp.u_max
    F = sum(0.5 * (A[j] * (hi[j] + lo[j]) + ca.fabs(A[j]) * (hi[j] - lo[j])) for j in range(2)) - b
    return F, z, radius + inflation, ca.Function("pose", [z], [pose])


def certify_band(filt, band=(0.0, 0.5), *, human: int = 0, t: float = 0.0, time_limit: float = 30.0) -> Certificate:
    """Prove that the filter ``filt`` needs no relaxation for human ``human`` wherever its barrier h (of the
    look-ahead point) lies in ``band`` = (h_lo, h_hi) [m], at any heading and any bearing, at time ``t`` (the zone
    where it is then, moving as it moves): ``-F <= 0`` over (rho, phi, theta) (see the module docstring)."""
    h_lo, h_hi = (validate.number("band", b) for b in validate.vector("band", band, 2))
    if not 0.0 <= h_lo <= h_hi:
        raise InputError("band", f"must be 0 <= h_lo <= h_hi (metres outside the inflated zone); got {band!r}")
    human = validate.integer("human", human, 0)
    if human >= filt.n_humans:
        raise InputError("human", f"the filter has {filt.n_humans} zone(s); got human {human}")
    F, z, r_eff, _ = best_command_margin(filt, human, t)
    g = ca.Function("minus_best_margin", [z], [-F], ["rho_phi_theta"], ["minus_F"])
    return certify(g, [r_eff + h_lo, -np.pi, -np.pi], [r_eff + h_hi, np.pi, np.pi], strict=False,
                   time_limit=time_limit)
