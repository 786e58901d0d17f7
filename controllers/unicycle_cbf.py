r"""CBF safety filter for the unicycle's velocity commands z_c = [v, omega] (kinematics (4.1)):
elliptical keep-out zones around any number of humans, static or walking, and a command box.

Relative degree.  A barrier on the robot's centre xi has L_g h = [dh/dxi (cos th, sin th), 0]:
omega never appears, and v has no effect when the robot faces along the zone's boundary, so the
QP loses authority exactly when it is needed.  ricl puts the barrier on the look-ahead point
xi_l = xi + l [cos th, sin th], whose velocity [[cos, -l sin], [sin, l cos]] z_c is a full-rank
function of both commands (relative degree 1 in v and omega), and inflates each zone by
l sqrt(lambda_max(Q)) so that xi_l outside the inflated zone implies xi outside the zone:
|xi - c|_Q >= |xi_l - c|_Q - l |[cos, sin]|_Q >= |xi_l - c|_Q - l sqrt(lambda_max(Q)).  A
higher-order CBF on the dynamic model would be less conservative but needs the inertia that the
adaptive controllers only estimate; the look-ahead filter needs nothing the kinematics do not give.

Barrier per human: h = |xi_l - c|_Q - R - l sqrt(lambda_max(Q)) [m], with c(t), c'(t) = velocity
passed at run time, so that dh/dt = dh/dc c' enters the constraint.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.proxemics import MAX_HUMANS, Human, humans_list

from .safety_filter import FilterResult, SafetyFilter

#: run-time parameters per human: centre xi_p(t) (2), its velocity xi_p'(t) (2), Q (q11, q12, q22), radius R
HUMAN_PARAMS = 8


def lookahead_point(pose, lookahead: float):
    """xi_l = xi + l [cos th, sin th].

    Parameters
    ----------
    pose : (3,) casadi.SX
        [x [m], y [m], theta [rad]].
    lookahead : float
        Distance l ahead of the axle [m], > 0.
    """
    return pose[0:2] + lookahead * ca.vertcat(ca.cos(pose[2]), ca.sin(pose[2]))


def zone_barrier(point, c, q11, q12, q22, R, inflation):
    """|point - c|_Q - R - inflation sqrt(lambda_max(Q)) for Q = [[q11, q12], [q12, q22]].

    Parameters
    ----------
    point : (2,) casadi.SX
        The guarded point [m].
    c : (2,) casadi.SX
        Zone centre [m].
    q11, q12, q22 : casadi.SX
        Entries of the zone's shape Q (dimensionless).
    R : casadi.SX
        Zone radius [m].
    inflation : float
        Extra margin [m], scaled by sqrt(lambda_max(Q)) into the Q-norm.
    """
    d = point - c
    qd = q11 * d[0] ** 2 + 2 * q12 * d[0] * d[1] + q22 * d[1] ** 2
    lam_max = 0.5 * (q11 + q22) + ca.sqrt(0.25 * (q11 - q22) ** 2 + q12**2)
    return ca.sqrt(qd) - R - inflation * ca.sqrt(lam_max)


class UnicycleSafetyFilter:
    """Keep-out CBF filter for ``n_humans`` zones and the box |v| <= v_max, |omega| <= omega_max.

    Parameters
    ----------
    humans : the zones (:class:`ricl.ocp.proxemics.Human`: motion, Q, radius); may
        be given later with :meth:`set_humans`.
    n_humans : number of zones (default len(humans); fixed, the QP's sparsity is built once).
    v_max, omega_max : command limits [m/s, rad/s] ((4.46): 0.35, 0.3).
    lookahead : l [m] of the look-ahead point (> 0; see the module docstring).
    gamma : class-K gain [1/s] of alpha(h) = gamma h.
    W : weight of the command change, 2x2 SPD (default diag(1, l^2): the look-ahead point's
        speed change, so that v and omega are weighed in the same units).
    reverse : allow v < 0 (down to -v_max); False restricts v to [0, v_max].
    """

    def __init__(self, humans: list[Human] | None = None, n_humans: int | None = None, v_max: float = 0.35,
                 omega_max: float = 0.3, lookahead: float = 0.1, gamma: float = 1.0, W=None, reverse: bool = True):
        humans = None if humans is None else humans_list(humans)
        if not isinstance(reverse, bool | np.bool_):
            raise InputError("reverse", f"expected true or false, got {reverse!r}")
        if n_humans is None:
            n_humans = 1 if humans is None else len(humans)
        self.n_humans = validate.integer("n_humans", n_humans, 1)
        if self.n_humans > MAX_HUMANS:
            raise InputError("n_humans", f"at most {MAX_HUMANS} zones (a limit on the filter's size); got "
                                         f"{self.n_humans}")
        self._rows0 = self._rows_rate = self._motions = None
        self.v_max = validate.positive("v_max", v_max)
        self.omega_max = validate.positive("omega_max", omega_max)
        self.lookahead = validate.positive("lookahead", lookahead)
        pose, z = ca.SX.sym("pose", 3), ca.SX.sym("z", 2)
        q = ca.SX.sym("human", HUMAN_PARAMS)   # one zone's; the filter maps its row over the crowd
        point = ca.SX.sym("point", 2)   # the look-ahead point: the pose reaches every zone's row through it
        h = zone_barrier(point, q[0:2], q[4], q[5], q[6], q[7], self.lookahead)
        rate = ca.vertcat(q[2:4], ca.DM.zeros(HUMAN_PARAMS - 2))   # c' = velocity; the rest is constant
        g = ca.vertcat(ca.horzcat(ca.cos(pose[2]), 0), ca.horzcat(ca.sin(pose[2]), 0), ca.horzcat(0, 1))
        if W is None:
            W = np.diag([1.0, self.lookahead**2])
            low, big = sorted(np.diag(W))
            if not low > 1e-12 * big:   # validate.positive_definite's test of W, said in the look-ahead's terms
                raise InputError("lookahead", f"{self.lookahead:.3g} m makes the default W = diag(1, lookahead^2) "
                                              "singular to the QP (its eigenvalues' ratio at most 1e-12); give a "
                                              "look-ahead above 1e-6 m and below 1e6 m, or W")
        v_min = -self.v_max if reverse else 0.0
        self.qp = SafetyFilter(pose, z, ca.DM.zeros(3), g, h, p=q, p_dot=rate, zones=self.n_humans,
                               gamma=validate.positive("gamma", gamma), u_min=[v_min, -self.omega_max],
                               u_max=[self.v_max, self.omega_max], W=W,
                               through=(point, lookahead_point(pose, self.lookahead)))
        if humans is not None:
            self.set_humans(humans)

    def set_humans(self, humans: list[Human]) -> None:
        """Store the humans (their motions, shapes and radii) that :meth:`filter` uses; call again whenever a
        tracker updates them."""
        humans = humans_list(humans)
        if len(humans) != self.n_humans:
            raise InputError("humans", f"this filter was built for {self.n_humans} humans; got {len(humans)}")
        # rows = rows0 + t rows_rate for the affine motions (ricl.ocp.motion.Motion.affine: the thesis's constant
        # velocity); any other law is evaluated by its own Motion.states at each call
        self._rows0, self._rows_rate = np.zeros((self.n_humans, HUMAN_PARAMS)), np.zeros((self.n_humans, HUMAN_PARAMS))
        self._rows0[:, 4:] = [[h.Q[0, 0], h.Q[0, 1], h.Q[1, 1], h.radius] for h in humans]
        by_law: dict[type, list[int]] = {}
        for i, h in enumerate(humans):
            ab = h.motion.affine()
            if ab is None:
                by_law.setdefault(type(h.motion), []).append(i)
            else:
                self._rows0[i, 0:2], self._rows0[i, 2:4] = ab[0], ab[1]
                self._rows_rate[i, 0:2] = ab[1]
        self._motions = [(np.array(idx), law.states([humans[i].motion for i in idx])) for law, idx in by_law.items()]
        self._rows0, self._rows_rate = self._rows0.ravel(), self._rows_rate.ravel()

    def parameters(self, t) -> np.ndarray:
        """The run-time parameter vector at time ``t`` (a float; an array of N times gives N rows): per human its
        centre xi_p(t) and velocity xi_p'(t) by its motion law, then Q (q11, q12, q22) and R."""
        if self._motions is None:
            raise InputError("humans", "no humans given: pass them to the constructor or to set_humans")
        if not self._motions and isinstance(t, float | int):
            return self._rows0 + t * self._rows_rate
        times = np.asarray(t, float)
        flat = self._rows0 + times[..., None] * self._rows_rate
        if self._motions:
            rows = flat.reshape(*times.shape, self.n_humans, HUMAN_PARAMS)
            for idx, states in self._motions:
                P, V = states(times)
                rows[..., idx, 0:2] = P
                rows[..., idx, 2:4] = V
        return flat

    def filter(self, pose, z_nom, t: float = 0.0) -> FilterResult:
        """The safe command closest to ``z_nom`` = [v, omega] for the robot at ``pose`` [x, y, th]."""
        t0 = time.perf_counter()
        t = validate.number("t", t)
        return self.qp._filter(validate.vector("pose", pose, 3), validate.vector("z_nom", z_nom, 2), t,
                               self.parameters(t), t0)

    def step(self, t: float, pose, z_nom) -> np.ndarray:
        """Discrete use in a robot loop: the filtered command only."""
        return self.filter(pose, z_nom, t).u
