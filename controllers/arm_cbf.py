r"""CBF safety filter for the 2-link arm's joint torques: Cartesian workspace limits (half-planes
n_j' x(q) <= d_j for the end effector) and a torque box, on the rigid-body model (3.1).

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

from .safety_filter import FilterResult, SafetyFilter


class ArmWorkspaceFilter:
    """Keep the end effector in {x : n_j' (x - x_home) <= d_j} with |tau_i| <= tau_max.

    Parameters
    ----------
    arm : :class:`ricl.ocp.arm.TwoLinkArm`, or "table-3.1" (default), "table-3.2", "chapter-2".
    planes : list of (n, d): outward normal n (2,) and offset d [m], in coordinates relative to
        ``x_home`` (the chapter-3 convention: the initial end-effector position is the origin).
    x_home : origin of those coordinates [m] (default [0, 0]: absolute).
    alpha1, alpha2 : gains [1/s] of the second-order CBF (see the module docstring).
    tau_max : torque limit [N m], scalar or (2,).
    psi : model parameters Psi (5,), default the arm's.
    W : weight of the torque change (2x2 SPD); default the state-dependent metric of the end
        effector's acceleration, (J M^-1)' (J M^-1), so that the filter removes only the
        acceleration across a limit and the arm slides along it (with W = I, torque-space
        projection couples through M and the arm stalls at the limit).
    """

    def __init__(self, arm: TwoLinkArm | str = "table-3.1", planes=(((1.0, 0.0), 0.1),), *, x_home=(0.0, 0.0),
                 alpha1: float = 10.0, alpha2: float = 10.0, tau_max=50.0, psi=None, W=None):
        arm = resolve(arm)
        if not isinstance(planes, (list, tuple)) or not planes:
            raise InputError("planes", "must be a non-empty list of (normal [2], offset) pairs")
        self.planes = []
        for j, pl in enumerate(planes):
            if not isinstance(pl, list | tuple) or len(pl) != 2:
                raise InputError(f"planes.{j}", "must be a pair (normal [2], offset)")
            n = validate.direction(f"planes.{j}.normal", pl[0], 2)
            self.planes.append((n, validate.number(f"planes.{j}.offset", pl[1])))
        a1, a2 = validate.positive("alpha1", alpha1), validate.positive("alpha2", alpha2)
        tmax = validate.vector("tau_max", tau_max, 2, broadcast=True)
        if np.any(tmax <= 0):
            raise InputError("tau_max", f"must be positive and finite; got {tau_max}")
        psi = arm.psi if psi is None else validate.vector("psi", psi, 5)
        self.arm, self.x_home = arm, validate.vector("x_home", x_home, 2)
        q, qd, tau, f = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("tau", 2), ca.SX.sym("f", 2)
        M, C, G = arm.joint_model(q, qd, ca.DM(psi))
        J = arm.jacobian(q)
        x = arm.fk(q) - ca.DM(self.x_home)
        drift = ca.vertcat(qd, ca.solve(M, ca.mtimes(J.T, f) - ca.mtimes(C, qd) - G))
        g = ca.vertcat(ca.SX.zeros(2, 2), ca.solve(M, ca.SX.eye(2)))
        s = ca.vertcat(q, qd)
        psis = []
        for n, d in self.planes:
            h = d - ca.dot(ca.DM(n), x)
            psis.append(ca.jtimes(h, s, drift) + a1 * h)   # h' (independent of tau) + alpha1 h
        self.position_barrier = ca.Function("workspace_h", [q], [ca.vertcat(*[d - ca.dot(ca.DM(n), x)
                                                                              for n, d in self.planes])])
        if W is None:   # the end effector's acceleration change |J M^-1 (tau - tau_nom)|^2 (see above)
            JMi = ca.mtimes(J, ca.solve(M, ca.SX.eye(2)))
            W = ca.mtimes(JMi.T, JMi)
        self.qp = SafetyFilter(s, tau, drift, g, ca.vertcat(*psis), p=f, gamma=a2, u_min=-tmax, u_max=tmax, W=W)

    def filter(self, q, qd, tau_nom, f=(0.0, 0.0)) -> FilterResult:
        """The safe torque closest to ``tau_nom`` at (q, q'), with the measured force ``f``."""
        q, qd, tau_nom, f = (validate.vector(n, v, 2) for n, v in (("q", q), ("qd", qd), ("tau_nom", tau_nom),
                                                                   ("f", f)))
        return self.qp.filter(np.concatenate([q, qd]), tau_nom, 0.0, f)

    def step(self, t: float, q, qd, tau_nom, f=(0.0, 0.0)) -> np.ndarray:
        """Discrete use in a robot loop: the filtered torque only (the filter is time-invariant; t is checked)."""
        validate.number("t", t)
        return self.filter(q, qd, tau_nom, f).u
