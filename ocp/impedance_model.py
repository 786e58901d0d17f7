r"""The closed loop that the adaptive impedance controller (3.25)-(3.35) imposes, as a model of a
chapter-3 trial that needs no arm parameters.

The controller filters the reference, x_l' = K_G x_r + K_F f - Lambda x_l (3.32), and defines the
sliding variable z = x' - x_v with x_v = -Gamma x + x_l (3.33).  Whatever the arm, the end
effector therefore obeys

    x' = -Gamma x + x_l + z,        x_l' = K_G x_r(theta, t) + K_F f(x) - Lambda x_l,

and for z = 0 this is the target impedance M_D x'' + C_D x' + G_D (x - x_r) = f of (3.25)
(Lambda + Gamma = K_C, Lambda Gamma = K_G, K_F = M_D^-1).  With the z(t) measured in one trial
as input, the model reproduces that trial's path and its cost V (3.9) to the RK4 error; at
another theta it predicts V as if the tracking transient z(t) were the same.  The environment's
numbers, Q and R are run-time parameters: one compiled loop serves every identified field.
"""

from __future__ import annotations

import subprocess

import casadi as ca
import numpy as np

from .errors import InputError
from .native import compile_library
from .simulate import rk4_step
from .trajectory import reference_path, task_path

_COMPILED: dict = {}


class ImpedanceModel:
    """V(theta) predicted by the loop above, for one trial's structure.

    Parameters
    ----------
    gains : the controller's gains; any object with (2, 2) arrays ``Lambda``, ``Gamma``, ``K_G``, ``K_F``
        (e.g. :class:`controllers.impedance.ImpedanceGains`).
    environment : an environment of :mod:`ocp.force_field`; only its kind (and a wall's axis) is used.
    parametrisation, x_start, x_end : the reference x_r(theta) and task x_t of (3.45)-(3.46) or (3.50).
    duration, dt : trial length [s] and RK4 step [s]; x(0) = x_l(0) = 0 (positions relative to x(0)).
    Q, R : the weights of (3.9).
    """

    def __init__(self, gains, environment, parametrisation: str, x_start, x_end, duration: float, dt: float,
                 Q, R):
        self.n_theta = 2 if parametrisation == "quadratic" else 1
        self.n_steps = int(round(duration / dt))
        self._env_size = environment.parameters().size
        self._QR = np.concatenate([np.ravel(Q, order="F"), np.ravel(R, order="F")])
        mats = [np.asarray(getattr(gains, k), float) for k in ("Lambda", "Gamma", "K_G", "K_F")]
        key = (type(environment).__name__, getattr(environment, "axis", None), parametrisation,
               tuple(np.round(np.concatenate([m.ravel() for m in mats]), 15)), tuple(x_start), tuple(x_end),
               duration, dt)
        if key not in _COMPILED:
            _COMPILED[key] = _compiled_run(self._ode(mats, environment, parametrisation, x_start, x_end, duration),
                                           dt, self.n_steps)
        self._run, self._maps = _COMPILED[key], {}
        self._t = dt * np.arange(self.n_steps)[None, :]

    def _ode(self, mats, environment, parametrisation, x_start, x_end, duration) -> ca.Function:
        Lam, Gam, K_G, K_F = (ca.DM(m) for m in mats)
        t, s, z = ca.SX.sym("t"), ca.SX.sym("s", 5), ca.SX.sym("z", 2)
        m, k = self.n_theta, self._env_size
        p = ca.SX.sym("p", m + k + 8)
        theta, p_env = p[:m], p[m:m + k]
        Q, R = ca.reshape(p[m + k:m + k + 4], 2, 2), ca.reshape(p[m + k + 4:], 2, 2)
        x, x_l = s[0:2], s[2:4]
        sn = ca.fmin(t / duration, 1.0)
        f = environment.force(x, p_env)
        e = x - task_path(parametrisation, x_start, x_end, sn)
        rhs = ca.vertcat(-ca.mtimes(Gam, x) + x_l + z,
                         ca.mtimes(K_G, reference_path(parametrisation, theta, x_start, x_end, sn))
                         + ca.mtimes(K_F, f) - ca.mtimes(Lam, x_l),
                         ca.mtimes([e.T, Q, e]) + ca.mtimes([f.T, R, f]))
        return ca.Function("impedance_model", [t, s, z, p], [rhs], ["t", "s", "z", "p"], ["sdot"])

    def costs(self, thetas, environment, z) -> np.ndarray:
        """Predicted V of each row of ``thetas`` in ``environment`` (an identified one, of the kind the
        model was built for; None: no force anywhere), with the sliding variable ``z`` (n_steps + 1, 2)
        sampled in a trial (held at each step's mean)."""
        z = np.asarray(z, float)
        if z.shape != (self.n_steps + 1, 2):
            raise InputError("z", f"expected shape ({self.n_steps + 1}, 2), one sample per step end, "
                             f"got {z.shape}")
        thetas = np.asarray(thetas, float)
        if thetas.size == 0 or thetas.size % self.n_theta or not np.isfinite(thetas).all():
            raise InputError("thetas", f"expected finite rows of {self.n_theta} (theta's size), "
                             f"got shape {thetas.shape}")
        p_env = np.zeros(self._env_size) if environment is None else environment.parameters()   # zero stiffness
        P = np.array([np.concatenate([th, p_env, self._QR]) for th in thetas.reshape(-1, self.n_theta)])
        k = P.shape[0]
        if k not in self._maps:
            self._maps[k] = self._run.map(k)
        return np.asarray(self._maps[k](np.zeros((5, k)), self._t, 0.5 * (z[:-1] + z[1:]).T, P.T)).reshape(5, k)[4]


def _compiled_run(ode: ca.Function, dt: float, n_steps: int) -> ca.Function:
    """The whole run (x0, t, z, p) -> x(n_steps dt) as one C function (RK4 steps chained by
    ``mapaccum``): for a 5-state model the per-step call of a separately compiled step would cost as
    much as the step (2.5 ms against 1.3 ms for 4000 steps).  The interpreted chain without a compiler."""
    step = rk4_step(ode, dt)
    x, t = ca.MX.sym("x", 5), ca.MX.sym("t", 1, n_steps)
    z, p = ca.MX.sym("z", 2, n_steps), ca.MX.sym("p", ode.size1_in(3))
    run = ca.Function("impedance_model_run", [x, t, z, p], [step.mapaccum("chain", n_steps)(x, t, z, p)[:, -1]])
    try:
        return ca.external(run.name(), str(compile_library(run, flags=("-O1",))))
    except (OSError, RuntimeError, FileNotFoundError, subprocess.CalledProcessError):
        return run
