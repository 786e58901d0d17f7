r"""The unicycle's kinematic tracking controllers as objects for a user's own loop.

Each takes the robot's pose p = [x, y, theta], the reference pose p_r and reference velocities
z_r = [v_r, omega_r] at every call of ``step`` and returns the velocity command z_c = [v, omega]:

* :class:`KanayamaController`: Kanayama et al. [77] (no state, no limits).
* :class:`SaturatedController`: the velocity-constrained law (4.24)-(4.30): soft saturation
  (4.26), auxiliary state eta of (4.27) with dead zone chi, least-squares z_0 of (4.30).
* :class:`BarrierLyapunovController`: the same with the keep-out barriers (5.9)-(5.17) of any
  number of (static or walking) humans and the continuous soft saturation (5.8).

The symbolic laws are those of :mod:`ricl.controllers.kinematic`; ``step`` holds its inputs over dt
and integrates eta with one RK4 step, all in one compiled call (:mod:`ricl.controllers.discrete`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import proxemics, validate
from ricl.ocp.errors import InputError
from ricl.ocp.native import NativeFunction
from ricl.ocp.proxemics import Human, humans_list
from ricl.ocp.unicycle import kanayama_error

from . import kinematic
from .discrete import DiscreteLaw


def _scalar_or_matrix(name: str, value, n: int = 3) -> np.ndarray:
    """kI for a scalar k (the thesis writes L1 = 10 I), else an n x n matrix."""
    a = validate.matrix(name, value)
    if a.size == 1:
        return validate.positive(name, a.item()) * np.eye(n)
    return validate.square(name, a, n)


class _KinematicController(DiscreteLaw):
    """A kinematic law as a step (:class:`ricl.controllers.discrete.DiscreteLaw`): [t, dt, p, p_r, z_r, eta] ->
    [z_c, eta after dt]; its state is the auxiliary system's eta (none for Kanayama's law)."""

    n_eta = 0

    def _compile_law(self, name: str, law, parameters: tuple | None = None) -> None:
        """``law(t, pose, e, z_r, eta) -> (z_c, eta', signals)``, e the Kanayama error (4.21) of pose to p_r; the
        signals every kinematic law reports are added (e, and V1 of (4.28) unless the law gives its own);
        ``parameters`` as :class:`ricl.ocp.loop.Law` takes them."""
        pose, p_r, z_r = ca.SX.sym("pose", 3), ca.SX.sym("p_r", 3), ca.SX.sym("z_r", 2)
        e = kanayama_error(p_r, pose)

        def full(t, eta):
            z_c, eta_dot, signals = law(t, pose, e, z_r, eta)
            return z_c, eta_dot, {"e": e, "V1": kinematic.lyapunov(e, eta) if self.n_eta else 0.5 * ca.dot(e, e),
                                  **signals}

        self._compile(name, [pose, p_r, z_r], np.zeros(self.n_eta), full, parameters=parameters)

    @property
    def eta(self) -> np.ndarray:
        """The auxiliary system's state eta (3,) of (4.27)/(5.12); :meth:`reset` sets it to 0."""
        return self.state

    @eta.setter
    def eta(self, value) -> None:
        self.state = validate.vector("eta", value, self.n_eta).copy()

    def step(self, t: float, pose, p_r, z_r, dt: float = 1e-3) -> np.ndarray:
        """z_c = [v, omega] for the robot at ``pose`` tracking ``p_r``, ``z_r``; advances eta by dt."""
        return self._call(t, dt, ("pose", pose, 3), ("p_r", p_r, 3), ("z_r", z_r, 2))


class KanayamaController(_KinematicController):
    """Kanayama's law [77]: v = v_r cos e_th + k_x e_x, omega = omega_r + v_r (k_y e_y + k_theta sin e_th).

    Parameters
    ----------
    k_x : gain on the longitudinal error e_x [1/s]; default 10.
    k_y : gain on the lateral error e_y [1/m^2]; default 64.
    k_theta : gain on the heading error sin e_th [1/m]; default 16.
    """

    def __init__(self, k_x: float = 10.0, k_y: float = 64.0, k_theta: float = 16.0):
        self.gains = tuple(validate.positive(n, v) for n, v in (("k_x", k_x), ("k_y", k_y), ("k_theta", k_theta)))

        def law(t, pose, e, z_r, eta):
            z_c = kinematic.kanayama(e, z_r, self.gains)
            return z_c, ca.SX.zeros(0), {"z_0": z_c}

        self._compile_law("kanayama_step", law)


class SaturatedController(_KinematicController):
    """The velocity-constrained kinematic law (4.24)-(4.30).

    Parameters
    ----------
    L1, L2, L3 : gains (scalar k for kI, or 3x3 SPD); (4.46): 10, 20, 20.
    chi : dead zone of the auxiliary system (4.27) (> 0); (4.46): 0.02.
    v_max, omega_max : command limits k [m/s, rad/s]; (4.46): 0.35, 0.3.
    saturation : "unit-slope" (ricl's reading of (4.26)) or "as-printed".
    nominal : z_0 inside the saturation: "least-squares" (4.30), or "kanayama" (Kanayama's law [77], ricl's
        alternative; (4.30)'s residual is then reported for it).
    kanayama : that law's gains (k_x [1/s], k_y [1/m^2], k_theta [1/m]) with ``nominal = "kanayama"``; default
        (10, 64, 16).
    """

    n_eta = 3

    def __init__(self, L1=10.0, L2=20.0, L3=20.0, chi: float = 0.02, v_max: float = 0.35, omega_max: float = 0.3,
                 saturation: str = "unit-slope", nominal: str = "least-squares", kanayama=kinematic.KANAYAMA_GAINS):
        if not isinstance(saturation, str) or saturation not in ("unit-slope", "as-printed"):
            raise InputError("saturation", f"must be 'unit-slope' or 'as-printed'; got {saturation!r}")
        if not isinstance(nominal, str) or nominal not in ("least-squares", "kanayama"):
            raise InputError("nominal", f"must be 'least-squares' or 'kanayama'; got {nominal!r}")
        self.kg = kinematic.SaturatedGains.make(_scalar_or_matrix("L1", L1), _scalar_or_matrix("L2", L2),
                                                _scalar_or_matrix("L3", L3), chi, v_max, omega_max)
        unit = saturation == "unit-slope"
        k_nominal = tuple(validate.positive(f"kanayama[{i}]", k) for i, k in
                          enumerate(validate.vector("kanayama", kanayama, 3)))
        k_nominal = k_nominal if nominal == "kanayama" else None

        def law(t, pose, e, z_r, eta):
            z0 = None if k_nominal is None else kinematic.kanayama(e, z_r, k_nominal)
            z_c, eta_dot, z0, resid = kinematic.saturated(self.kg, e, eta, z_r, unit, z0)
            return z_c, eta_dot, {"z_0": z0, "residual_4_30": ca.norm_2(resid)}

        self._compile_law("saturated_step", law)


class BarrierLyapunovController(_KinematicController):
    """The barrier-Lyapunov kinematic law (5.9)-(5.17) with keep-out zones and velocity limits.

    Parameters
    ----------
    humans : list of :class:`ricl.ocp.proxemics.Human` (centre at t = 0, velocity, Q, radius); the
        barrier g of (5.9) of each enters (5.13)/(5.15).
    L1, L2, L3, chi : as :class:`SaturatedController`; (5.6): 114, 3.3, 0.4, 0.001.
    v_max, omega_max : command limits [m/s, rad/s]; (5.6): 0.4, 0.4.
    """

    n_eta = 3

    def __init__(self, humans: list[Human], L1=114.0, L2=3.3, L3=0.4, chi: float = 0.001, v_max: float = 0.4,
                 omega_max: float = 0.4):
        self.humans = humans_list(humans)
        self.kg = kinematic.SaturatedGains.make(_scalar_or_matrix("L1", L1), _scalar_or_matrix("L2", L2),
                                                _scalar_or_matrix("L3", L3), chi, v_max, omega_max)

        # the zones' motions and radii a symbol of the law (its value substituted in the step), so that a loop can
        # put the law in one compiled loop for every placement of the zones
        zones, par, value = proxemics.parametric(self.humans) if self.humans else ([], None, None)

        def law(t, pose, e, z_r, eta):
            gs = [h.g(pose[0:2], t) for h in zones]
            z_c, eta_dot, z0, resid = kinematic.barrier_lyapunov(self.kg, t, pose, e, eta, z_r, gs)
            return z_c, eta_dot, {"z_0": z0, "residual_5_17": ca.norm_2(resid),
                                  "V1": kinematic.barrier_lyapunov_candidate(e, eta, gs)}

        self._compile_law("blf_step", law, (par, value) if self.humans else None)
        if self.humans:
            arg = ca.SX.sym("arg", 3)   # [t, xi]
            self._barriers = NativeFunction(ca.Function("blf_barriers", [arg], [ca.densify(ca.vertcat(
                *[h.g(arg[1:3], arg[0]) for h in self.humans]))]))

    def barrier(self, pose, t: float = 0.0) -> np.ndarray:
        """g of (5.9) for each human at the robot's position (> 0 outside every zone): the zones' own
        :meth:`~ricl.ocp.proxemics.Human.g`, compiled once."""
        xi = validate.vector("pose", pose, 3)[:2]
        return self._barriers(np.concatenate([[float(t)], xi])) if self.humans else np.zeros(0)

    def step(self, t: float, pose, p_r, z_r, dt: float = 1e-3) -> np.ndarray:
        fields = ("pose", pose, 3), ("p_r", p_r, 3), ("z_r", z_r, 2)
        arg = validate.step_arguments(t, dt, fields, self.state, self._bounds(fields))   # [t, dt, pose, ...]
        if self.humans:
            g = self._barriers(arg[[0, 2, 3]])
            if min(g.tolist()) <= 0:
                raise InputError("pose", f"inside human {int(np.argmin(g))}'s zone (g = {g.min():.3g} <= 0): (5.9) "
                                 "is undefined there (Theorem 4 needs g(xi(0)) > 0)")
        return self._advance(arg)
