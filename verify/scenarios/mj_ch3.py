"""mj-ch3-experiment: the experiment of 3.5 on a plant ricl did not write.  The Table 3.2 arm is a MuJoCo model
(:class:`ricl.ocp.mujoco_plants.PlanarArm`: joint motors with a torque limit, a tip force sensor with Gaussian
noise) pressing a deformable surface (a plate on a 1000 N/m spring at 1.5 cm).  Inside each trial the factory's
adaptive impedance controller (``adaptive-impedance``, (3.25)-(3.35)) runs at 1 kHz on the measured joints and
the noisy force; outside, Algorithm 1 learns the minimum-jerk parameter theta (3.50) from the trials' costs
(3.9), computed from the measured tip position and force.  Algorithm 1 also runs, with the same budget, on
ricl's own model of the same task (ch3-experiment's compiled trial), and at the learned theta the same factory
controller drives ricl's arm model through the same loop (:func:`ricl.ocp.plant.serial_arm`); the summary
compares theta, V, the tip and the forces.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import reference_adaptation as ra
from ricl.controllers.impedance import lyapunov
from ricl.ocp import mujoco_loop, mujoco_plants, validate
from ricl.ocp.errors import InputError, NumericalError
from ricl.ocp.plant import ends_trial, serial_arm, start_refused
from ricl.verify import schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import Measurement
from ricl.verify.parts.trial_model import TrialModel
from ricl.verify.schema import Field, integer, names_among, nonnegative, positive, vector

#: ch3-experiment's trial (3.5 analogue), Algorithm 1's budget, and the MuJoCo bench
SCHEMA = {**copy.deepcopy(arm_trial.TRIAL_SCHEMA),
          "arm": "table-3.2", "q0": [0.63, -1.26], "environment": "wall",
          "wall": {"position": 0.015, "stiffness": 1000.0}, "parametrisation": "minimum-jerk",
          "weights": {"Q": 2000.0, "R": 0.001}, "task": {"start": [0.0, 0.0], "end": [0.05, 0.0], "duration": 50.0},
          "impedance": {"M_D": 1.0, "C_D": 120.0, "G_D": 3000.0, "K": 5.0, "Gamma_psi": 0.1},
          "theta0": [1.0], "trials": 4, "compare": ["identified-model"], "mujoco": dict(mujoco_plants.BENCH)}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **arm_trial.TRIAL_FIELDS,
    "theta0": Field("1", "Algorithm 1's theta^0 of (3.50)", vector(1)),
    "trials": Field("1", "Algorithm 1's iterates (2 + 2 (trials - 2) runs on each plant)", integer(2, 12)),
    "compare": Field(None, "ricl's learners run besides Algorithm 1, on both plants (max(trials, 15) runs each)",
                     names_among(*ra.LEARNERS[1:], "identified-model")),
    "mujoco.torque_limit": Field("N m", "MuJoCo bench: each joint motor's torque limit", positive),
    "mujoco.plate_mass": Field("kg", "MuJoCo bench: the deformable surface's moving mass", positive),
    "mujoco.damping_ratio": Field("1", "MuJoCo bench: the surface spring's damping ratio", positive),
    "mujoco.force_noise": Field("N", "MuJoCo bench: the force sensor's noise, standard deviation per axis",
                                nonnegative),
    "mujoco.timestep": Field("s", "MuJoCo's time step (the controller's dt must be a multiple of it)", positive),
}


@dataclass
class MjCh3Run:
    cfg: dict
    learning: ra.LearningResult          # Algorithm 1 on MuJoCo
    model_learning: ra.LearningResult    # Algorithm 1 on ricl's model of the same trial
    final: dict                          # the MuJoCo trial at the learned theta: t, x, f, f_true, tau, V
    model_final: dict                    # ricl's model at the same theta
    wall_time_s: float
    others: dict                         # name -> (LearningResult on MuJoCo, on ricl's model) of ``compare``
    controller: str | None = None        # the user's controller that ran the trials (None: the factory's)
    skipped: dict = field(default_factory=dict)   # learner -> why it did not run


#: the keys that set each measurement of a trial's start: the wall (the force), the initial joints
START = {"f": "wall", "q": "q0", "qd": "q0"}


class MujocoTrial:
    """One trial on a plant: theta -> the measured cost V of (3.9) (and, with ``record``, the samples).  A fresh
    plant and factory controller each trial, as the robot is reset between trials.  The force sensor's noise is
    the same sequence (``seed``) in every trial, so that V differs between trials by theta, not by the draw
    (common random numbers: a learner cannot gain by a lucky draw).  The plant is the MuJoCo
    bench, or with ``model`` ricl's own arm (:func:`ricl.ocp.plant.serial_arm`) in the same loop.  ``controller``: a
    user's arm controller in place of the factory's, reset before each trial (Theorem 1's W is then not recorded:
    it is the thesis's law's)."""

    def __init__(self, cfg, st: arm_trial.TrialSetup, model: bool = False, controller=None):
        self.cfg, self.st, self.model, self.controller = cfg, st, model, controller
        self.x_home = np.asarray(st.arm.fk(st.q0), float).ravel()
        self.n = validate.steps("task.duration", st.duration, st.dt)
        self._paths, self.T = arm_trial.ArmTrial.paths(st), st.dt * np.arange(self.n + 1)
        q, qd, w = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("w", 7)
        arm, g = st.arm, st.gains                 # W of (3.36) with ricl's model at the measured state
        x = arm.fk(q) - ca.DM(self.x_home)
        z = ca.mtimes(arm.jacobian(q), qd) + ca.mtimes(ca.DM(g.Gamma), x) - w[0:2]          # (3.33)
        W = lyapunov(z, arm.cartesian_model(q, qd, ca.DM(arm.psi))[0], w[2:7] - ca.DM(arm.psi), g.Gamma_psi)
        self._W = ca.Function("W", [q, qd, w], [W])

    def __call__(self, theta, record: bool = False):
        """V of (3.9) at ``theta``; with ``record``, the samples of the trial too, and Theorem 1's W along it."""
        rec = self._samples(theta)
        if not record:
            return rec["V"]
        w = rec.pop("w")
        if self.controller is None:
            rec["W"] = self._W.map(self.n + 1)(rec["q"].T, rec["qd"].T, w.T).full().ravel()
        return rec

    def _samples(self, theta) -> dict:
        """One trial: V and the samples (t, x, f, f_true, tau, x_r, q, qd and the controller's state w)."""
        st, cfg, imp = self.st, self.cfg, self.cfg["impedance"]
        X_r, X_t = (np.asarray(v, float).T for v in self._paths(self.T[None, :], np.atleast_1d(theta)))
        if self.model:
            plant = serial_arm(st.arm, st.q0, st.environment, self.x_home, st.dt)
        else:
            plant = mujoco_plants.PlanarArm(st.arm.params, st.q0, self.x_home[0] + st.environment.position,
                                            st.environment.stiffness, dict(cfg["mujoco"]), seed=cfg["seed"])
        if self.controller is None:
            ctrl = controllers.make("adaptive-impedance", arm=cfg["arm"], M_D=imp["M_D"], C_D=imp["C_D"],
                                    G_D=imp["G_D"], K=imp["K"], Gamma_psi=imp["Gamma_psi"],
                                    psi_hat0_scale=cfg["psi_hat0_scale"], x_home=self.x_home)
        else:
            ctrl = self.controller
            ctrl.reset()
        n, dt = self.n, st.dt
        x, f, ft, tau, q, qd = (np.zeros((n + 1, 2)) for _ in range(6))
        w = np.zeros((n + 1, np.size(getattr(ctrl, "state", 0))))    # the controller's [x_l, Psi_hat]
        start = None
        if not self.model and self.controller is None:   # the factory's controller on MuJoCo: the periods in C
            start = mujoco_loop.arm_trial(plant, ctrl, self.T, X_r, dt, self.x_home,
                                          {"x": x, "f": f, "f_true": ft, "q": q, "qd": qd, "w": w, "tau": tau})
        for k in range(start or 0, n + 1):
            if k == start:   # measured by the native loop, which left this period's step to this loop
                m = {"q": q[k], "qd": qd[k], "f": f[k]}
            else:
                m = plant.measure()
                x[k], f[k], ft[k], q[k], qd[k] = m["x"] - self.x_home, m["f"], m["f_true"], m["q"], m["qd"]
                w[k] = getattr(ctrl, "state", 0)
            if k < n:
                try:
                    tau[k] = ctrl.step(self.T[k], m["q"], m["qd"], m["f"], X_r[k], dt)
                except (InputError, NumericalError) as exc:
                    if not ends_trial(exc, k, m):   # the configuration's own start
                        raise start_refused(exc, START) from None
                    # the arm left the controller's range (a measurement beyond it, a non-finite law) or the theta
                    # tried gave a reference beyond it: the trial diverged, its V NaN and its samples NaN from here,
                    # as ricl's model's trials give (:class:`ricl.verify.parts.plant_trial.PlantTrial`)
                    for a in (x, f, ft, tau, q, qd, w):
                        a[k:] = np.nan
                    break
                plant.apply(tau[k], dt)
        e = x - X_t
        dV = np.einsum("ki,ij,kj->k", e, st.Q, e) + np.einsum("ki,ij,kj->k", f, st.R, f)
        V = float(dt * (dV.sum() - 0.5 * (dV[0] + dV[-1])))          # (3.9) by the trapezoid rule
        return {"t": self.T, "x": x, "f": f, "f_true": ft, "tau": tau, "x_r": X_r, "V": V, "q": q, "qd": qd, "w": w}

    def measure(self, theta) -> Measurement:
        """The trial as the robot records it (the identified-model learner's input): V and the samples of x,
        the measured f, q, q' and tau."""
        rec = self._samples(theta)
        return Measurement(rec["V"], lambda: {k: rec[k] for k in ("x", "f", "q", "qd", "tau")})


def run(cfg: dict, controller=None) -> MjCh3Run:
    """Algorithm 1 (and ``compare``) on MuJoCo and on ricl's model; ``controller``: a user's arm controller
    (``step(t, q, qd, f, x_r, dt) -> tau``, ``reset()``) runs every trial on both in place of the factory's."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    mujoco_plants.require()
    if cfg["environment"] != "wall" or cfg["parametrisation"] != "minimum-jerk":
        raise InputError("environment", "the MuJoCo bench is the wall of 3.5 with the minimum-jerk reference (3.50)")
    mujoco_plants.check_timestep("mujoco.timestep", cfg["mujoco"]["timestep"], cfg["dt"])
    full = {k: copy.deepcopy(cfg[k]) for k in arm_trial.TRIAL_SCHEMA}
    st = arm_trial.setup(full)
    theta0 = np.asarray(cfg["theta0"], float)
    runs = 2 + (int(cfg["trials"]) - 2) * 2 ** theta0.size
    compare = cfg["compare"] if isinstance(cfg["compare"], list) else [cfg["compare"]]
    who, skipped = None, {}
    if controller is not None:
        from ricl.verify.parts.plant_trial import MODELS_THE_LAW, PlantTrial, arm_controller

        who = arm_controller(controller)
        if "identified-model" in compare:
            skipped["identified-model"] = MODELS_THE_LAW
            compare = [n for n in compare if n != "identified-model"]
    trial = MujocoTrial(cfg, st, controller=controller)
    learning = ra.learn("algorithm1", trial, theta0, runs)
    model = arm_trial.ArmTrial(st) if controller is None else PlantTrial(st, controller)
    model_learning = ra.learn("algorithm1", model.cost, theta0, runs)
    others = {}
    for name in compare:
        budget = max(int(cfg["trials"]), 15)
        if name == "identified-model":      # the minimum-jerk scale's trust radius, as ch3-experiment's
            others[name] = (ra.learn(name, trial.measure, theta0, budget, model=TrialModel(model), radius=0.2),
                            ra.learn(name, model.measure, theta0, budget, model=TrialModel(model), radius=0.2))
        else:
            seeded = {"seed": cfg["seed"]} if name == "bayesian" else {}
            others[name] = (ra.learn(name, trial, theta0, budget, radius=0.2, **seeded),
                            ra.learn(name, model.cost, theta0, budget, radius=0.2, **seeded))
    final = trial(learning.theta, record=True)
    model_final = MujocoTrial(cfg, st, model=True, controller=controller)(learning.theta, record=True)
    return MjCh3Run(cfg, learning, model_learning, final, model_final, time.perf_counter() - t0, others, who,
                    skipped)


def summary(r: MjCh3Run) -> dict:
    a, b = r.final, r.model_final
    dx = np.linalg.norm(a["x"] - b["x"], axis=1)
    df = np.linalg.norm(a["f_true"] - b["f_true"], axis=1)
    V = [r.learning.V[i] for i in r.learning.accepted]
    Vm = [r.model_learning.V[i] for i in r.model_learning.accepted]
    return {"theta": r.learning.theta.tolist(), "V": V, "theta_model": r.model_learning.theta.tolist(),
            "V_model": Vm, "runs": len(r.learning.V),
            "learners": {name: {"theta": a_.theta.tolist(), "V_final": a_.V_final, "V_0": a_.V[0], "runs": len(a_.V),
                                "theta_model": b_.theta.tolist(), "V_final_model": b_.V_final}
                         for name, (a_, b_) in r.others.items()},
            "gap": {"V_at_theta_mujoco": a["V"], "V_model_at_theta_mujoco": b["V"],
                    "rms_position_gap": float(np.sqrt(np.mean(dx**2))), "max_position_gap": float(dx.max()),
                    "rms_force_gap": float(np.sqrt(np.mean(df**2))), "max_force_mujoco": float(
                        np.abs(a["f_true"][:, 0]).max()), "max_force_model": float(np.abs(b["f"][:, 0]).max()),
                    "max_abs_tau": float(np.abs(a["tau"]).max()),
                    "theorem1_W": {name: _W_record(rec["W"]) for name, rec in (("mujoco", a), ("model", b))
                                   if "W" in rec},
                    "torque_limit": float(r.cfg["mujoco"]["torque_limit"])},
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s,
            "real_time_factor": (len(r.learning.V) + sum(len(a_.V) for a_, _ in r.others.values()))
            * float(r.cfg["task"]["duration"]) / r.wall_time_s}


def _W_record(W: np.ndarray) -> dict:
    """Theorem 1's W along a trial: its ends, the largest rise over one step and how many steps rise."""
    d = np.diff(W)
    return {"W_0": float(W[0]), "W_end": float(W[-1]), "max_step_rise": float(d.max()),
            "rising_steps": int(np.sum(d > 1e-12 * W[0]))}


def trace(r: MjCh3Run):
    from ricl.ocp.simulate import Trace

    a = r.final
    tr = Trace(a["t"], np.hstack([a["x"], a["f"]]), a["tau"][:-1], ["x1", "x2", "f1", "f2"])
    tr.signals.update({"x_r": a["x_r"], "f_true": a["f_true"]})
    return tr


def gain_documents(cfg: dict) -> list[dict]:
    return [arm_trial.impedance_gain_document(cfg)]


def _three_iterates(r: MjCh3Run) -> str | None:
    return arm_trial.three_iterates(r.learning)


def _V_monotone(r: MjCh3Run) -> Check:
    return arm_trial.lemma1_check(r.learning, "on MuJoCo (measured: noisy force, actual tip), ")


def _learned(name: str):
    def check(r: MjCh3Run) -> Check:
        lr = r.others[name][0]
        return Check(lr.V[0] - lr.V_final, f"on MuJoCo, {name}: V(theta^0) = {lr.V[0]:.5g} -> {lr.V_final:.5g} at "
                     f"theta = {np.round(lr.theta, 5).tolist()} after {len(lr.V)} runs (ricl's model: "
                     f"{r.others[name][1].V_final:.5g} at {np.round(r.others[name][1].theta, 5).tolist()})",
                     {"V0": lr.V[0], "V_final": lr.V_final})
    return check


CLAIMS = [
    Claim("mj-ch3.identified-model", "(3.9), 3.2", "on the MuJoCo bench, ricl's identified-model learner lowers the "
          "measured cost below V(theta^0)", "strict", _learned("identified-model"), kind="ricl",
          applies=lambda r: "identified-model" in r.others, strict=True),
    Claim("mj-ch3.lemma1", "(3.14), (3.20), Lemma 1", "on the MuJoCo bench, V(theta^j) is non-increasing over "
          "Algorithm 1's iterates", "exact", _V_monotone, _three_iterates),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("mujoco:ARM_FIGURES",)
