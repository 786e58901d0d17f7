r"""The planar two-link arm of chapters 2-3, written once as CasADi expressions.

Joint space (3.2): M(q) q'' + C(q, q') q' + G(q) = tau + J^T(q) f.
Cartesian space (3.3)-(3.4): M_R x'' + C_R x' + G_R = u + f with

.. math::
    M_R = J^{-T} M J^{-1},\quad C_R = J^{-T}(C - M J^{-1}\dot J)J^{-1},\quad G_R = J^{-T} G.

The Lagrangian is written per link with the parameters that enter it linearly,
Psi = [h1, J1, m2, h2, J2] (h_i = m_i l_ci first moment, J_i = I_i + m_i l_ci^2 inertia about
joint i), so M, C (Christoffel form) and G follow by differentiation and the regressor of
Property 3 (3.5) is Y = d(M_R a + C_R b + G_R)/dPsi.  Gravity acts along -y with ``g``
(0: the arm moves in a horizontal plane).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError

PSI_NAMES = ("h1", "J1", "m2", "h2", "J2")
#: :meth:`TwoLinkArm.identify` refits without the samples whose residual exceeds TRIM median residuals,
#: until none changes side (at most TRIM_PASSES refits)
TRIM = 10.0
TRIM_PASSES = 10


@dataclass(frozen=True)
class ArmParameters:
    """Link masses [kg], lengths [m], inertias about the centre of mass [kg m^2], centre-of-mass
    distances from the joint [m] (default l/2) and gravity [m/s^2] along -y (default 0).

    Parameters
    ----------
    m1, m2 : float
        Masses of links 1 and 2 [kg], > 0.
    l1, l2 : float
        Lengths of links 1 and 2 [m], > 0.
    I1, I2 : float
        Inertias of links 1 and 2 about their centres of mass [kg m^2], > 0.
    lc1, lc2 : float, optional
        Distances from each joint to its link's centre of mass [m]; default half the link's length.
    g : float, optional
        Gravitational acceleration along -y [m/s^2]; default 0 (the horizontal plane).
    """

    m1: float
    m2: float
    l1: float
    l2: float
    I1: float
    I2: float
    lc1: float | None = None
    lc2: float | None = None
    g: float = 0.0

    def __post_init__(self):
        for name in ("m1", "m2", "l1", "l2", "I1", "I2"):
            object.__setattr__(self, name, validate.positive(f"arm.{name}", getattr(self, name)))
        for name, l in (("lc1", self.l1), ("lc2", self.l2)):
            v = getattr(self, name)
            object.__setattr__(self, name, l / 2 if v is None else validate.positive(f"arm.{name}", v))
        object.__setattr__(self, "g", validate.positive("arm.g", self.g, allow_zero=True))

    @property
    def psi(self) -> np.ndarray:
        """True parameter vector Psi = [h1, J1, m2, h2, J2] of Property 3."""
        return np.array([self.m1 * self.lc1, self.I1 + self.m1 * self.lc1**2, self.m2,
                         self.m2 * self.lc2, self.I2 + self.m2 * self.lc2**2])


TABLE_3_1 = ArmParameters(m1=2.0, m2=0.85, l1=0.4, l2=0.4, I1=0.02, I2=0.02)
TABLE_3_2 = ArmParameters(m1=0.32, m2=0.44, l1=0.35, l2=0.35, I1=0.01, I2=0.02)
ARM_2_3_1 = ArmParameters(m1=2.0, m2=2.0, l1=0.2, l2=0.2, I1=0.027, I2=0.027, lc1=0.1, lc2=0.1)


@dataclass
class TwoLinkArm:
    """Symbolic two-link arm; every Function takes Psi as an input so that the plant uses the
    true parameters and a controller its estimate.  The Functions, built once from one set of
    expressions (:func:`_build`), with their named inputs and outputs, are its attributes below.

    Parameters
    ----------
    params : ArmParameters
        The true link parameters [kg, m, kg m^2, m/s^2]; they give the true Psi that the plant uses.
    """

    params: ArmParameters
    #: q -> x: forward kinematics [m] (the end effector)
    fk: ca.Function = field(init=False, repr=False)
    #: q -> J: the Jacobian dx/dq of (3.3)-(3.4)
    jacobian: ca.Function = field(init=False, repr=False)
    #: (q, q') -> J'
    jacobian_dot: ca.Function = field(init=False, repr=False)
    #: (q, q', Psi) -> M, C, G of the joint equation (3.2)
    joint_model: ca.Function = field(init=False, repr=False)
    #: (q, q', Psi) -> M_R, C_R, G_R of (3.4) and M_R'
    cartesian_model: ca.Function = field(init=False, repr=False)
    #: (a, b, q', q) -> Y of (3.5): M_R a + C_R b + G_R = Y Psi
    regressor: ca.Function = field(init=False, repr=False)
    #: (a, b, q', q) -> Y_joint: M a + C b + G = Y_joint Psi, (3.2) in joint space
    joint_regressor: ca.Function = field(init=False, repr=False)
    #: (q, q', tau, f, Psi) -> q'': (3.2) solved for q'' with the contact force f
    forward_dynamics: ca.Function = field(init=False, repr=False)
    #: (q, q', Psi) -> kinetic + potential energy [J]
    energy: ca.Function = field(init=False, repr=False)

    def __post_init__(self):
        for name, fn in _build(self.params).items():
            setattr(self, name, fn)

    @property
    def psi(self) -> np.ndarray:
        return self.params.psi

    def identify(self, q, qd, tau, f, dt: float) -> np.ndarray | None:
        """Psi from runs sampled every ``dt`` [s]: lists (one array (N+1, 2) per run) of q, q', the
        joint torque tau and the contact force f.  Least squares on the joint equation (3.2),
        Y_joint(q'', q', q', q) Psi = tau + J^T f, with q'' the five-point central difference of q'
        (error O(dt^4), since in contact the arm's higher derivatives are large).  Samples whose
        stencil spans a change of contact (f = 0 or not) are left out, since the force, and with it
        q'', has a kink there.  Only combinations of Psi enter (3.2) (with g = 0, h1 not at all; J1
        and m2 only as J1 + m2 l1^2), so the minimum-norm solution is returned: it differs from the
        true Psi only where M, C and G do not.  Then the samples whose residual exceeds TRIM times
        the median are left out and Psi refitted, until the kept set stops changing: in a violent
        transient (a run that starts inside a stiff field) no difference quotient at dt is the
        derivative, and those few samples could turn a fitted inertia negative.  None when no run
        has a usable sample."""
        return self.fit([self.regression_rows(*run, dt) for run in zip(q, qd, tau, f, strict=True)])

    def regression_rows(self, q, qd, tau, f, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One run's rows (Y, b) of :meth:`identify`'s least squares, two per usable sample."""
        q, qd, tau, f = (np.asarray(a, float) for a in (q, qd, tau, f))
        if len(q) < 5:
            return np.zeros((0, 5)), np.zeros(0)
        window = np.lib.stride_tricks.sliding_window_view(np.abs(f).max(axis=1) > 0, 5)
        keep = (window == window[:, :1]).all(axis=1) & np.isfinite(np.hstack([q, qd, tau, f]))[2:-2].all(axis=1)
        qdd = ((qd[:-4] - 8.0 * qd[1:-3] + 8.0 * qd[3:-1] - qd[4:]) / (12.0 * dt))[keep]
        qi, qdi, ti, fi = (a[2:-2][keep] for a in (q, qd, tau, f))
        n = len(qi)
        if n < 1:
            return np.zeros((0, 5)), np.zeros(0)
        Y = np.asarray(self.joint_regressor.map(n)(qdd.T, qdi.T, qdi.T, qi.T)).reshape(2, n, 5).transpose(1, 0, 2)
        J = np.asarray(self.jacobian.map(n)(qi.T)).reshape(2, n, 2).transpose(1, 0, 2)
        return Y.reshape(-1, 5), (ti + np.einsum("kji,kj->ki", J, fi)).ravel()

    @staticmethod
    def fit(rows) -> np.ndarray | None:
        """Psi from runs' :meth:`regression_rows`: minimum-norm least squares, refitted without the
        samples whose residual exceeds TRIM median residuals until the kept set stops changing."""
        rows = list(rows)
        if not any(len(b) for _, b in rows):
            return None
        Y, b = np.vstack([Y for Y, _ in rows]), np.concatenate([b for _, b in rows])
        kept = np.ones(len(b), bool)
        for _ in range(TRIM_PASSES + 1):
            psi = np.linalg.lstsq(Y[kept], b[kept], rcond=1e-9)[0]
            r = np.hypot(*(Y @ psi - b).reshape(-1, 2).T)
            new = np.repeat(r <= TRIM * np.median(r), 2)
            if np.array_equal(new, kept):
                break
            kept = new
        return psi

    def inverse_kinematics(self, x, elbow: float = 1.0) -> np.ndarray:
        """Joint angles reaching Cartesian ``x`` [m]; ``elbow`` = +1 or -1 picks sign(q2)."""
        p = self.params
        x = validate.vector("x", x, 2)
        c2 = (x @ x - p.l1**2 - p.l2**2) / (2 * p.l1 * p.l2)
        if abs(c2) > 1:
            raise InputError("x", f"{x.tolist()} is out of reach (|x| must be in [{abs(p.l1 - p.l2)}, {p.l1 + p.l2}])")
        q2 = elbow * np.arccos(c2)
        q1 = np.arctan2(x[1], x[0]) - np.arctan2(p.l2 * np.sin(q2), p.l1 + p.l2 * np.cos(q2))
        return np.array([q1, q2])


def _build(p: ArmParameters) -> dict:
    q, qd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2)
    psi = ca.SX.sym("psi", 5)
    h1, J1, m2, h2, J2 = (psi[i] for i in range(5))
    phi1, phi2 = q[0], q[0] + q[1]
    w1, w2 = qd[0], qd[0] + qd[1]
    e1, e2 = ca.vertcat(ca.cos(phi1), ca.sin(phi1)), ca.vertcat(ca.cos(phi2), ca.sin(phi2))
    n2 = ca.vertcat(-ca.sin(phi2), ca.cos(phi2))
    o2 = p.l1 * e1                                   # joint 2 position
    v_o2 = ca.jtimes(o2, q, qd)
    # link i: T = 1/2 m |v_o|^2 + h v_o.(w n) + 1/2 J w^2 (linear in m, h, J)
    T = 0.5 * J1 * w1**2 + 0.5 * m2 * ca.dot(v_o2, v_o2) + h2 * w2 * ca.dot(v_o2, n2) + 0.5 * J2 * w2**2
    Vg = p.g * (h1 * e1[1] + m2 * o2[1] + h2 * e2[1])
    M = ca.hessian(T, qd)[0]
    C = ca.SX.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            C[i, j] = sum(0.5 * (ca.jacobian(M[i, j], q)[k] + ca.jacobian(M[i, k], q)[j]
                                 - ca.jacobian(M[j, k], q)[i]) * qd[k] for k in range(2))
    G = ca.gradient(Vg, q)
    x = o2 + p.l2 * e2
    J = ca.jacobian(x, q)
    Jd = ca.reshape(ca.jtimes(ca.vec(J), q, qd), 2, 2)
    Ji = ca.inv(J)
    MR = ca.mtimes([Ji.T, M, Ji])
    CR = ca.mtimes([Ji.T, C - ca.mtimes([M, Ji, Jd]), Ji])
    GR = ca.mtimes(Ji.T, G)
    MRd = ca.reshape(ca.jtimes(ca.vec(MR), q, qd), 2, 2)
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    Y = ca.jacobian(ca.mtimes(MR, a) + ca.mtimes(CR, b) + GR, psi)
    Yj = ca.jacobian(ca.mtimes(M, a) + ca.mtimes(C, b) + G, psi)
    tau, f = ca.SX.sym("tau", 2), ca.SX.sym("f", 2)
    qdd = ca.solve(M, tau + ca.mtimes(J.T, f) - ca.mtimes(C, qd) - G)
    F = ca.Function
    return {
        "fk": F("fk", [q], [x], ["q"], ["x"]),
        "jacobian": F("J", [q], [J], ["q"], ["J"]),
        "jacobian_dot": F("Jdot", [q, qd], [Jd], ["q", "qd"], ["Jdot"]),
        "joint_model": F("joint_model", [q, qd, psi], [M, C, G], ["q", "qd", "psi"], ["M", "C", "G"]),
        "cartesian_model": F("cartesian_model", [q, qd, psi], [MR, CR, GR, MRd], ["q", "qd", "psi"],
                             ["M_R", "C_R", "G_R", "M_R_dot"]),
        "regressor": F("Y", [a, b, qd, q], [Y], ["a", "b", "qd", "q"], ["Y"]),
        "joint_regressor": F("Y_joint", [a, b, qd, q], [Yj], ["a", "b", "qd", "q"], ["Y"]),
        "forward_dynamics": F("qdd", [q, qd, tau, f, psi], [qdd], ["q", "qd", "tau", "f", "psi"], ["qdd"]),
        "energy": F("energy", [q, qd, psi], [T + Vg], ["q", "qd", "psi"], ["E"]),
    }


#: the parameter sets of the thesis by name (Table 3.1, Table 3.2, the chapter-2 arm of 2.3.1)
NAMED = {"table-3.1": TABLE_3_1, "table-3.2": TABLE_3_2, "chapter-2": ARM_2_3_1}


def resolve(arm) -> TwoLinkArm:
    """A :class:`TwoLinkArm` given one, or the named parameter set (``NAMED``).

    Parameters
    ----------
    arm : TwoLinkArm or str
        An arm, returned as it is, or the name of one of the parameter sets in ``NAMED``.
    """
    if isinstance(arm, TwoLinkArm):
        return arm
    if not isinstance(arm, str) or arm not in NAMED:
        raise InputError("arm", f"must be a TwoLinkArm or one of {', '.join(NAMED)}; got {arm!r}")
    return TwoLinkArm(NAMED[arm])
