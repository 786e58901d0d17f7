r"""CBF safety filter for an arm's joint torques: Cartesian workspace limits (half-planes, or half-spaces
for a spatial arm, n_j' x(q) <= d_j for the end effector) and a torque box, on the rigid-body model (3.1).

A position barrier h(q) = d - n' x(q) has relative degree 2 in tau, so the filter uses the
second-order (exponential) CBF psi = h' + alpha_1 h >= 0 with psi' >= -alpha_2 psi: the safe set
{h >= 0, psi >= 0} is forward invariant when it contains the initial state (at rest inside the
workspace, psi = alpha_1 h > 0).  With x' = J q', h' = -n' J q' and
q'' = M^-1 (tau + J' f - C q' - G), psi' is affine in tau; the Lie derivatives are taken from the
symbolic arm model by :class:`ricl.controllers.safety_filter.SafetyFilter`.

The filter needs the arm's model: ``psi`` (the parameter vector Psi of (3.5)) defaults to the
arm's own parameters (a model-based filter in simulation; on a robot, the identified ones).  The
interaction force f is a run-time parameter, the measured force of the step (held: its rate is
not known to the filter, so the CBF condition is exact only while f changes slowly).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.arm import TwoLinkArm, resolve
from ricl.ocp.errors import InputError
from ricl.ocp.urdf import SerialArm

from .safety_filter import FilterResult, SafetyFilter


class ArmWorkspaceFilter:
    """Keep the end effector in {x : n_j' (x - x_home) <= d_j} with |tau_i| <= tau_max.

    Parameters
    ----------
    arm : :class:`ricl.ocp.arm.TwoLinkArm`, or "table-3.1" (default), "table-3.2", "chapter-2", or a
        :class:`ricl.ocp.urdf.SerialArm` (n joints, a 3-D tip position).
    planes : list of (n, d): outward normal n (the tip's dimension m: 2 or 3) and offset d [m], in
        coordinates relative to ``x_home`` (the chapter-3 convention: the initial end-effector position
        is the origin).
    x_home : origin of those coordinates [m] (default 0: absolute).
    alpha1, alpha2 : gains [1/s] of the second-order CBF (see the module docstring).
    tau_max : torque limit [N m], scalar or (n,).
    psi : model parameters Psi, default the arm's.
    W : weight of the torque change (n x n SPD); default the state-dependent metric of the end
        effector's acceleration, A = (J M^-1)' (J M^-1), so that the filter removes only the
        acceleration across a limit and the arm slides along it (with W = I, torque-space
        projection couples through M and the arm stalls at the limit).  With more joints than
        task coordinates A is singular; then W = A + 1e-3 tr(A) / tr(M^-1) M^-1 (the joint
        accelerations' kinetic metric, weighted a thousandth) makes the change unique.  With the default
        metric and as many joints as task coordinates, a step that breaks one row is solved in closed form
        (:attr:`ricl.controllers.safety_filter.SafetyFilter.projection`, checked against the QP's conditions);
        every other step, and every step with a redundant arm's default metric, by OSQP.
    """

    def __init__(self, arm: TwoLinkArm | SerialArm | str = "table-3.1", planes=(((1.0, 0.0), 0.1),), *,
                 x_home=0.0, alpha1: float = 10.0, alpha2: float = 10.0, tau_max=50.0, psi=None, W=None):
        arm = arm if isinstance(arm, SerialArm) else resolve(arm)
        self.n = n_q = arm.jacobian.size2_out(0)
        self.m = m = arm.fk.size1_out(0)
        if not isinstance(planes, (list, tuple)) or not planes:
            raise InputError("planes", f"must be a non-empty list of (normal [{m}], offset) pairs")
        self.planes = []
        for j, pl in enumerate(planes):
            if not isinstance(pl, list | tuple) or len(pl) != 2:
                raise InputError(f"planes.{j}", f"must be a pair (normal [{m}], offset)")
            n = validate.direction(f"planes.{j}.normal", pl[0], m)
            self.planes.append((n, validate.number(f"planes.{j}.offset", pl[1])))
        a1, a2 = validate.positive("alpha1", alpha1), validate.positive("alpha2", alpha2)
        tmax = validate.vector("tau_max", tau_max, n_q, broadcast=True)
        if np.any(tmax <= 0):
            raise InputError("tau_max", f"must be positive and finite; got {tau_max}")
        psi = arm.psi if psi is None else validate.vector("psi", psi, arm.psi.size)
        self.arm, self.x_home = arm, validate.vector("x_home", x_home, m, broadcast=True)
        q, qd, tau, f = ca.SX.sym("q", n_q), ca.SX.sym("qd", n_q), ca.SX.sym("tau", n_q), ca.SX.sym("f", m)
        M, C, G = arm.joint_model(q, qd, ca.DM(psi))
        J = arm.jacobian(q)
        x = arm.fk(q) - ca.DM(self.x_home)
        drift = ca.vertcat(qd, ca.solve(M, ca.mtimes(J.T, f) - ca.mtimes(C, qd) - G))
        Mi = ca.solve(M, ca.SX.eye(n_q))
        g = ca.vertcat(ca.SX.zeros(n_q, n_q), Mi)
        s = ca.vertcat(q, qd)
        psis = []
        for n, d in self.planes:
            h = d - ca.dot(ca.DM(n), x)
            psis.append(ca.jtimes(h, s, drift) + a1 * h)   # h' (independent of tau) + alpha1 h
        self.position_barrier = ca.Function("workspace_h", [q], [ca.vertcat(*[d - ca.dot(ca.DM(n), x)
                                                                              for n, d in self.planes])])
        user_W = W is not None
        if W is None:   # the end effector's acceleration change |J M^-1 (tau - tau_nom)|^2 (see above)
            JMi = ca.mtimes(J, Mi)
            W = ca.mtimes(JMi.T, JMi)
            if n_q > m:
                W = W + 1e-3 * ca.trace(W) / ca.trace(Mi) * Mi
        self.qp = SafetyFilter(s, tau, drift, g, ca.vertcat(*psis), p=f, gamma=a2, u_min=-tmax, u_max=tmax, W=W)
        if not user_W and n_q == m:   # the default metric is A itself: the closed-form step (a redundant arm's
            self.qp.projection = True  # regularised metric is left to OSQP, see SafetyFilter.projection)

    def filter(self, q, qd, tau_nom, f=0.0) -> FilterResult:
        """The safe torque closest to ``tau_nom`` at (q, q'), with the measured force ``f``."""
        q, qd, tau_nom = (validate.vector(n, v, self.n) for n, v in (("q", q), ("qd", qd), ("tau_nom", tau_nom)))
        f = validate.vector("f", f, self.m, broadcast=True)
        return self.qp.filter(np.concatenate([q, qd]), tau_nom, 0.0, f)

    def step(self, t: float, q, qd, tau_nom, f=0.0) -> np.ndarray:
        """Discrete use in a robot loop: the filtered torque only (the filter is time-invariant; t is checked)."""
        validate.number("t", t)
        return self.filter(q, qd, tau_nom, f).u
