r"""The differential-drive mobile robot of chapters 4-5, written once as CasADi expressions.

Kinematics (4.1)-(4.4): p' = H(p) z with p = [x, y, theta], z = [v, omega].
Dynamics (4.5)-(4.8): M p'' + C p' + G + F = B u + J^T lambda with J p' = 0, J = [sin, -cos, 0].
Reduced model (4.9): M_1 z' + C_1 z + G_1 + F_1 = tau = B_1 u with M_1 = H^T M H,
C_1 = H^T (M H' + C H), G_1 = H^T G, F_1 = H^T F, B_1 = H^T B -- all by differentiation.
Kanayama error (4.21) and its dynamics (4.22)-(4.23); the reference pose of a path (4.18)-(4.20).

The default robot is the one of section 5.5 (M = diag(m0, m0, I0), C = G = F = 0,
B = [[cos, cos], [sin, sin], [l/2, -l/2]] / r); viscous friction and a slope are optional,
for robustness runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import validate


@dataclass(frozen=True)
class RobotParameters:
    """Mass m0 [kg], yaw inertia I0 [kg m^2], wheel separation l [m], wheel radius r [m],
    viscous friction [N s/m, N m s] on (v, omega), and a slope [rad] along +x (gravity term).

    Parameters
    ----------
    m0 : float, optional
        Mass [kg], > 0.
    I0 : float, optional
        Yaw inertia [kg m^2], > 0.
    l : float, optional
        Wheel separation [m], > 0.
    r : float, optional
        Wheel radius [m], > 0.
    friction_v : float, optional
        Viscous friction on v [N s/m], >= 0.
    friction_omega : float, optional
        Viscous friction on omega [N m s], >= 0.
    slope : float, optional
        Inclination of the floor along +x [rad].
    """

    m0: float = 2.0
    I0: float = 0.5
    l: float = 0.09
    r: float = 0.02
    friction_v: float = 0.0
    friction_omega: float = 0.0
    slope: float = 0.0

    def __post_init__(self):
        for name in ("m0", "I0", "l", "r"):
            object.__setattr__(self, name, validate.positive(f"robot.{name}", getattr(self, name)))
        for name in ("friction_v", "friction_omega"):
            object.__setattr__(self, name, validate.positive(f"robot.{name}", getattr(self, name), allow_zero=True))


def path_reference(xi, t):
    """(4.18)-(4.20): the pose p_r = [xi, theta_r] and velocities z_r = [v_r, omega_r] that make the
    unicycle follow the planar path ``xi(t)`` (a CasADi expression of the symbol ``t``), by
    differentiation: v_r = |xi'|, theta_r = atan2(y', x'), omega_r = (x' y'' - y' x'') / v_r^2.

    Parameters
    ----------
    xi : CasADi (2,) expression of ``t``: the path's position [m].
    t : the CasADi time symbol [s].

    Returns
    -------
    (p_r, z_r) : the pose [x, y, theta] in [m, m, rad] and the velocities [v, omega] in [m/s, rad/s].
    """
    d1 = ca.jacobian(xi, t)
    d2 = ca.jacobian(d1, t)
    v_r = ca.norm_2(d1)
    th_r = ca.atan2(d1[1], d1[0])
    w_r = (d1[0] * d2[1] - d1[1] * d2[0]) / (v_r**2)
    return ca.vertcat(xi, th_r), ca.vertcat(v_r, w_r)


def sine_reference(t, speed: float, phase: float = 0.0):
    """The sine path of (4.46) and (5.6), x_r = c t, y_r = sin(c t + phase), as p_r, z_r of
    :func:`path_reference`.

    Parameters
    ----------
    t : the CasADi time symbol [s].
    speed : c [m/s] (the path's speed along x).
    phase : the sine's phase [rad].
    """
    return path_reference(ca.vertcat(speed * t, ca.sin(speed * t + phase)), t)


@dataclass
class Unicycle:
    """Symbolic robot; the Functions, built once from one set of expressions (:func:`_build`), are its attributes below.

    Parameters
    ----------
    params : RobotParameters, optional
        The true parameters [kg, kg m^2, m, N s/m, N m s, rad].
    """

    params: RobotParameters = field(default_factory=RobotParameters)
    #: p -> H(p) of (4.3)
    H: ca.Function = field(init=False, repr=False)
    #: (p, z) -> p' = H z, (4.1)-(4.4)
    kinematics: ca.Function = field(init=False, repr=False)
    #: (p, p') -> M, C, G, F, B, J of (4.5)-(4.8)
    model: ca.Function = field(init=False, repr=False)
    #: (p, z) -> M_1, C_1, G_1, F_1, B_1 of the reduced model (4.9), and M_1'
    reduced: ca.Function = field(init=False, repr=False)
    #: (p_r, p, z_r, z) -> e (4.21), e' by differentiation, and F_e + G_e z of (4.22)-(4.23)
    kanayama: ca.Function = field(init=False, repr=False)

    def __post_init__(self):
        for name, fn in _build(self.params).items():
            setattr(self, name, fn)

    def acceleration(self, p, z, tau):
        """z' of the reduced model (4.9), M_1 z' + C_1 z + G_1 + F_1 = tau, at the pose p and velocities z under the
        generalised force tau = [force N, moment N m] (CasADi expressions)."""
        M1, C1, G1, F1, _, _ = self.reduced(p, z)
        return ca.solve(M1, tau - ca.mtimes(C1, z) - G1 - F1)


def H_matrix(theta):
    """(4.3): p' = H(theta) z for the pose p = [x, y, theta] and z = [v, omega].

    Parameters
    ----------
    theta : the heading [rad] (CasADi scalar).
    """
    return ca.vertcat(ca.horzcat(ca.cos(theta), 0), ca.horzcat(ca.sin(theta), 0), ca.horzcat(0, 1))


def kanayama_error(p_r, p):
    """(4.21): e = R(theta) (p_r - p), the reference's pose in the robot's frame.

    Parameters
    ----------
    p_r, p : the reference's and the robot's poses [x, y, theta] in [m, m, rad] (CasADi (3,)).
    """
    th = p[2]
    Rm = ca.vertcat(ca.horzcat(ca.cos(th), ca.sin(th), 0), ca.horzcat(-ca.sin(th), ca.cos(th), 0),
                    ca.horzcat(0, 0, 1))
    return ca.mtimes(Rm, p_r - p)


def kanayama_terms(e, z_r):
    """F_e, G_e of (4.22)-(4.23): e' = F_e + G_e z.

    Parameters
    ----------
    e : the Kanayama error (4.21) [m, m, rad].
    z_r : the reference's velocities [v_r, omega_r] in [m/s, rad/s].
    """
    F_e = ca.vertcat(z_r[0] * ca.cos(e[2]), z_r[0] * ca.sin(e[2]), z_r[1])
    G_e = ca.vertcat(ca.horzcat(-1, e[1]), ca.horzcat(0, -e[0]), ca.horzcat(0, -1))
    return F_e, G_e


def _build(pr: RobotParameters) -> dict:
    p, pd, z = ca.SX.sym("p", 3), ca.SX.sym("pd", 3), ca.SX.sym("z", 2)
    th = p[2]
    H = H_matrix(th)
    M = ca.diag(ca.vertcat(pr.m0, pr.m0, pr.I0))
    C = ca.SX.zeros(3, 3)
    G = ca.vertcat(pr.m0 * 9.81 * np.sin(pr.slope), 0, 0)
    # viscous friction on the body velocities, mapped to p': F = H diag(f_v, f_w) H^T p' (H^T F = f z)
    Fr = ca.mtimes([H, ca.diag(ca.vertcat(pr.friction_v, pr.friction_omega)), H.T, pd])
    B = ca.vertcat(ca.horzcat(ca.cos(th), ca.cos(th)), ca.horzcat(ca.sin(th), ca.sin(th)),
                   ca.horzcat(pr.l / 2, -pr.l / 2)) / pr.r
    J = ca.horzcat(ca.sin(th), -ca.cos(th), 0)
    pd_z = ca.mtimes(H, z)
    Hd = ca.reshape(ca.jtimes(ca.vec(H), p, pd_z), 3, 2)
    M1 = ca.mtimes([H.T, M, H])
    C1 = ca.mtimes(H.T, ca.mtimes(M, Hd) + ca.mtimes(C, H))
    G1 = ca.mtimes(H.T, G)
    F1 = ca.mtimes(H.T, ca.substitute(Fr, pd, pd_z))
    B1 = ca.mtimes(H.T, B)
    M1d = ca.reshape(ca.jtimes(ca.vec(M1), p, pd_z), 2, 2)
    p_r, z_r = ca.SX.sym("p_r", 3), ca.SX.sym("z_r", 2)
    e = kanayama_error(p_r, p)
    e_dot = ca.jtimes(e, ca.vertcat(p_r, p), ca.vertcat(ca.mtimes(H_matrix(p_r[2]), z_r), pd_z))
    F_e, G_e = kanayama_terms(e, z_r)
    F = ca.Function
    return {
        "H": F("H", [p], [H], ["p"], ["H"]),
        "kinematics": F("kinematics", [p, z], [pd_z], ["p", "z"], ["pd"]),
        "model": F("model", [p, pd], [M, C, G, Fr, B, J], ["p", "pd"], ["M", "C", "G", "F", "B", "J"]),
        "reduced": F("reduced", [p, z], [M1, C1, G1, F1, B1, M1d], ["p", "z"],
                     ["M_1", "C_1", "G_1", "F_1", "B_1", "M_1_dot"]),
        "kanayama": F("kanayama", [p_r, p, z_r, z], [e, e_dot, F_e + ca.mtimes(G_e, z)],
                      ["p_r", "p", "z_r", "z"], ["e", "e_dot", "e_dot_4_22"]),
    }
