"""One chapter-3 trial: the 2-link arm under adaptive impedance control (3.34)-(3.35) tracking
the reference x_r(theta) inside a (learner-unknown) environment, with the cost V(theta) of (3.9)
and the Lyapunov function W of (3.36) as outputs.

Cartesian positions are relative to the initial end-effector position (3.4.1: x(t0) = [0, 0]).
State s = [q (2), q' (2), x_l (2), Psi_hat (5), V, int z'Kz]; parameters theta, the environment's
numbers, Q, R and the arm's Psi.  One CasADi Function, compiled once per structure, serves every
trial, the ground truth and the identified-model learner's model (:mod:`ricl.verify.parts.trial_model`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.controllers.impedance import AdaptiveImpedanceController, ImpedanceGains, gains, lyapunov
from ricl.ocp import validate
from ricl.ocp.arm import NAMED, TwoLinkArm
from ricl.ocp.errors import InputError
from ricl.ocp.force_field import RadialField, Wall
from ricl.ocp.loop import Loop
from ricl.ocp.simulate import Simulator, Trace, evaluate_signals
from ricl.ocp.trajectory import PARAMETRISATIONS, reference_path, task_path
from ricl.verify import config, schema
from ricl.verify.claims import Check
from ricl.verify.parts import compiled
from ricl.verify.schema import RUN, Field, angles, choice, integer, nonnegative, numeric, positive, vector


@dataclass
class TrialSetup:
    """Everything fixed across trials: arm, environment force(x) (CasADi), gains, task, weights."""

    arm: TwoLinkArm
    environment: object
    gains: ImpedanceGains
    q0: np.ndarray
    x_start: np.ndarray
    x_end: np.ndarray
    duration: float
    Q: np.ndarray
    R: np.ndarray
    parametrisation: str = "quadratic"
    psi_hat0: np.ndarray | None = None
    dt: float = 1e-3

    @property
    def n_theta(self) -> int:
        return 2 if self.parametrisation == "quadratic" else 1


class Measurement:
    """What one trial records: its cost V (3.9) and the samples (N+1, 2) of the end-effector
    position x [m], the force f [N], q [rad], q' [rad/s] and the joint torque tau [N m].

    The samples are evaluated from the run's states when first read: a learner that reads only V
    (the identified-model learner's COBYQA runs) does not pay for them (0.4 s a run of the 50 s
    ch3-experiment trial, over three times the run itself)."""

    def __init__(self, V: float, samples: Callable[[], dict]):
        self.V = V
        self._samples, self._values = samples, None

    def _get(self, name: str) -> np.ndarray:
        if self._values is None:
            self._values, self._samples = self._samples(), None
        return self._values[name]

    x = property(lambda self: self._get("x"))
    f = property(lambda self: self._get("f"))
    q = property(lambda self: self._get("q"))
    qd = property(lambda self: self._get("qd"))
    tau = property(lambda self: self._get("tau"))


def _structure_key(st: TrialSetup) -> tuple:
    """What the compiled loop depends on; the environment's numbers, Q, R, Psi and Psi_hat(0) do not."""
    g = st.gains
    a = st.arm.params   # the kinematics and g; Psi (the plant's masses and inertias) is a run-time parameter
    return ((a.l1, a.l2, a.g), type(st.environment).__name__, getattr(st.environment, "axis", None),
            tuple(np.round(np.concatenate([g.K_G.ravel(), g.K_F.ravel(), g.Lambda.ravel(), g.Gamma.ravel(),
                                           g.K.ravel(), g.Gamma_psi.ravel()]), 15)),
            tuple(st.q0), tuple(st.x_start), tuple(st.x_end), st.duration, st.parametrisation, st.dt)


#: the names of Theorem 1's region variables, in the order of :func:`theorem1_terms`'s z
THEOREM1_STATE = ("q1", "q2", "qd1", "qd2", "xl1", "xl2", *[f"psi_tilde{i}" for i in range(5)], "xr1", "xr2")


def theorem1_terms(arm: TwoLinkArm, gains: ImpedanceGains, force, x_home):
    """W' of Theorem 1 at z = [q (2), q' (2), x_l (2), Psi_hat - Psi (5), x_r (2)]: W of (3.36)
    differentiated along the trial's own vector field (the arm (3.3) under the factory's adaptive-impedance law
    (3.26), (3.34)-(3.35), in the
    force ``force(x)`` at x = fk(q) - x_home), x_r held (W does not depend on it).
    Returns (W', z, W, z'Kz, z'Y Psi~): the last, the term (3.34)-(3.35) cancel in (3.42), sets the scale of
    W''s round-off."""
    z = ca.SX.sym("z", 13)
    q, qd, x_l, psi_tilde, x_r = z[0:2], z[2:4], z[4:6], z[6:11], z[11:13]
    psi = ca.DM(arm.psi)
    x = arm.fk(q) - ca.DM(x_home)
    f = force(x)
    law = AdaptiveImpedanceController.of(arm, gains, arm.psi, x_home).law   # the factory's law (time-invariant)
    tau, rate, sig = law(0, ca.vertcat(x_l, psi + psi_tilde), q=q, qd=qd, f=f, x_r=x_r)
    xl_dot, e = rate[0:2], sig["z"]
    xd = ca.mtimes(arm.jacobian(q), qd)
    Y = arm.regressor(-ca.mtimes(ca.DM(gains.Gamma), xd) + xl_dot, sig["x_v"], qd, q)
    qdd = arm.forward_dynamics(q, qd, tau, f, psi)
    W = lyapunov(e, arm.cartesian_model(q, qd, psi)[0], psi_tilde, gains.Gamma_psi)
    W_dot = ca.jtimes(W, z[0:11], ca.vertcat(qd, qdd, rate))
    return W_dot, z, W, ca.mtimes([e.T, ca.DM(gains.K), e]), ca.mtimes([e.T, Y, psi_tilde])


class ArmTrial:
    """Compiled closed loop of one :class:`TrialSetup`; ``run(theta)`` is one trial.

    The CasADi Functions (and their C code) are shared by every setup with the same structure:
    the environment's numbers, the weights Q, R and the arm's Psi enter as parameters, so scenarios
    that differ only in those compile once per process.
    """

    N_STATE = 13

    def __init__(self, setup: TrialSetup):
        self.setup = setup
        self.x_home = np.asarray(setup.arm.fk(setup.q0)).ravel()
        self.n_steps = int(round(setup.duration / setup.dt))
        self.psi_hat0 = setup.arm.psi * 0.5 if setup.psi_hat0 is None else np.asarray(setup.psi_hat0, float)
        self.s0 = np.concatenate([setup.q0, np.zeros(4), self.psi_hat0, np.zeros(2)])
        key = _structure_key(setup)

        def build():
            ode, signals, measured = self._functions()
            names = ["q1", "q2", "qd1", "qd2", "xl1", "xl2", *[f"psi_hat{i}" for i in range(5)], "V", "Zint"]
            # chains of up to 10,000 steps compiled with their loop: a trial is one or a few calls
            sim = Simulator(ode, setup.dt, names, jit=True, chunk=min(self.n_steps, 10000))
            return {"sim": sim, "signals": signals, "ode": ode, "sens": None, "measured": measured}
        self._c = compiled.loop("arm_trial", key, build)
        self.sim, self.signals, self._ode = self._c["sim"], self._c["signals"], self._c["ode"]
        self._QR = np.concatenate([np.ravel(setup.Q, order="F"), np.ravel(setup.R, order="F")])

    def parameters(self, theta, env_numbers=None, psi=None) -> np.ndarray:
        """The run-time parameter vector [theta, environment numbers, vec Q, vec R, Psi]: the setup's
        environment numbers and arm Psi, or those given (a model's, :mod:`ricl.verify.parts.trial_model`)."""
        env = self.setup.environment.parameters() if env_numbers is None else env_numbers
        psi = self.setup.arm.psi if psi is None else psi
        return np.concatenate([np.atleast_1d(np.asarray(theta, float)), env, self._QR, psi])

    @staticmethod
    def paths(setup: TrialSetup) -> ca.Function:
        """(t, theta) -> (x_r(theta), x_t) at the samples of one trial (t a row of n+1 times): the reference
        and the task of the setup's parametrisation, as the robot's computer samples them."""
        t, th = ca.SX.sym("t"), ca.SX.sym("theta", setup.n_theta)
        s = ca.fmin(t / setup.duration, 1.0)
        paths = ca.Function("paths", [t, th], [reference_path(setup.parametrisation, th, setup.x_start, setup.x_end, s),
                                                task_path(setup.parametrisation, setup.x_start, setup.x_end, s)])
        return paths.map(int(round(setup.duration / setup.dt)) + 1)

    def reference(self, theta, s):
        st = self.setup
        return reference_path(st.parametrisation, theta, st.x_start, st.x_end, s)

    def task(self, s):
        st = self.setup
        return task_path(st.parametrisation, st.x_start, st.x_end, s)

    def controller(self) -> AdaptiveImpedanceController:
        """The factory's adaptive impedance controller of this setup (its gains, Psi_hat(0), positions relative
        to the start)."""
        return AdaptiveImpedanceController.of(self.setup.arm, self.setup.gains, self.psi_hat0, self.x_home)

    def _functions(self):
        """The loop: the arm (3.3) at q, q' in the environment, the controller's law (its state [x_l, Psi_hat])
        tracking x_r(theta), the cost V of (3.9) and int z'Kz."""
        st, arm = self.setup, self.setup.arm
        n_env = st.environment.parameters().size
        loop = Loop(ca.SX.sym("p", st.n_theta + n_env + 13))
        t, par = loop.t, loop.parameters
        theta, p_env = par[:st.n_theta], par[st.n_theta:st.n_theta + n_env]
        Q = ca.reshape(par[st.n_theta + n_env:st.n_theta + n_env + 4], 2, 2)
        R = ca.reshape(par[st.n_theta + n_env + 4:st.n_theta + n_env + 8], 2, 2)
        psi = par[st.n_theta + n_env + 8:]
        q, qd = loop.state("q", ["q1", "q2"]), loop.state("qd", ["qd1", "qd2"])
        w = loop.state("impedance", ["xl1", "xl2", *[f"psi_hat{i}" for i in range(5)]])
        loop.state("V", ["V"])
        loop.state("Zint", ["Zint"])
        J = arm.jacobian(q)
        x = arm.fk(q) - ca.DM(self.x_home)
        sn = ca.fmin(t / st.duration, 1.0)
        x_r = self.reference(theta, sn)
        x_t = self.task(sn)
        f = st.environment.force(x, p_env)
        tau, sig = loop.law("impedance", self.controller().law, q=q, qd=qd, f=f, x_r=x_r)
        z = sig["z"]
        qdd = arm.forward_dynamics(q, qd, tau, f, psi)
        e = x - x_t
        loop.rate("q", qd)
        loop.rate("qd", qdd)
        loop.rate("V", ca.mtimes([e.T, Q, e]) + ca.mtimes([f.T, R, f]))
        loop.rate("Zint", ca.mtimes([z.T, ca.DM(st.gains.K), z]))
        MR = arm.cartesian_model(q, qd, psi)[0]
        W = lyapunov(z, MR, w[2:7] - psi, st.gains.Gamma_psi)
        sv_min = ca.sqrt(ca.fmin(*ca.vertsplit(ca.eig_symbolic(ca.mtimes(J.T, J)))))
        loop.signal(x=x, x_r=x_r, x_t=x_t, f=f, z=z, W=W, u=sig["u"], tau=tau, sigma_min_J=sv_min)
        ode, signals = loop.functions("arm")
        return ode, signals, loop.function("arm_measured", x=x, f=f, q=q, qd=qd, tau=tau)

    def theorem1_terms(self):
        """:func:`theorem1_terms` of this trial's arm, gains and environment."""
        return theorem1_terms(self.setup.arm, self.setup.gains, self.setup.environment.force, self.x_home)

    def run(self, theta, *, signals: bool = True) -> Trace:
        """One trial with parameter ``theta``; the trace's last V is V(theta) of (3.9)."""
        p = self.parameters(theta)
        tr = self.sim.run(self.s0, self.n_steps, p=p)
        if signals:
            tr.signals.update(evaluate_signals(self.signals, tr, p))
        return tr

    def measure(self, theta) -> Measurement:
        """One trial as the robot records it (:class:`Measurement`): V(theta) of (3.9) and the samples."""
        p = self.parameters(theta)
        tr = self.sim.run(self.s0, self.n_steps, p=p)
        return Measurement(float(tr.x[-1, 11]), lambda: evaluate_signals(self._c["measured"], tr, p))

    def cost(self, theta) -> float:
        """V(theta) of (3.9), measured from one trial."""
        return float(self.sim.final_state(self.s0, self.n_steps, p=self.parameters(theta))[11])

    def costs(self, thetas) -> np.ndarray:
        """V of each parameter in ``thetas`` (one row each), the trials run in one call."""
        P = np.array([self.parameters(th) for th in thetas])
        return self.sim.final_states(self.s0, self.n_steps, P=P)[:, 11]

    def cost_and_gradient(self, theta, h: float = 1e-6) -> tuple[float, np.ndarray]:
        """V(theta) and dV/dtheta by central differences of the simulated V, step ``h``.

        V is deterministic to round-off, so h balances truncation against round-off; the tests hold
        it against :meth:`sensitivity_gradient`, also where the path grazes the kink of (3.49) at
        r = r0.  It costs 2 n_theta + 1 trials and no compilation of the sensitivities.
        """
        theta = np.atleast_1d(np.asarray(theta, float))
        E = np.eye(theta.size) * h
        V = self.costs([theta, *(theta + E), *(theta - E)])
        return float(V[0]), (V[1:1 + theta.size] - V[1 + theta.size:]) / (2 * h)

    def sensitivity_gradient(self, theta) -> tuple[float, np.ndarray]:
        """V(theta) and dV/dtheta from the forward-sensitivity ODE s_theta' = f_s s_theta + f_theta,
        integrated by the same RK4 step (compiled on first use, ~2 s)."""
        nth = self.setup.n_theta
        if self._c["sens"] is None:
            t, s = ca.SX.sym("t"), ca.SX.sym("s", self.N_STATE)
            w, par = ca.SX.sym("w", 1), ca.SX.sym("p", self._ode.size1_in(3))
            S = ca.SX.sym("S", self.N_STATE, nth)
            f = self._ode(t, s, w, par)
            dS = ca.mtimes(ca.jacobian(f, s), S) + ca.jacobian(f, par)[:, :nth]
            aug = ca.Function("arm_trial_sens", [t, ca.vertcat(s, ca.vec(S)), w, par], [ca.vertcat(f, ca.vec(dS))])
            self._c["sens"] = Simulator(aug, self.setup.dt, jit=True)
        x0 = np.concatenate([self.s0, np.zeros(self.N_STATE * nth)])
        X = self._c["sens"].run(x0, self.n_steps, p=self.parameters(theta)).x[-1]
        S_end = X[self.N_STATE:].reshape(nth, self.N_STATE).T
        return float(X[11]), S_end[11].copy()


#: the parameters of one trial (arm, environment, reference parametrisation, weights of (3.9),
#: task, impedance gains of (3.25)-(3.35)), shared by the chapter-3 scenarios and the arm's filter
TRIAL_SCHEMA = {
    "arm": "table-3.1",
    "q0": [float(np.pi / 3), float(-2 * np.pi / 3)],
    "environment": "field",
    "field": {"center": [-0.1, 0.25], "radius": 0.27, "stiffness": 110.0},
    "wall": {"position": 0.015, "stiffness": 1000.0},
    "parametrisation": "quadratic",
    "weights": {"Q": 1.0, "R": 1.0},
    "task": {"start": [0.0, 0.0], "end": [0.0, 0.5], "duration": 4.0},
    "impedance": {"M_D": 0.1, "C_D": 0.7, "G_D": 1.0, "K": 5.0, "Gamma_psi": 0.1},
    "psi_hat0_scale": 0.5,
    "dt": 1e-3,
    "seed": 0,
}

#: what each key of the trial means (:mod:`ricl.verify.schema`)
TRIAL_FIELDS = {
    "dt": RUN["dt"], "seed": RUN["seed"],
    "arm": Field(None, "the arm's parameter set: 'table-3.1', 'table-3.2' or 'chapter-2'", choice(*NAMED)),
    "q0": Field("rad", "initial joint angles [q1, q2]; positions are relative to the end effector there", angles(2)),
    "environment": Field(None, "'field' (the radial force field (3.49)) or 'wall' (a one-sided spring, 3.5)",
                         choice("field", "wall", what=" ((3.49), or the wall of 3.5)")),
    "field.center": Field("m", "centre of the force field (3.49), relative to the start"),
    "field.radius": Field("m", "radius r_0 of the force field (3.49)"),
    "field.stiffness": Field("N/m", "stiffness K_E of the force field (3.49)"),
    "wall.position": Field("m", "the wall's position along the task's axis, relative to the start"),
    "wall.stiffness": Field("N/m", "the wall's stiffness"),
    "parametrisation": Field(None, "the reference x_r(theta): 'quadratic' (Bezier, (3.45)-(3.46)) or "
                                   "'minimum-jerk' (3.50)", choice(*PARAMETRISATIONS)),
    "weights.Q": Field("1", "weight of the tracking error in the cost (3.9) (a scalar is that multiple of I)"),
    "weights.R": Field("1", "weight of the interaction force in the cost (3.9)"),
    "task.start": Field("m", "the task's start point, relative to the start", vector(2)),
    "task.end": Field("m", "the task's end point", vector(2)),
    "task.duration": Field("s", "the task's duration (one trial)", positive),
    "impedance.M_D": Field("kg", "target inertia M_D of the impedance model (3.25)"),
    "impedance.C_D": Field("N s/m", "target damping C_D of (3.25)"),
    "impedance.G_D": Field("N/m", "target stiffness G_D of (3.25)"),
    "impedance.K": Field("N s/m", "feedback gain K of (3.34)"),
    "impedance.Gamma_psi": Field("1", "adaptation gain of Psi_hat in (3.35)"),
    "psi_hat0_scale": Field("1", "Psi_hat(0) = psi_hat0_scale Psi at every trial", nonnegative),
}


def setup(cfg: dict) -> TrialSetup:
    """The :class:`TrialSetup` of a resolved configuration (the keys of :data:`TRIAL_SCHEMA`, parsed by
    :data:`TRIAL_FIELDS` unless they already are)."""
    cfg = schema.parse(cfg, TRIAL_FIELDS)
    arm = TwoLinkArm(NAMED[cfg["arm"]])
    for table in ("field", "wall"):
        schema.unused(cfg, table, TRIAL_SCHEMA[table], f"{table} environment", "environment", table)
    if cfg["environment"] == "field":
        f = cfg["field"]
        env = RadialField(f["center"], f["radius"], f["stiffness"])
    else:
        w = cfg["wall"]
        env = Wall(w["position"], w["stiffness"])   # (checked by Wall, by these names)
    imp = cfg["impedance"]
    with config.within("impedance", imp):
        g = gains(imp["M_D"], imp["C_D"], imp["G_D"], imp["K"], imp["Gamma_psi"])
    task = cfg["task"]
    Q = validate.positive_semidefinite("weights.Q", validate.square("weights.Q", cfg["weights"]["Q"], 2))
    R = validate.positive_definite("weights.R", validate.square("weights.R", cfg["weights"]["R"], 2))
    q0 = np.asarray(cfg["q0"], float)
    sv = np.linalg.svd(np.asarray(arm.jacobian(q0)), compute_uv=False)[-1]
    if sv < SINGULAR * (arm.params.l1 + arm.params.l2):
        raise InputError("q0", f"{q0.tolist()} is (nearly) singular: sigma_min(J) = {sv:.3g} m, needs >= "
                         f"{SINGULAR * (arm.params.l1 + arm.params.l2):.3g} m (bend the elbow: |sin q2| > 0)")
    home, l1, l2 = np.asarray(arm.fk(q0), float).ravel(), arm.params.l1, arm.params.l2
    for key in ("start", "end"):   # the task's straight line lies in the reach disc when its ends do
        d = float(np.linalg.norm(home + np.asarray(task[key], float)))
        if not abs(l1 - l2) <= d <= l1 + l2:
            # the task is relative to the start, so q0 moves it as much as the task's own keys do
            raise InputError(f"task.{key}, q0", f"{list(task[key])} (relative to the start, the tip at q0 = "
                             f"{np.round(q0, 4).tolist()}) puts the tip "
                             f"{d:.4g} m from the shoulder; the arm reaches [{abs(l1 - l2):.4g}, {l1 + l2:.4g}] m")
    dt, duration = float(cfg["dt"]), float(task["duration"])
    validate.steps("task.duration", duration, dt)   # at least one and at most validate.MAX_STEPS steps
    return TrialSetup(arm, env, g, q0, np.asarray(task["start"], float), np.asarray(task["end"], float), duration, Q,
                      R, cfg["parametrisation"], float(cfg["psi_hat0_scale"]) * arm.psi, dt)


#: the box that seeds the search for the known-environment optimum theta* (:mod:`ricl.ocp.trial_optimum`)
GROUND_TRUTH_SCHEMA = {"lower": [-0.3, -0.2], "upper": [0.6, 0.8], "grid": 7}

#: what each key of ``ground_truth`` means
GROUND_TRUTH_FIELDS = {
    "ground_truth.lower": Field(None, "lower corner of the box that seeds the search for theta*, in theta's units",
                                numeric),
    "ground_truth.upper": Field(None, "upper corner of that box", numeric),
    "ground_truth.grid": Field("1", "grid points per axis of that box, at most 50", integer(2, 50)),
}


def ground_truth_box(gt: dict, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ground truth's seeding box (``ground_truth.lower``, ``ground_truth.upper``, each of ``n`` entries),
    checked before any trial runs."""
    lower = validate.vector("ground_truth.lower", gt["lower"], n)
    upper = validate.vector("ground_truth.upper", gt["upper"], n)
    if np.any(lower >= upper):
        raise InputError("ground_truth.upper", f"must exceed ground_truth.lower in every component; got lower "
                         f"{lower.tolist()}, upper {upper.tolist()}")
    return lower, upper


SINGULAR = 0.05  # sigma_min(J) / (l1 + l2) below this: J is treated as (near-)singular


def impedance_gain_document(cfg: dict) -> dict:
    """The ``ricl check`` document of the trial's adaptive impedance controller (3.25)-(3.35)."""
    return {"controller": "adaptive-impedance",
            "gains": {k: cfg["impedance"][k] for k in ("M_D", "C_D", "G_D", "K", "Gamma_psi") if k in cfg["impedance"]}}


def three_iterates(lr) -> str | None:
    """Lemma 1's precondition on a learning result: it compares iterates from theta^1 on (theta^1 is a
    probe), so it needs three."""
    n = len(lr.accepted)
    return None if n >= 3 else f"{n} iterates: nothing to compare (Lemma 1 starts at theta^1, a probe)"


def lemma1_check(lr, where: str = "") -> Check:
    """Lemma 1 on a learning result: V(theta^j) non-increasing over the iterates from theta^1 on; ``where``
    prefixes the detail (e.g. the plant)."""
    V = [lr.V[i] for i in lr.accepted]
    inc = [V[j + 1] - V[j] for j in range(1, len(V) - 1)]
    j = int(np.argmax(inc)) + 1
    return Check(-inc[j - 1], f"{where}max_j V(theta^j+1) - V(theta^j) = {inc[j - 1]:.4g} at j = {j}; over the "
                 f"{len(V)} iterates V went from {V[0]:.4g} to {V[-1]:.4g}", {"max_increase": inc[j - 1], "V": V})
