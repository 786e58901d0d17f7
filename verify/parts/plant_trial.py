"""One chapter-3 trial run as a robot runs it: a controller object (the factory's or a user's, ``step(t, q, qd, f,
x_r, dt) -> tau``) on a plant of :mod:`ricl.ocp.plant` (ricl's arm in the trial's environment), measure -> step ->
hold tau for dt, the reference x_r(theta) sampled at the controller's rate.  The cost V(theta) of (3.9) is the
trapezoid rule over the measured tip position and force (what a robot records), where
:class:`ricl.verify.parts.arm_trial.ArmTrial` integrates it with the continuous loop.

A :class:`PlantTrial` answers what the chapter-3 learners and the ground truth ask of an ``ArmTrial`` (``cost``,
``costs``, ``cost_and_gradient``, ``run``), so a user's arm controller can stand in the chapter-3 scenarios.  The
controller is reset before every trial (the robot starts each trial afresh), so V is a deterministic function of
theta and central differences of it are a gradient.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp.errors import InputError, NumericalError
from ricl.ocp.plant import ends_trial, serial_arm
from ricl.ocp.simulate import Trace
from ricl.verify.parts.arm_trial import ArmTrial, TrialSetup

#: why the identified-model learner does not run on a user's controller's trials
MODELS_THE_LAW = "models the trial's closed loop with the thesis's controller (3.25)-(3.35), not the user's"


def arm_controller(controller) -> str:
    """What a run of a user's arm ``controller`` says ran it; refuses an object without ``step`` and ``reset``."""
    for method, why in (("step", "step(t, q, qd, f, x_r, dt) -> tau"),
                        ("reset", "reset() (every trial starts afresh)")):
        if not callable(getattr(controller, method, None)):
            raise InputError("controller", f"needs {why}; a {type(controller).__name__} has no {method}")
    return f"the user's controller {getattr(controller, 'name', None) or type(controller).__name__}"


class PlantTrial:
    """The trial of ``setup`` with ``controller`` (reset before each trial) on ricl's arm model
    (:func:`ricl.ocp.plant.serial_arm`, the true Psi, the setup's environment).

    Parameters
    ----------
    setup : :class:`ricl.verify.parts.arm_trial.TrialSetup`
        The arm, environment, task, weights and dt of the trial.
    controller : object
        ``step(t, q, qd, f, x_r, dt) -> tau`` [N m] and ``reset()``; positions relative to the start (x_home).
    """

    def __init__(self, setup: TrialSetup, controller):
        self.setup, self.controller = setup, controller
        self._paths = ArmTrial.paths(setup)
        self.x_home = np.asarray(setup.arm.fk(setup.q0), float).ravel()
        self.n_steps = int(round(setup.duration / setup.dt))
        self.T = setup.dt * np.arange(self.n_steps + 1)
        self._plant = serial_arm(setup.arm, setup.q0, setup.environment, self.x_home, setup.dt)
        q = ca.SX.sym("q", 2)
        J = setup.arm.jacobian(q)
        self._sigma = ca.Function("sigma_min_J", [q], [ca.sqrt(ca.fmin(*ca.vertsplit(ca.eig_symbolic(
            ca.mtimes(J.T, J)))))]).map(self.n_steps + 1)

    def _samples(self, theta) -> dict:
        st, n, dt = self.setup, self.n_steps, self.setup.dt
        X_r, X_t = (np.asarray(v, float).T for v in self._paths(self.T[None, :], np.atleast_1d(theta)))
        plant, c = self._plant, self.controller
        plant.reset()
        c.reset()
        x, f, tau, q, qd = (np.full((n + 1, 2), np.nan) for _ in range(5))
        for k in range(n + 1):
            m = plant.measure()
            x[k], f[k], q[k], qd[k] = m["x"] - self.x_home, m["f"], m["q"], m["qd"]
            if k == n:
                break
            if not np.isfinite(qd[k]).all():
                return self._diverged(x, X_r, X_t, f, tau, q, qd, k, "the arm's state is not finite")
            try:
                tau[k] = c.step(self.T[k], m["q"], m["qd"], m["f"], X_r[k], dt)
            except (InputError, NumericalError) as exc:
                if not ends_trial(exc, k, m):   # the configuration's own start
                    raise
                return self._diverged(x, X_r, X_t, f, tau, q, qd, k, str(exc))
            plant.apply(tau[k], dt)
        tau[n] = tau[n - 1]
        e = x - X_t
        dV = np.einsum("ki,ij,kj->k", e, st.Q, e) + np.einsum("ki,ij,kj->k", f, st.R, f)
        V = float(dt * (dV.sum() - 0.5 * (dV[0] + dV[-1])))          # (3.9) by the trapezoid rule
        return {"V": V, "dV": dV, "x": x, "x_r": X_r, "x_t": X_t, "f": f, "tau": tau, "q": q, "qd": qd,
                "diverged": None}

    @staticmethod
    def _diverged(x, X_r, X_t, f, tau, q, qd, k: int, why: str) -> dict:
        """A trial that left the controller's or the arm's range at step ``k`` (the compiled loop's runs give a
        non-finite V there too): V = NaN, as theirs, the samples NaN from there, and why."""
        for a in (x, f, tau, q, qd):
            a[k:] = np.nan
        return {"V": np.nan, "dV": np.full(x.shape[0], np.nan), "x": x, "x_r": X_r, "x_t": X_t, "f": f, "tau": tau,
                "q": q, "qd": qd, "diverged": f"step {k}: {why}"}

    def cost(self, theta) -> float:
        """V(theta) of (3.9), measured from one trial."""
        return self._samples(theta)["V"]

    def costs(self, thetas) -> np.ndarray:
        """V of each parameter in ``thetas`` (one row each)."""
        return np.array([self.cost(th) for th in thetas])

    def cost_and_gradient(self, theta, h: float = 1e-6) -> tuple[float, np.ndarray]:
        """V(theta) and dV/dtheta by central differences of the measured V, step ``h`` (as ArmTrial's)."""
        theta = np.atleast_1d(np.asarray(theta, float))
        E = np.eye(theta.size) * h
        V = self.costs([theta, *(theta + E), *(theta - E)])
        return float(V[0]), (V[1:1 + theta.size] - V[1 + theta.size:]) / (2 * h)

    def run(self, theta, *, signals: bool = True) -> Trace:
        """One trial at ``theta``: the state [q, q'] and the measured V so far per sample, u = tau, and the
        signals x, x_r, x_t, f, tau and sigma_min_J (the trial's own law's signals, z and W, are the scenario's
        law's: a user's controller has none)."""
        s = self._samples(theta)
        dV = s["dV"]
        V = np.concatenate([[0.0], np.cumsum(0.5 * self.setup.dt * (dV[1:] + dV[:-1]))])
        tr = Trace(self.T, np.column_stack([s["q"], s["qd"], V]), s["tau"][:-1], ["q1", "q2", "qd1", "qd2", "V"])
        if signals:
            tr.signals.update({k: s[k] for k in ("x", "x_r", "x_t", "f", "tau")})
            tr.signals["sigma_min_J"] = np.asarray(self._sigma(s["q"].T), float).ravel()
        return tr
