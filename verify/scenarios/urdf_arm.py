r"""Chapter 3 on a URDF arm (issue 23): the joint-space reading of the adaptive Cartesian impedance law
(3.25)-(3.35) (:mod:`ricl.controllers.redundant_impedance`) drives any serial arm of a URDF (default the
shipped 7-joint arm) along the quadratic Bezier reference (3.45) through the radial force field (3.49), in
3-D; the arm's null space is held by the posture term -k_0 (q - q_0).  With ``trials`` > 0 a reference
adaptation learner of 3.2 (Algorithm 1 by default) first learns theta from the trials' costs V(theta) of
(3.9), the field unknown to it, and the run shown is the one at the learned theta.  Optionally the joint
torques pass through the second-order CBF filter (:class:`ricl.controllers.arm_cbf.ArmWorkspaceFilter`)
that keeps the end effector inside a workspace box.

Without the filter the law runs in continuous time, as Theorem 1 assumes: the state
s = [q, q', x_l (3), Psi_hat (10 per link), int_0^t s'K_q s, V] is integrated by RK4, with V the cost (3.9)
against the task trajectory (3.46); theta is a run-time parameter, so one compiled loop serves every trial.
With the filter the torque is computed and filtered once per step and held over it (zero-order hold), as in
``cbf-arm``.
Positions are relative to the end effector's position at q_0 (3.4.1: x(t0) = 0).
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ricl.controllers import redundant_impedance as ri
from ricl.controllers import reference_adaptation as ra
from ricl.controllers.arm_cbf import ArmWorkspaceFilter
from ricl.controllers.slotine_li import lyapunov
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.force_field import RadialField
from ricl.ocp.loop import Loop
from ricl.ocp.native import NativeFunction
from ricl.ocp.simulate import Simulator, Trace, evaluate_signals, rk4_step
from ricl.ocp.trajectory import quadratic_reference, task_trajectory
from ricl.ocp.urdf import SHIPPED, SerialArm, load, shipped
from ricl.verify import config, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import arm_trial, compiled, filter_checks
from ricl.verify.schema import RUN, Field, angles, choice, flag, integer, nonnegative, positive, vector

SCHEMA = {
    "arm": {"urdf": "ricl_7dof", "base": "", "tip": ""},
    "q0": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0],
    "field": {"center": [-0.05, 0.15, 0.0], "radius": 0.16, "stiffness": 110.0},
    "theta": [0.0, 0.15, 0.1],
    "weights": {"Q": 1.0, "R": 1.0},
    "trials": 4,
    "learner": "algorithm1",
    "task": {"end": [0.0, 0.3, 0.0], "duration": 4.0},
    "impedance": {"M_D": 0.5, "C_D": 8.0, "G_D": 20.0, "K_q": 0.5, "Gamma_psi": 0.5, "posture": 2.0},
    "psi_hat0_scale": 0.5,
    "horizon": 4.0,
    "dt": 1e-3,
    "seed": 0,
    "workspace": {"lower": [-0.1, -0.1, -0.1], "upper": [0.1, 0.35, 0.03]},
    "filter": {"enabled": False, "alpha1": 10.0, "alpha2": 10.0, "tau_max": 80.0},
}


def _text(key: str, value) -> None:
    if not isinstance(value, str):
        raise InputError(key, f"must be a string; got {value!r}")


def _urdf(key: str, value) -> None:
    _text(key, value)
    if value not in SHIPPED and not Path(value).is_file():
        raise InputError(key, f"must name a URDF file or one ricl ships ({', '.join(SHIPPED)}); got {value!r}")


#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    "dt": RUN["dt"], "seed": RUN["seed"], "horizon": RUN["horizon"],
    "arm.urdf": Field(None, f"the arm: a URDF file's path, or one ricl ships ({', '.join(SHIPPED)})", _urdf),
    "arm.base": Field(None, "the chain's base link ('': the URDF's root)", _text),
    "arm.tip": Field(None, "the chain's tip link, whose origin is the end effector ('': the URDF's only leaf)",
                     _text),
    "q0": Field("rad", "initial joint angles (one per moving joint); also the posture the null space is held to",
                angles()),
    "field.center": Field("m", "centre of the radial force field (3.49), a ball in 3-D, relative to the start",
                          vector(3)),
    "field.radius": Field("m", "radius r_0 of the force field (3.49)", positive),
    "field.stiffness": Field("N/m", "stiffness K_E of the force field (3.49)", nonnegative),
    "theta": Field("m", "the middle control point theta of the quadratic Bezier reference (3.45); with trials > 0 "
                        "the learner's theta^0", vector(3)),
    "weights.Q": Field("1/m^2", "weight of the tracking error in the cost (3.9) (a scalar is that multiple of I)"),
    "weights.R": Field("1/N^2", "weight of the interaction force in the cost (3.9)"),
    "trials": Field("1", "reference adaptation before the run: Algorithm 1's iterates (2 + (trials - 2) 2^3 runs) "
                         "or the other learners' runs; 0: none, the run at theta", integer(0, 30)),
    "learner": Field(None, "the reference adaptation learner: 'algorithm1' (the thesis's) or one of ricl's",
                     choice(*ra.LEARNERS)),
    "task.end": Field("m", "the reference's end point x_f of (3.45), relative to the start", vector(3)),
    "task.duration": Field("s", "the time the reference takes from start to end (then it holds x_f)", positive),
    "impedance.M_D": Field("kg", "target inertia M_D of (3.25) (a scalar is that multiple of I)"),
    "impedance.C_D": Field("N s/m", "target damping C_D of (3.25)"),
    "impedance.G_D": Field("N/m", "target stiffness G_D of (3.25)"),
    "impedance.K_q": Field("N m s/rad", "joint feedback K_q of the joint-space law (on s = q' - q'_v)"),
    "impedance.Gamma_psi": Field("1", "adaptation gain Gamma_psi of (3.35)"),
    "impedance.posture": Field("1/s", "null-space posture gain k_0 of q'_v = J+ x_v - (I - J+J) k_0 (q - q_0)",
                               nonnegative),
    "psi_hat0_scale": Field("1", "Psi_hat(0) = scale * Psi (the URDF's parameters)", nonnegative),
    "workspace.lower": Field("m", "the workspace box's lower corner, relative to the start", vector(3)),
    "workspace.upper": Field("m", "the workspace box's upper corner, relative to the start", vector(3)),
    "filter.enabled": Field(None, "run the second-order CBF filter on the joint torques", flag),
    "filter.alpha1": Field("1/s", "first class-K rate of the second-order barrier", positive),
    "filter.alpha2": Field("1/s", "second class-K rate of the second-order barrier", positive),
    "filter.tau_max": Field("N m", "joint torque limit |tau_i| <= tau_max", positive),
}

_ARMS: dict = {}


def arm_of(cfg) -> SerialArm:
    """The SerialArm of ``cfg.arm`` (cached per file, its modification time, base and tip)."""
    a = cfg["arm"]
    path = shipped(a["urdf"]) if a["urdf"] in SHIPPED else Path(a["urdf"]).resolve()
    key = (str(path), path.stat().st_mtime_ns, a["base"], a["tip"])
    if key not in _ARMS:
        with config.within("arm", a):
            _ARMS[key] = load(path, a["base"] or None, a["tip"] or None, field="arm.urdf")
    return _ARMS[key]


@dataclass
class UrdfArmRun:
    cfg: dict
    arm: SerialArm
    trace: Trace
    filt: ArmWorkspaceFilter | None
    wall_time_s: float
    Kq: np.ndarray
    Gamma_psi: np.ndarray
    min_h_half_dt: float | None = None   # min_t h of the same run at dt/2 (the workspace claim's tolerance)
    learning: ra.LearningResult | None = None   # the reference adaptation before the run (trials > 0)


def _planes(cfg) -> list:
    lo, hi = (np.asarray(cfg["workspace"][k], float) for k in ("lower", "upper"))
    if not np.all(lo < hi):
        raise InputError("workspace", f"needs lower < upper in every coordinate; got {lo.tolist()}, {hi.tolist()}")
    eye = np.eye(3)
    return [(e.tolist(), float(u)) for e, u in zip(eye, hi, strict=True)] + \
           [((-e).tolist(), float(-v)) for e, v in zip(eye, lo, strict=True)]


def _loop(cfg, arm: SerialArm):
    """The closed loop's Functions: ode(t, s, tau_filter, p) with p = [use the held torque?, theta (3)] and
    the signals; x_home, gains.  The law is the factory's redundant-impedance controller's."""
    imp, n, npsi = cfg["impedance"], arm.n, arm.psi.size
    q0 = np.asarray(cfg["q0"], float)
    x_home = np.asarray(arm.fk(q0), float).ravel()
    with config.within("impedance", imp):
        c = ri.RedundantImpedanceController(arm, M_D=imp["M_D"], C_D=imp["C_D"], G_D=imp["G_D"], K_q=imp["K_q"],
                                            Gamma_psi=imp["Gamma_psi"], posture=imp["posture"], q0=q0,
                                            x_home=x_home)
    g = c.gains
    fe = cfg["field"]
    field = RadialField(fe["center"], fe["radius"], fe["stiffness"])
    task = cfg["task"]
    loop = Loop(ca.SX.sym("p", 4), ca.SX.sym("tau", n))
    t, u, p = loop.t, loop.held, loop.parameters
    q = loop.state("q", [f"q{i + 1}" for i in range(n)])
    qd = loop.state("qd", [f"qd{i + 1}" for i in range(n)])
    w = loop.state("impedance", ["xl1", "xl2", "xl3", *(f"psi_hat{i}" for i in range(npsi))])
    loop.state("int_sKs", ["int_sKs"])
    loop.state("V", ["V"])
    x = arm.fk(q) - ca.DM(x_home)
    f = field.force(x)
    sn, x_f = ca.fmin(t / task["duration"], 1.0), np.asarray(task["end"], float)
    x_r = quadratic_reference(p[1:4], np.zeros(3), x_f, sn)
    x_t = task_trajectory(np.zeros(3), x_f, sn)
    with config.within("weights", cfg["weights"]):
        Q, R = (validate.positive_semidefinite(k, validate.square(k, cfg["weights"][k], 3)) for k in ("Q", "R"))
    tau_nom, sig = loop.law("impedance", c.law, q=q, qd=qd, f=f, x_r=x_r)
    sv = sig["s"]
    tau = p[0] * u + (1 - p[0]) * tau_nom                    # p_0 = 1: the filter's held torque
    psi = ca.DM(arm.psi)
    sKs = ca.mtimes([sv.T, ca.DM(g.K), sv])
    e = x - x_t
    loop.rate("q", qd)
    loop.rate("qd", arm.forward_dynamics(q, qd, tau, f, psi))
    loop.rate("int_sKs", sKs)
    loop.rate("V", ca.mtimes([e.T, ca.DM(Q), e]) + ca.mtimes([f.T, ca.DM(R), f]))       # (3.9)
    M = arm.joint_model(q, qd, psi)[0]
    pt = w[3:] - psi
    W = lyapunov(sv, M, pt, g.Gamma_psi)
    loop.signal(W=W, sKs=sKs, s2=ca.sumsqr(sv), psi_energy=0.5 * ca.mtimes([pt.T, ca.DM(g.Gamma_psi), pt]), x=x,
                x_r=x_r, f=f, tau=tau, tau_nom=tau_nom, z=sig["z"], posture_error=ca.norm_2(q - ca.DM(q0)))
    ode, signals = loop.functions("urdf_arm")
    return ode, signals, x_home, g.K, g


def _functions(cfg, arm):
    key = (id(arm), json.dumps(schema.plain({k: cfg[k] for k in ("q0", "field", "task", "impedance", "weights")}),
                               sort_keys=True))
    return compiled.loop("urdf_arm", key, lambda: _loop(cfg, arm))


def run(cfg: dict, *, half_dt: bool = True) -> UrdfArmRun:
    """The closed loop (continuous without the filter, torques held per step with it); with the filter and
    ``half_dt`` also the min h of the same run at dt/2 (for the workspace claim)."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    arm = arm_of(cfg)
    ri.require_task(arm, "arm.urdf")
    if np.size(cfg["q0"]) != arm.n or np.ndim(cfg["q0"]) != 1:   # (a bare number is a vector of one here)
        raise InputError("q0", f"the arm has {arm.n} moving joints ({', '.join(arm.joint_names)}); got "
                               f"{np.size(cfg['q0'])} angles")
    _reachable(cfg, arm)
    ode, signals, x_home, Kq, g = _functions(cfg, arm)
    dt, n = cfg["dt"], int(round(cfg["horizon"] / cfg["dt"]))
    s0 = np.concatenate([cfg["q0"], np.zeros(arm.n + 3), cfg["psi_hat0_scale"] * arm.psi, [0.0, 0.0]])
    names = [*(f"q{i + 1}" for i in range(arm.n)), *(f"qd{i + 1}" for i in range(arm.n)), "xl1", "xl2", "xl3",
             *(f"psi_hat{i}" for i in range(arm.psi.size)), "int_sKs", "V"]
    fc, filt, half, learning = cfg["filter"], None, None, None
    theta = np.asarray(cfg["theta"], float)
    if not fc["enabled"]:
        sim = Simulator(ode, dt, names, jit=True)
        if cfg["trials"] > 0:
            learning = _learn(cfg, sim, s0, n, theta)
            theta = learning.theta
        tr = sim.run(s0, n, p=[0.0, *theta]).require_finite(dt)
    else:
        with config.within("filter", fc):
            filt = ArmWorkspaceFilter(arm, _planes(cfg), x_home=x_home, alpha1=fc["alpha1"], alpha2=fc["alpha2"],
                                      tau_max=fc["tau_max"])
        if cfg["trials"] > 0:
            raise InputError("trials", "reference adaptation runs the law unfiltered; set trials=0 with "
                                       "filter.enabled = true")
        tr = _filtered(cfg, arm, ode, signals, filt, s0, n, names, theta)
        if half_dt:
            half = float(run({**copy.deepcopy(cfg), "dt": dt / 2}, half_dt=False).trace.signals["h_workspace"].min())
    p = [1.0 if fc["enabled"] else 0.0, *theta]
    tr.signals.update(evaluate_signals(signals, tr, p))
    if filt is not None:
        tr.signals["h_workspace"] = np.array(filt.position_barrier.map(tr.t.size)(tr.x[:, :arm.n].T)).T
    return UrdfArmRun(cfg, arm, tr, filt, time.perf_counter() - t0, Kq, g.Gamma_psi, half, learning)


def _reachable(cfg, arm: SerialArm) -> None:
    """The run's preconditions on the task, before it runs: J(q0) of rank 3 (the law's J+), and the reference
    (3.45) at theta and the task's end within the ball the tip can reach (:attr:`ricl.ocp.urdf.SerialArm.reach`)."""
    q0 = np.asarray(cfg["q0"], float)
    sv = ri.task_singular_values(arm, q0)
    if ri.task_rank_margin(sv) <= 0:
        raise InputError("q0", f"the tip's Jacobian there has singular values {np.round(sv, 6).tolist()}: rank < 3, "
                               "so the joint-space law's J+ = J'(JJ')^-1 does not exist (move q0 off the singularity)")
    if arm.reach is None:
        return
    center, radius = arm.reach
    home = np.asarray(arm.fk(q0), float).ravel()
    x_f = np.asarray(cfg["task"]["end"], float)
    path = _reference_points(cfg, x_f)
    for key, points in (("task.end", [x_f]), ("theta", path)):
        d = np.linalg.norm(home + np.asarray(points) - center, axis=1)
        if d.max() > radius:
            k = int(np.argmax(d))
            raise InputError(f"{key}, q0", f"puts the tip (relative to the start, the tip at q0) at "
                                           f"{np.round(home + np.asarray(points)[k], 4).tolist()} m, "
                                  f"{d[k]:.3g} m from the arm's first joint, beyond its reach {radius:.3g} m")


def _reference_points(cfg, x_f) -> np.ndarray:
    """101 points of the reference (3.45) at ``theta``, relative to the start."""
    s = ca.SX.sym("s")
    f = ca.Function("x_r", [s], [quadratic_reference(np.asarray(cfg["theta"], float), np.zeros(3), x_f, s)])
    return np.asarray(f.map(101)(np.linspace(0.0, 1.0, 101)[None, :]), float).T


def _learn(cfg, sim: Simulator, s0, n: int, theta0) -> ra.LearningResult:
    """The learner over trials theta -> V(theta) of (3.9) (the final state's V: the field is not read)."""
    def cost(theta) -> float:
        return float(sim.final_state(s0, n, p=[0.0, *theta])[-1])

    name, trials = cfg["learner"], int(cfg["trials"])
    if name == "algorithm1":
        if trials < 2:
            raise InputError("trials", "Algorithm 1 needs at least 2 iterates (theta^0 and the probe theta^1)")
        return ra.learn(name, cost, theta0, 2 + (trials - 2) * 2**theta0.size)
    return ra.learn(name, cost, theta0, max(trials, 15), **({"seed": cfg["seed"]} if name == "bayesian" else {}))


def _filtered(cfg, arm, ode, signals, filt, s0, n, names, theta) -> Trace:
    """The zero-order-hold loop: tau_nom from the state, filtered, held over one RK4 step."""
    dt, k_n = cfg["dt"], arm.n
    t, s = ca.SX.sym("t"), ca.SX.sym("s", s0.size)
    pv = ca.DM([0.0, *theta])
    sig = signals(t, s, ca.SX.zeros(k_n), pv)
    outs = dict(zip(signals.name_out(), sig, strict=True))
    ctrl = NativeFunction(ca.Function("urdf_arm_ctrl", [ca.vertcat(t, s)], [ca.densify(ca.vertcat(
        outs["tau_nom"], outs["f"]))]))
    u = ca.SX.sym("u", k_n)
    step = NativeFunction(ca.Function("urdf_arm_rk4", [ca.vertcat(s, t, u)], [rk4_step(ode, dt)(
        s, t, u, ca.DM([1.0, *theta]))]))
    T = dt * np.arange(n + 1)
    S, U, Z, P, results = (np.empty((n + 1, s0.size)), np.empty((n, k_n)), np.empty((n, k_n)), np.empty((n, 3)),
                           [])
    S[0] = s0
    for k in range(n):
        out = ctrl(np.concatenate(((T[k],), S[k])))
        Z[k], P[k] = out[:k_n], out[k_n:]
        r = filt.filter(S[k, :k_n], S[k, k_n:2 * k_n], Z[k], P[k])
        results.append(r)
        U[k] = r.u
        S[k + 1] = step(np.concatenate((S[k], (T[k],), U[k])))
        if not np.isfinite(S[k + 1]).all():   # diverged: require_finite says when
            S[k + 2:], U[k + 1:] = np.nan, np.nan
            break
    tr = Trace(T, S, U, names).require_finite(dt)
    tr.signals["u_nom"], tr.signals["filter_p"] = Z, P
    f_end = ctrl(np.concatenate(((T[-1],), S[-1])))[k_n:]
    filter_checks.record_filter(tr, results, filt.qp.constraints(S[-1, :2 * k_n], T[-1], f_end)[0])
    return tr


def summary(r: UrdfArmRun) -> dict:
    s = r.trace.signals
    e = np.linalg.norm(s["x"] - s["x_r"], axis=1)
    out = {"joints": r.arm.n, "max_abs_force": float(np.linalg.norm(s["f"], axis=1).max()),
           "rms_reference_error": float(np.sqrt(np.mean(e**2))), "final_reference_error": float(e[-1]),
           "max_abs_tau": float(np.abs(s["tau"]).max()), "W_0": float(s["W"][0]), "W_final": float(s["W"][-1]),
           "max_posture_error": float(s["posture_error"].max()),
           "V_run": float(r.trace.x[-1, r.trace.state_names.index("V")])}
    if r.learning is not None:
        lr = r.learning
        out.update({"learner": r.cfg["learner"], "theta": lr.theta.tolist(), "V": [lr.V[i] for i in lr.accepted],
                    "trial_runs": len(lr.V)})
    if r.filt is not None:
        out["min_workspace_margin"] = float(s["h_workspace"].min())
        out.update(filter_checks.filter_summary(r.trace))
    out.update({"dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s})
    return out


def trace(r: UrdfArmRun) -> Trace:
    return r.trace


def _continuous(r: UrdfArmRun) -> bool:
    """Theorem 1 speaks of the law itself: its claims apply to the unfiltered, continuous loop."""
    return r.filt is None


def _W_monotone(r: UrdfArmRun) -> Check:
    W = r.trace.signals["W"]
    rise = np.diff(W)
    k = int(np.argmax(rise))
    return Check(float(1e-9 * W[0] - rise[k]), f"largest step rise of W {rise[k]:.3g} at t = {r.trace.t[k]:.3f} s "
                 f"(W(0) = {W[0]:.4g}, W(end) = {W[-1]:.4g})", {"max_rise": float(rise[k]), "W_0": float(W[0])})


def _W_identity(r: UrdfArmRun) -> Check:
    """W(t) - W(0) + int_0^t s'K_q s = 0, the integral carried in the RK4 state (so both sides have the
    integrator's order)."""
    W, integral = r.trace.signals["W"], r.trace.x[:, r.trace.state_names.index("int_sKs")]
    gap = np.abs(W - W[0] + integral)
    k = int(np.argmax(gap))
    return Check(float(1e-8 * W[0] - gap[k]), f"max |W(t) - W(0) + int s'K_q s| = {gap[k]:.3g} at t = "
                 f"{r.trace.t[k]:.3f} s (W(0) = {W[0]:.4g})", {"gap": float(gap[k])})


def _L2(r: UrdfArmRun) -> Check:
    """lambda_min(K_q) int |s|^2 <= W(0), the joint-space (3.44): s in L2, hence z = J s in L2."""
    s2, W0 = r.trace.signals["s2"], float(r.trace.signals["W"][0])
    lhs = float(np.linalg.eigvalsh(r.Kq).min() * np.trapezoid(s2, r.trace.t))
    return Check(W0 - lhs, f"lambda_min(K_q) int |s|^2 = {lhs:.4g} <= W(0) = {W0:.4g}", {"lhs": lhs, "W_0": W0})


def _bounded(r: UrdfArmRun) -> Check:
    e, W0 = r.trace.signals["psi_energy"], float(r.trace.signals["W"][0])
    k = int(np.argmax(e))
    return Check(W0 - float(e[k]), f"max 1/2 Psi~'Gamma Psi~ = {e[k]:.4g} at t = {r.trace.t[k]:.3f} s, W(0) = "
                 f"{W0:.4g}", {"max": float(e[k]), "W_0": W0})


def _torques(r: UrdfArmRun) -> Check:
    return filter_checks.torque_limits_check(r.trace.u, float(r.cfg["filter"]["tau_max"]))


def gain_documents(cfg: dict) -> list[dict]:
    """The joint-space impedance law's ``ricl check`` document and, when enabled, the filter's."""
    imp, a = cfg["impedance"], cfg["arm"]
    law = {"arm": a["urdf"], "base": a["base"] or None, "tip": a["tip"] or None, "q0": list(cfg["q0"]),
           **{k: imp[k] for k in ("M_D", "C_D", "G_D", "K_q", "Gamma_psi", "posture")}}
    docs = [{"controller": "redundant-impedance", "gains": law}]
    f = cfg["filter"]
    if f["enabled"]:
        docs.append({"controller": "cbf-arm", "gains": {k: f[k] for k in ("alpha1", "alpha2", "tau_max")}})
    return docs


def _reference_margin(r: UrdfArmRun) -> np.ndarray:
    x_r = r.trace.signals["x_r"]
    return np.column_stack([d - x_r @ np.asarray(nrm) for nrm, d in _planes(r.cfg)])


def _workspace(r: UrdfArmRun) -> Check:
    return filter_checks.workspace_check(r, _reference_margin(r))


_LAW = "(3.25)-(3.35), joint-space reading"


def _learned(r: UrdfArmRun) -> bool:
    return r.learning is not None


def _by_algorithm1(r: UrdfArmRun) -> bool:
    return r.learning is not None and r.cfg["learner"] == "algorithm1"


def _three_iterates(r: UrdfArmRun) -> str | None:
    return arm_trial.three_iterates(r.learning)


def _V_monotone(r: UrdfArmRun) -> Check:
    return arm_trial.lemma1_check(r.learning)


def _improves(r: UrdfArmRun) -> Check:
    lr = r.learning
    V0, Vf = lr.V[0], lr.V_final
    return Check(V0 - Vf, f"V(theta^0) = {V0:.5g} -> V = {Vf:.5g} at theta = {np.round(lr.theta, 4).tolist()} after "
                 f"{len(lr.V)} runs ({r.cfg['learner']})", {"V0": V0, "V_final": Vf})


CLAIMS = [
    Claim("ch3-urdf.theorem1-W", f"(3.36), (3.42); {_LAW}", "W = s'M s/2 + Psi~'Gamma Psi~/2 is non-increasing",
          "1e-9 W(0) per step", _W_monotone, kind="ricl", applies=_continuous),
    Claim("ch3-urdf.theorem1-identity", f"(3.42)-(3.43); {_LAW}", "W(t) - W(0) = -int_0^t s'K_q s", "1e-8 W(0)",
          _W_identity, kind="ricl", applies=_continuous),
    Claim("ch3-urdf.theorem1-L2", f"(3.44); {_LAW}", "lambda_min(K_q) int |s|^2 <= W(0) (s, and z = J s, in L2)",
          "exact (trapezoid)", _L2, kind="ricl", applies=_continuous),
    Claim("ch3-urdf.theorem1-bounded", f"(3.36); {_LAW}", "Psi_hat stays bounded: 1/2 Psi~'Gamma Psi~ <= W(0)",
          "exact", _bounded, kind="ricl", applies=_continuous),
    Claim("ch3-urdf.lemma1", "(3.14), (3.20), Lemma 1", "V(theta^j) is non-increasing over Algorithm 1's iterates "
          "on the URDF arm", "exact", _V_monotone, _three_iterates, kind="ricl", applies=_by_algorithm1),
    Claim("ch3-urdf.learning", "(3.9), 3.2", "the learner lowers the cost: V(theta) < V(theta^0), the field "
          "unknown to it", "strict", _improves, kind="ricl", applies=_learned, strict=True),
    Claim("cbf-arm-urdf.workspace", "ricl CBF filter (second order)", "the end effector never leaves the "
          "workspace box", "ZOH: a violation must shrink >= 25 % at dt/2", _workspace, kind="ricl",
          judges="filter.enabled"),
    Claim("cbf-arm-urdf.commands", "ricl CBF filter", "every returned torque satisfies the CBF rows and the box",
          "1e-6; relaxed or failed steps violate", filter_checks.commands_check, kind="ricl", judges="filter.enabled"),
    Claim("cbf-arm-urdf.solver", "ricl CBF filter", "OSQP solves the filter's QP at every active step",
          "no fallback", filter_checks.solver_check, filter_checks.solver_exercised, kind="ricl",
          judges="filter.enabled"),
    Claim("cbf-arm-urdf.inactive", "ricl CBF filter", "tau = tau_nom whenever tau_nom already satisfies the "
          "constraints", "1e-9", filter_checks.inactive_check, filter_checks.inactive_exercised, kind="ricl",
          judges="filter.enabled"),
    Claim("cbf-arm-urdf.torque-limits", "ricl CBF filter", "|tau_i| <= tau_max at every step", "exact", _torques,
          kind="ricl", judges="filter.enabled"),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("urdf_arm:FIGURES",)
