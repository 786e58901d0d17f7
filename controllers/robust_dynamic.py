r"""Adaptive robust dynamic control of the reduced robot model (section 4.3.3, (4.35)-(4.40)).

.. math::
    \tau = -K e_z - \sum_j \frac{\hat\psi_j \phi_j^2}{\phi_j \|e_z\| + \sigma_j} e_z,\qquad
    \dot{\hat\psi}_j = -a_j \hat\psi_j + \frac{b_j \phi_j^2 \|e_z\|}{\phi_j \|e_z\| + \sigma_j}

with e_z = z - z_c and the regressor norms phi_j of (4.38) (spectral norms of H, H', p'
computed from the symbolic H).  a_j(t), sigma_j(t) decay to 0 (4.4: e^{-0.01 t}).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .discrete import DiscreteLaw, estimate_bounds


@dataclass(frozen=True)
class RobustGains:
    """K (2x2 SPD), b_j > 0 (4 values), and a_j(t) = sigma_j(t) = a0 e^{-decay t}.

    Parameters
    ----------
    K : (2, 2) ndarray
        Velocity-error gain of (4.39), SPD [N s/m on v, N m s/rad on omega].
    b : (4,) ndarray
        Gains b_j > 0 of (4.40).
    a0 : float
        a_j(0) = sigma_j(0), > 0.
    decay : float
        Their decay rate [1/s], > 0.
    """

    K: np.ndarray
    b: np.ndarray
    a0: float
    decay: float

    @staticmethod
    def make(K, b, a0=1.0, decay=0.01) -> RobustGains:
        b = validate.vector("b", b, 4, broadcast=True)
        if np.any(b < 1.0 / np.finfo(float).max):   # b > 0 with 1 / b finite: it weighs psi's error in V
            raise InputError("b", f"every b_j must be > 0 with a finite inverse (its Lyapunov weight), got "
                                  f"{b.tolist()}")
        return RobustGains(validate.positive_definite("K", validate.square("K", K, 2)), b,
                           validate.positive("a0", a0), validate.positive("decay", decay, allow_zero=True))


def spectral_norm(A):
    """Largest singular value of a CasADi matrix with 2 columns (closed form for A^T A, 2x2).

    Parameters
    ----------
    A : casadi.SX
        A matrix with 2 columns.
    """
    S = ca.mtimes(A.T, A)
    a, b, c = S[0, 0], S[0, 1], S[1, 1]
    return ca.sqrt(0.5 * (a + c) + ca.sqrt(0.25 * (a - c) ** 2 + b**2))


def regressor_norms(H, H_dot, p_dot, z_c, zc_dot):
    """phi_1..phi_4 of (4.38).

    Parameters
    ----------
    H : (3, 2) casadi.SX
        The kinematic map p' = H z of the pose (:func:`ricl.ocp.unicycle.H_matrix`).
    H_dot : (3, 2) casadi.SX
        Its time derivative [1/s].
    p_dot : (3,) casadi.SX
        Pose rate [m/s, m/s, rad/s].
    z_c : (2,) casadi.SX
        Kinematic command [m/s, rad/s].
    zc_dot : (2,) casadi.SX
        Its derivative [m/s^2, rad/s^2].
    """
    nH, nHd = spectral_norm(H), spectral_norm(H_dot)
    nzc = ca.norm_2(z_c)
    return ca.vertcat(nH * nH * ca.norm_2(zc_dot) + nH * nHd * nzc, nH * nH * nzc,
                      nH * ca.norm_2(p_dot) * nH * nzc, nH)


#: the power of ||e_z|| in (4.40)'s adaptation term: 1 as printed, 2 as the cancellation in (4.41) needs
ADAPTATION = {"printed": 1, "proof": 2}


def law(g: RobustGains, t, e_z, phi, psi_hat, adaptation: str = "printed"):
    """(4.39)-(4.40): returns (tau, psi_hat').

    Parameters
    ----------
    g : RobustGains
        The gains.
    t : casadi.SX
        Time [s].
    e_z : (2,) casadi.SX
        Velocity error z - z_c [m/s, rad/s].
    phi : (4,) casadi.SX
        phi_1..phi_4 of (4.38).
    psi_hat : (4,) casadi.SX
        Estimates of (4.40).
    adaptation : {"printed", "proof"}
        ``b_j phi_j^2 ||e_z||^p / (phi_j ||e_z|| + sigma_j)`` in (4.40) with p = 1 as printed, p = 2 as (4.41)
        needs (docs/deviations.md, "(4.40)"); the controller runs the printed form.
    """
    s = g.a0 * ca.exp(-g.decay * t)  # a_j = sigma_j
    nez = ca.norm_2(e_z)
    den = phi * nez + s
    gain = ca.sum1(psi_hat * phi**2 / den)
    tau = -ca.mtimes(ca.DM(g.K), e_z) - gain * e_z
    psi_dot = -s * psi_hat + ca.DM(g.b) * phi**2 * nez ** ADAPTATION[adaptation] / den
    return tau, psi_dot


def lyapunov(M1, e_z, psi_tilde, b):
    """V2 of (4.35): 1/2 e_z' M_1 e_z + 1/2 sum_j psi~_j^2 / b_j.

    Parameters
    ----------
    M1 : (2, 2) casadi.SX
        Inertia M_1 of the reduced model (4.9) [kg, kg m^2].
    e_z : (2,) casadi.SX
        Velocity error z - z_c [m/s, rad/s].
    psi_tilde : (4,) casadi.SX
        psi_hat - psi, the estimates' errors of (4.40).
    b : (4,) array_like
        The adaptation gains b_j > 0 of (4.40).
    """
    return 0.5 * ca.mtimes([e_z.T, M1, e_z]) + 0.5 * ca.sum1(psi_tilde ** 2 / ca.DM(b))


def dynamic_inputs(pose, z, z_c, zc_dot) -> tuple:
    """A dynamic unicycle controller's step() inputs, named with their sizes for
    :func:`ricl.ocp.validate.step_arguments`: pose [x, y, theta], velocities z = [v, omega], the kinematic
    command z_c and its derivative (each to be a finite vector).

    Parameters
    ----------
    pose : array_like, shape (3,)
        [x [m], y [m], theta [rad]].
    z : array_like, shape (2,)
        [v [m/s], omega [rad/s]].
    z_c : array_like, shape (2,)
        Kinematic command [m/s, rad/s].
    zc_dot : array_like, shape (2,)
        Its derivative [m/s^2, rad/s^2].
    """
    return ("pose", pose, 3), ("z", z, 2), ("z_c", z_c, 2), ("zc_dot", zc_dot, 2)


class RobustDynamicController(DiscreteLaw):
    """The adaptive robust dynamic controller (4.39)-(4.40) for a user's loop.

    ``step(t, pose, z, z_c, zc_dot, dt)`` returns the wheel-side torque tau (2,) that makes the
    actual velocities z = [v, omega] follow the kinematic command z_c (with its derivative
    zc_dot), and advances psi_hat (4,) by one RK4 step over dt with the inputs held.

    Parameters
    ----------
    K : 2x2 SPD (or scalar k for kI); (4.46): 15.
    b : b_j > 0 (scalar for all four); (4.46): 0.01.
    a0, decay : a_j(t) = sigma_j(t) = a0 exp(-decay t) [1/s]; (4.46): 1, 0.01.
    psi_hat0 : initial psi_hat (4,), default 0.
    adaptation : (4.40) "printed" (default) or in the form the proof's (4.41) needs, "proof" (:data:`ADAPTATION`,
        docs/deviations.md, "(4.40)").
    psi_bounds : [lower, upper] of psi_hat (each a number or 4 values, -inf/inf for a free side), or None (default:
        (4.40) as the thesis states it, whose leakage a_j(t) decays to 0, so psi_hat is not bounded for ever); the
        rate is projected onto that box and each step clipped to it (:mod:`ricl.controllers.projection`; the
        metric of V2's estimate term is diag(1/b_j), so the Lyapunov inequality stands if the true psi lies inside).
    """

    def __init__(self, K=15.0, b=0.01, a0: float = 1.0, decay: float = 0.01, psi_hat0=None,
                 adaptation: str = "printed", psi_bounds=None):
        from ricl.ocp.unicycle import H_matrix

        validate.one_of("adaptation", adaptation, sorted(ADAPTATION))
        self.gains = RobustGains.make(K, b, a0, decay)
        pose, z, z_c, zc_dot = (ca.SX.sym(n, k) for n, k in (("pose", 3), ("z", 2), ("z_c", 2), ("zc_dot", 2)))
        H = H_matrix(pose[2])
        H_dot = ca.jacobian(ca.vec(H), pose[2]).reshape((3, 2)) * z[1]
        phi = regressor_norms(H, H_dot, ca.mtimes(H, z), z_c, zc_dot)
        psi0 = np.zeros(4) if psi_hat0 is None else validate.vector("psi_hat0", psi_hat0, 4)
        self._compile("robust_step", [pose, z, z_c, zc_dot], psi0,
                      lambda t, psi: (*law(self.gains, t, z - z_c, phi, psi, adaptation), {"e_z": z - z_c}),
                      bounds=estimate_bounds("psi_bounds", psi_bounds, np.diag(1.0 / self.gains.b), psi0,
                                             slice(None), "diag(1/b)"))

    @property
    def psi_hat(self) -> np.ndarray:
        """The estimates psi_hat (4,) of (4.40); :meth:`reset` puts back psi_hat0."""
        return self.state

    def step(self, t: float, pose, z, z_c, zc_dot, dt: float = 1e-3) -> np.ndarray:
        return self._call(t, dt, *dynamic_inputs(pose, z, z_c, zc_dot))
