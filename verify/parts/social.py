"""The target social force model of chapter 4 (4.17)-(4.20), shared by the social scenarios
(``ch4_social``) and the CBF guard of the same task (``cbf``).

Reference model (4.17): m xi_r'' = f_i(xi_r, t) - (xi_r' - xi_d') / delta, with the field
evaluated at the reference xi_r (the model the robot is made to obey; the robot's own position
enters only through the tracking controller).  Pose (4.18)-(4.20): v_r = |xi_r'|,
omega_r = (x' y'' - y' x'') / (v_r^2 + v_min^2) (regularised as v_r -> 0), theta_r' = omega_r
integrated as a state, so theta_r is defined when the reference stops.  The reference state is
[xi_r (2), xi_r' (2), theta_r].
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp.errors import InputError
from ricl.ocp.proxemics import interaction_force
from ricl.verify.schema import Field, choice, nonnegative, positive

SCHEMA = {"social": {"m": 0.5, "delta": 0.01, "alpha": 1.0, "v_min": 1e-3},
          "desired": {"kind": "sine", "speed": 0.1}}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    "social.m": Field("kg", "m of the target social force model (4.17)", positive),
    "social.delta": Field("s", "relaxation time delta of (4.17)", positive),
    "social.alpha": Field(None, "alpha of the proxemics fields, N m^3 in (4.14), N/m in (4.15) (0: no field)",
                          nonnegative),
    "social.v_min": Field("m/s", "regularises omega_r of (4.19) as the reference stops (ricl's)", positive),
    "desired.kind": Field(None, "xi_d: 'sine' ((4.46)) or 'human' (follow humans.0)",
                          choice("sine", "human", what=" ((4.46), or follow humans.0)")),
    "desired.speed": Field("m/s", "c of the desired sine path (4.46)", positive),
}


def desired(cfg, humans, t):
    d = cfg["desired"]
    if d["kind"] == "sine":
        c = float(d["speed"])
        return ca.vertcat(c * t, ca.sin(c * t))
    if not humans:
        raise InputError("desired.kind", "'human' needs at least one human to follow")
    return humans[0].position(t)


def social_reference(cfg, humans, t, ref_state):
    """The target social force model (4.17) and pose reference (4.18)-(4.20) on the reference state
    [xi_r (2), xi_r' (2), theta_r]: returns p_r, z_r, the state's derivative, xi_d, xi_d', f_i."""
    soc = cfg["social"]
    m, delta, alpha, vmin = (float(soc[k]) for k in ("m", "delta", "alpha", "v_min"))
    xr, xr_d, th_r = ref_state[0:2], ref_state[2:4], ref_state[4]
    xd = desired(cfg, humans, t)
    xd_d = ca.jacobian(xd, t)
    f_i = interaction_force(humans, xr, t, alpha)
    xr_dd = (f_i - (xr_d - xd_d) / delta) / m                                       # (4.17)
    v_r = ca.norm_2(xr_d)
    w_r = (xr_d[0] * xr_dd[1] - xr_d[1] * xr_dd[0]) / (v_r**2 + vmin**2)
    return ca.vertcat(xr, th_r), ca.vertcat(v_r, w_r), ca.vertcat(xr_d, xr_dd, w_r), xd, xd_d, f_i


def initial_reference(cfg, humans, pose=None) -> np.ndarray:
    """[xi_r(0), xi_r'(0), theta_r(0)]: at the robot's position when ``pose`` is given (else at
    xi_d(0)), moving with the desired velocity."""
    t = ca.SX.sym("t")
    xd = desired(cfg, humans, t)
    x0, v0 = (np.asarray(v).ravel() for v in ca.Function("xd0", [t], [xd, ca.jacobian(xd, t)])(0.0))
    if pose is not None:
        x0 = np.asarray(pose, float)[:2].copy()
    return np.concatenate([x0, v0, [np.arctan2(v0[1], v0[0])]])


