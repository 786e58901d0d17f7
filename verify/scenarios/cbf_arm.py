"""Safety filter on the manipulator: the chapter-3 closed loop (2-link arm of Table 3.1 under the
adaptive impedance controller (3.34)-(3.35), reference x_r(theta) of (3.45), force field (3.49))
with the joint torques passed through :class:`ricl.controllers.arm_cbf.ArmWorkspaceFilter`, which keeps
the end effector inside Cartesian half-planes (a workspace limit that the reference crosses).

State s = [q (2), q' (2), x_l (2), Psi_hat (5)]; the torque is computed and filtered once per
step and held over it (zero-order hold).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.controllers.arm_cbf import ArmWorkspaceFilter
from ricl.controllers.impedance import AdaptiveImpedanceController
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.native import NativeFunction
from ricl.ocp.simulate import Trace, rk4_step
from ricl.ocp.trajectory import quadratic_reference
from ricl.verify import config, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import arm_trial, filter_checks
from ricl.verify.schema import Field, flag, pick, vector

SCHEMA = {
    **{k: copy.deepcopy(arm_trial.TRIAL_SCHEMA[k]) for k in ("arm", "q0", "field", "task", "impedance",
                                                             "psi_hat0_scale", "dt", "seed")},
    "theta": [0.3, 0.25],
    "workspace": [{"normal": [1.0, 0.0], "offset": 0.1}],
    "filter": {"enabled": True, "alpha1": 10.0, "alpha2": 10.0, "tau_max": 50.0},
}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **pick(arm_trial.TRIAL_FIELDS, SCHEMA),
    "theta": Field("m", "the reference parameter theta of the quadratic Bezier reference (3.45)", vector(2)),
    "workspace": Field(None, "the Cartesian limits: tables {normal, offset [m]}, n' x <= offset"),
    "filter.enabled": Field(None, "run the second-order CBF filter on the joint torques", flag),
    "filter.alpha1": Field("1/s", "first class-K rate of the second-order barrier"),
    "filter.alpha2": Field("1/s", "second class-K rate of the second-order barrier"),
    "filter.tau_max": Field("N m", "joint torque limit |tau_i| <= tau_max"),
}


@dataclass
class ArmCbfRun:
    cfg: dict
    trace: Trace
    filt: ArmWorkspaceFilter | None
    wall_time_s: float
    min_h_half_dt: float | None = None   # min_t h of the same run at dt/2 (the workspace claim's tolerance)


def _setup(cfg):
    full = {**copy.deepcopy(arm_trial.TRIAL_SCHEMA), **{k: cfg[k] for k in cfg if k in arm_trial.TRIAL_SCHEMA},
            "environment": "field", "parametrisation": "quadratic"}
    return arm_trial.setup(full)


def _planes(cfg):
    ws = cfg["workspace"]
    if not isinstance(ws, list) or not ws:
        raise InputError("workspace", "must be a non-empty list of {normal, offset}")
    out = []
    for j, w in enumerate(ws):
        if not isinstance(w, dict) or set(w) != {"normal", "offset"}:
            raise InputError(f"workspace.{j}", "must be a table with exactly the keys normal and offset")
        normal = validate.direction(f"workspace.{j}.normal", w["normal"], 2)
        out.append((normal.tolist(), validate.number(f"workspace.{j}.offset", w["offset"])))
    return out


def _functions(st: arm_trial.TrialSetup, theta, x_home):
    """The controller's command (the factory's adaptive-impedance law at the state) and one RK4 step of the arm
    with the law's state, the filtered torque held."""
    arm, dt = st.arm, st.dt
    loop = Loop(held=ca.SX.sym("tau", 2))
    q, qd = loop.state("q", ["q1", "q2"]), loop.state("qd", ["qd1", "qd2"])
    x = arm.fk(q) - ca.DM(x_home)
    x_r = quadratic_reference(np.asarray(theta, float), st.x_start, st.x_end, ca.fmin(loop.t / st.duration, 1.0))
    f = st.environment.force(x, ca.DM(st.environment.parameters()))
    law = AdaptiveImpedanceController.of(arm, st.gains, st.psi_hat0, x_home).law
    tau_nom, _ = loop.law("impedance", law, q=q, qd=qd, f=f, x_r=x_r)
    loop.rate("q", qd)
    loop.rate("qd", arm.forward_dynamics(q, qd, loop.held, f, ca.DM(arm.psi)))
    ctrl = NativeFunction(ca.Function("cbf_arm_ctrl", [ca.vertcat(loop.t, loop.vector())],
                                      [ca.densify(ca.vertcat(tau_nom, f, x, x_r))]))
    ode = loop.function("arm_held", sdot=loop.sdot())
    s, tau = loop.vector(), loop.held
    step = NativeFunction(ca.Function("cbf_arm_rk4", [ca.vertcat(s, loop.t, tau)],
                                      [rk4_step(ode, dt)(s, loop.t, tau, 0)]))
    return ctrl, step


def run(cfg: dict, *, half_dt: bool = True) -> ArmCbfRun:
    """The filtered closed loop; with ``half_dt`` also its min h at dt/2 (for the ZOH claim)."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    st = _setup(cfg)
    fc = cfg["filter"]
    theta = np.asarray(cfg["theta"], float)
    x_home = np.asarray(st.arm.fk(st.q0)).ravel()
    with config.within("filter", fc):
        filt = ArmWorkspaceFilter(st.arm, _planes(cfg), x_home=x_home, alpha1=fc["alpha1"], alpha2=fc["alpha2"],
                                  tau_max=fc["tau_max"])
    ctrl, step = _functions(st, theta, x_home)
    n = int(round(st.duration / st.dt))
    T = st.dt * np.arange(n + 1)
    S = np.empty((n + 1, 11))
    S[0] = np.concatenate([st.q0, np.zeros(4), st.psi_hat0])
    U, Z, P, out = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2)), np.empty((n + 1, 8))
    results = []
    for k in range(n + 1):
        out[k] = ctrl(np.concatenate(((T[k],), S[k])))
        if k == n:
            break
        Z[k], P[k] = out[k, 0:2], out[k, 2:4]
        if fc["enabled"]:
            r = filt.filter(S[k, 0:2], S[k, 2:4], Z[k], P[k])
            results.append(r)
            U[k] = r.u
        else:
            U[k] = Z[k]
        S[k + 1] = step(np.concatenate((S[k], (T[k],), U[k])))
        if not np.isfinite(S[k + 1]).all():   # diverged: require_finite says when
            S[k + 2:], U[k + 1:] = np.nan, np.nan
            break
    tr = Trace(T, S, U, ["q1", "q2", "qd1", "qd2", "xl1", "xl2", *[f"psi_hat{i}" for i in range(5)]]).require_finite(
        st.dt)
    tr.signals.update({"tau_nom": Z, "u_nom": Z, "tau": np.vstack([U, U[-1:]]), "f": out[:, 2:4], "x": out[:, 4:6],
                       "x_r": out[:, 6:8], "filter_p": P,
                       "h_workspace": np.array(filt.position_barrier.map(n + 1)(S[:, 0:2].T)).T})
    half = None
    if fc["enabled"]:
        filter_checks.record_filter(tr, results, filt.qp.constraints(S[-1, 0:4], T[-1], P[-1])[0])
        if half_dt:
            half = float(run({**cfg, "dt": st.dt / 2}, half_dt=False).trace.signals["h_workspace"].min())
    return ArmCbfRun(cfg, tr, filt if fc["enabled"] else None, time.perf_counter() - t0, half)


def summary(r: ArmCbfRun) -> dict:
    s = r.trace.signals
    e = np.linalg.norm(s["x"] - s["x_r"], axis=1)
    out = {"min_workspace_margin": float(s["h_workspace"].min()),
           "max_reference_beyond_limit": float(max(-_reference_margin(r).min(), 0.0)),
           "max_abs_tau": float(np.abs(s["tau"]).max()), "rms_reference_error": float(np.sqrt(np.mean(e**2))),
           "max_abs_force": float(np.linalg.norm(s["f"], axis=1).max())}
    if r.filt is not None:
        out.update(filter_checks.filter_summary(r.trace))
    out.update({"dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s})
    return out


def _reference_margin(r: ArmCbfRun) -> np.ndarray:
    x_r = r.trace.signals["x_r"]
    return np.column_stack([d - x_r @ n for n, d in r.filt.planes] if r.filt is not None else
                           [float(w["offset"]) - x_r @ validate.direction("workspace.normal", w["normal"], 2)
                            for w in r.cfg["workspace"]])


def trace(r: ArmCbfRun) -> Trace:
    return r.trace


def _workspace(r: ArmCbfRun) -> Check:
    return filter_checks.workspace_check(r, _reference_margin(r))


def _torques(r: ArmCbfRun) -> Check:
    # the limit the user set
    return filter_checks.torque_limits_check(r.trace.signals["tau"], float(r.cfg["filter"]["tau_max"]))


def gain_documents(cfg: dict) -> list[dict]:
    """The adaptive impedance controller's document and, when enabled, the filter's."""
    docs = [arm_trial.impedance_gain_document(cfg)]
    f = cfg["filter"]
    if f["enabled"]:
        docs.append({"controller": "cbf-arm", "gains": {k: f[k] for k in ("alpha1", "alpha2", "tau_max") if k in f}})
    return docs


#: what ``ricl report --sweep`` varies by default
SWEEP_VARY = {"theta.0": "uniform(0.2, 0.4)", "workspace.0.offset": "uniform(0.05, 0.12)"}


CLAIMS = [
    Claim("cbf-arm.workspace", "ricl CBF filter (second order)", "the end effector never crosses a workspace limit",
          "ZOH: a violation must shrink >= 25 % at dt/2", _workspace, kind="ricl", judges="filter.enabled"),
    Claim("cbf-arm.commands", "ricl CBF filter", "every returned torque satisfies the CBF rows and the box",
          "1e-6; relaxed or failed steps violate", filter_checks.commands_check, kind="ricl", judges="filter.enabled"),
    Claim("cbf-arm.solver", "ricl CBF filter", "OSQP solves the filter's QP at every active step", "no fallback",
          filter_checks.solver_check, filter_checks.solver_exercised, kind="ricl", judges="filter.enabled"),
    Claim("cbf-arm.inactive", "ricl CBF filter", "tau = tau_nom whenever tau_nom already satisfies the constraints",
          "1e-9", filter_checks.inactive_check, filter_checks.inactive_exercised, kind="ricl", judges="filter.enabled"),
    Claim("cbf-arm.torque-limits", "ricl CBF filter", "|tau_i| <= tau_max at every step", "exact", _torques,
          kind="ricl", judges="filter.enabled"),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("cbf:ARM_FIGURES",)
