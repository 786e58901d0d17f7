"""Chapter 5, section 5.5: the barrier-Lyapunov kinematic controller (5.17) and the adaptive
neural dynamic controller (5.29)-(5.52) on the robot of 5.5, with the keep-out zone around
xi_p = [1.8, 0.9] (R = 0.4 m) and actual-velocity limits k_a = [0.15 m/s, 0.25 rad/s].

State s = [p (3), z (2), eta (3), W_M (4 n), W_P (2 n), z_f (2)]; traces keep every ``every``-th
sample.  z_f is the command-filtered z_c (``command_filter`` = omega_f > 0, docs/deviations.md):
z_f' = omega_f (z_c - z_f), and the dynamic controller tracks z_f with the exactly known z_f'
instead of z_c and a differentiated z_c'; with ``command_filter = 0`` it tracks z_c itself.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import neural_dynamic
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.simulate import Simulator, Trace, evaluate_signals
from ricl.ocp.unicycle import H_matrix, RobotParameters, Unicycle
from ricl.verify import config, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import mobile
from ricl.verify.parts.neural_region import (  # noqa: F401 (the scenario protocol reads FIELDS, SCHEMA here)
    EXACT_INVERSE,
    FIELDS,
    SCHEMA,
    certify_check,
    fitted_weights,
    region_check,
    rho2_varsigma2,
    theorem5_setup,
    theorem5_terms,
)


@dataclass
class Ch5DynRun:
    cfg: dict
    humans: list
    trace: Trace
    wall_time_s: float
    controller: str | None = None   # the user's dynamic controller that drove the run (None: the scenario's own law)


def controllers_of(cfg, humans):
    """The factory's controllers of a ch5-sim configuration: the barrier-Lyapunov kinematic law (5.9)-(5.17) with
    limits beta k_a and the neural dynamic law (5.29)-(5.52), its weights drawn from the run's seed."""
    g, nn = cfg["gains"], cfg["neural"]
    k_a, beta = np.asarray(cfg["k_a"], float), float(cfg["beta"])
    with config.within("gains", g):
        kin = controllers.make("blf-kinematic", humans=humans, L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                               v_max=beta * k_a[0], omega_max=beta * k_a[1])
    with config.within("neural", nn):
        dyn = controllers.make("neural-dynamic", k_a=k_a, seed=cfg["seed"], **{k: nn[k] for k in (
            "L_ez", "c", "Gamma", "Lambda", "gamma", "beta", "s_M", "s_P", "mu", "nodes", "low", "high",
            "init_scale", "floor")})
    return kin, dyn


def _functions(cfg, humans):
    """The loop: blocks p, z, eta, the weights W and the command filter's z_f, driven by :func:`controllers_of`'s
    laws; (ode, signals, monitor, nodes, loop)."""
    k_a, beta = np.asarray(cfg["k_a"], float), float(cfg["beta"])
    kin, dyn = controllers_of(cfg, humans)
    n = dyn.gains.layer_M.n
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    loop = Loop()
    t = loop.t
    p, z = loop.state("p", ["x", "y", "theta"]), loop.state("z", ["v", "omega"])
    p_r, z_r = mobile.configured_reference(cfg, t)
    xi = p[0:2]
    gs = [h.g(xi, t) for h in humans]
    z_c, kinematic_out = loop.law("eta", kin.law, mobile.ETA_STATES, pose=p, p_r=p_r, z_r=z_r)
    loop.rate("p", ca.mtimes(H_matrix(p[2]), z))
    W = loop.state("W", [f"W_{m}{i}_{j}" for m, rows in (("M", 4), ("P", 2)) for i in range(rows) for j in range(n)])
    z_f = loop.state("z_f", ["v_f", "omega_f"])
    omega_f = float(cfg["command_filter"])
    if omega_f > 0:   # the first-order command filter: z_f' = omega_f (z_c - z_f) is the command and its rate
        z_cmd, zcmd_dot = z_f, omega_f * (z_c - z_f)
        loop.rate("z_f", zcmd_dot)
    else:             # z_c itself, differentiated along the loop
        z_cmd, zcmd_dot = z_c, loop.derivative(z_c)
        loop.rate("z_f", 0 * z_f)
    tau, neural_out = loop.law("W", dyn.law, pose=p, z=z, z_c=z_cmd, zc_dot=zcmd_dot)
    loop.rate("z", robot.acceleration(p, z, tau))
    V2 = neural_out["V2"]
    loop.signal(e=kinematic_out["e"], z_c=z_c, z_cmd=z_cmd, z=z, p_r=p_r, tau=tau, V2=V2, g=ca.vertcat(*gs),
                margin_robot=ca.vertcat(*[h.margin(xi, t) for h in humans]),
                margin_reference=ca.vertcat(*[h.margin(p_r[0:2], t) for h in humans]),
                norm_W_M=ca.norm_fro(ca.reshape(W[:4 * n], n, 4).T),
                norm_W_P=ca.norm_fro(ca.reshape(W[4 * n:], n, 2).T),
                residual_5_17=kinematic_out["residual_5_17"])
    ode, sig = loop.functions("ch5d")
    # checked at every step: |z_i| / k_a,i, |z_c,i| / (beta k_a,i), g_k, V2
    mon = loop.function("ch5d_monitor", m=ca.vertcat(ca.fabs(z) / ca.DM(k_a), ca.fabs(z_c) / ca.DM(beta * k_a), *gs,
                                                     V2))
    return ode, sig, mon, n, loop


def run(cfg: dict, controller=None) -> Ch5DynRun:
    """The closed loop of ``cfg``; ``controller``: a user's dynamic controller (``step(t, pose, z, z_c, zc_dot, dt)
    -> tau``) in place of the neural law (:func:`_run_user`)."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    humans = mobile.humans_of(cfg)
    if controller is not None:
        return _run_user(cfg, humans, controller)
    ode, sig, mon, n, loop = _functions(cfg, humans)
    dt, every = float(cfg.dt), int(cfg.every)
    steps = validate.steps("horizon", cfg.horizon, dt, every)
    pose = np.asarray(cfg.initial_pose, float)
    mobile.check_preconditions(cfg, humans, pose, steps * dt, dt)
    sim = Simulator(ode, dt, loop.state_names, jit=True, chunk=every, monitor=mon)
    x0 = loop.initial(p=pose, z=np.zeros(2), eta=np.zeros(3), z_f=np.zeros(2))   # W(0): the controller's
    tr = sim.run(x0, steps, every=every, monitor=mon)
    tr.require_finite(dt)
    tr.signals.update(evaluate_signals(sig, tr))
    for key in ("g", "margin_robot", "margin_reference"):
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    return Ch5DynRun(cfg, humans, tr, time.perf_counter() - t0)


def _run_user(cfg, humans, controller) -> Ch5DynRun:
    """A user's dynamic controller on the robot of 5.5 (ricl's model (4.9)), fed by the scenario's
    barrier-Lyapunov kinematic law (the factory's), z_c' its backward difference, through
    :mod:`ricl.verify.parts.torque_loop`.  The trace in the scenario's layout, the weights' blocks zero (the
    neural law's, which does not run) and the per-step monitor from every step; the neural law's claims
    precondition-failed."""
    from ricl.ocp.plant import unicycle_dynamics
    from ricl.verify.parts.torque_loop import drive

    if not callable(getattr(controller, "step", None)):
        raise InputError("controller", f"needs step(t, pose, z, z_c, zc_dot, dt) -> tau; got a "
                                       f"{type(controller).__name__} without step")
    who = f"the user's controller {getattr(controller, 'name', None) or type(controller).__name__}"
    t0 = time.perf_counter()
    _, sig, mon, n, loop = _functions(cfg, humans)
    dt, every = float(cfg.dt), int(cfg.every)
    steps = validate.steps("horizon", cfg.horizon, dt, every)
    pose = np.asarray(cfg.initial_pose, float)
    t = ca.SX.sym("t")
    targets = np.asarray(ca.Function("targets", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))]).map(
        steps + 1)(dt * np.arange(steps + 1)[None, :]), float).T
    kin = controllers_of(cfg, humans)[0]
    run_ = drive(unicycle_dynamics(RobotParameters(**cfg["robot"]), pose, dt), kin, controller, None, targets,
                 humans, dt)[0].require_finite(dt)
    X = np.zeros((run_.t.size, len(loop.state_names)))
    X[:, :8] = run_.x[:, :8]                                       # p, z, eta; the weights and z_f stay 0
    full = Trace(run_.t, X, run_.u, loop.state_names)
    m = np.asarray(mon.map(steps)(full.t[None, 1:], X[1:].T, 0, 0), float).T   # the monitor after each step
    tr = Trace(full.t[::every], X[::every], run_.u[::every][:steps // every], loop.state_names)
    tr.signals.update(evaluate_signals(sig, Trace(tr.t, tr.x, np.zeros((tr.t.size - 1, 1)), tr.state_names)))
    tr.signals["z_c"] = run_.signals["z_c"][::every]
    chunks = m.reshape(steps // every, every, -1)
    tr.signals["monitor_max"], tr.signals["monitor_min"] = chunks.max(axis=1), chunks.min(axis=1)
    for key in ("g", "margin_robot", "margin_reference"):
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    return Ch5DynRun(cfg, humans, tr, time.perf_counter() - t0, who)


def summary(r: Ch5DynRun) -> dict:
    tr = r.trace
    hi, lo = tr.signals["monitor_max"], tr.signals["monitor_min"]
    nh = len(r.humans)
    err = np.linalg.norm(tr.signals["p_r"][:, :2] - tr.x[:, :2], axis=1)
    k_a, beta = np.asarray(r.cfg["k_a"]), r.cfg["beta"]
    def least(a):   # null without zones, as for the kinematic scenarios
        return float(a.min()) if a.size else None

    return {"min_zone_margin_robot": least(tr.signals["margin_robot"]),
            "min_zone_margin_reference": least(tr.signals["margin_reference"]),
            "max_abs_v_c": float(hi[:, 2].max() * beta * k_a[0]),
            "max_abs_omega_c": float(hi[:, 3].max() * beta * k_a[1]),
            "max_abs_v": float(hi[:, 0].max() * k_a[0]), "max_abs_omega": float(hi[:, 1].max() * k_a[1]),
            "final_tracking_error": float(err[-1]), "rms_tracking_error": float(np.sqrt(np.mean(err**2))),
            "min_barrier_g": least(lo[:, 4:4 + nh]), "max_velocity_ratio": float(hi[:, 0:2].max()),
            "max_V2": float(hi[:, -1].max()), "max_norm_W_M": float(tr.signals["norm_W_M"].max()),
            "max_norm_W_P": float(tr.signals["norm_W_P"].max()),
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s}


def trace(r: Ch5DynRun) -> Trace:
    return r.trace


def _barrier(r: Ch5DynRun) -> Check:
    g = r.trace.signals["monitor_min"][:, 4:4 + len(r.humans)]
    k = np.unravel_index(int(np.argmin(g)), g.shape)
    return Check(float(g[k]), f"min over every step of g(xi) = {g[k]:.4g} (human {k[1]}, by t = "
                 f"{r.trace.t[k[0] + 1]:.1f} s)", {"min_g": float(g[k])})


def _velocity(r: Ch5DynRun) -> Check:
    hi = r.trace.signals["monitor_max"][:, 0:2]
    worst = float(hi.max())
    i = int(np.argmax(hi.max(axis=0)))
    return Check(1.0 - worst, f"max over every step of |z_i| / k_a,i = {worst:.4f} ({('v', 'omega')[i]}; "
                 f"k_a = {r.cfg['k_a']})", {"max_velocity_ratio": worst})


def _command(r: Ch5DynRun) -> Check:
    worst = float(r.trace.signals["monitor_max"][:, 2:4].max())
    return Check(1.0 - worst, f"max over every step of |z_c,i| / (beta k_a,i) = {worst:.4f} (beta = {r.cfg['beta']})",
                 {"ratio": worst})


def gain_documents(cfg: dict) -> list[dict]:
    """The kinematic law's document with the commanded limits beta k_a (5.27), and the neural law's."""
    k = [cfg["beta"] * v for v in cfg["k_a"]]
    nn = cfg["neural"]
    keys = ("L_ez", "c", "Gamma", "Lambda", "gamma", "beta", "s_M", "s_P", "mu", "floor", "nodes", "low", "high")
    return [mobile.kinematic_gain_document({**cfg, "controller": "blf"}, k[0], k[1], blf=True),
            {"controller": "neural-dynamic", "gains": {"k_a": cfg["k_a"], **{x: nn[x] for x in keys if x in nn}},
             "state": {"z0": [0.0, 0.0]}}]


CLAIMS = [
    Claim("ch5.theorem4-barrier-dynamic", "(5.9), Theorem 4", "the robot stays out of the zone with the real "
          "inner loop", "exact (every step)", _barrier, applies=lambda r: bool(r.humans), strict=True),
    Claim("ch5.theorem5-velocity", "(5.28), Theorem 5", "|z_i| < k_a,i at every step", "exact (every step)", _velocity,
          strict=True, kind=lambda r: "ricl" if r.controller else "thesis"),
    Claim("ch5.command-limits", "(5.6), (5.8)", "|z_c,i| <= beta k_a,i at every step", "exact (every step)", _command),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch5:DYNAMIC_FIGURES",)


def optimal_weights(r: Ch5DynRun):
    """W* of (5.38) fitted on the visited states (:func:`fitted_weights` on the trace's samples)."""
    return fitted_weights(r.cfg, r.trace.x[:, 0:3], r.trace.x[:, 3:5])


def _V3_bound(r: Ch5DynRun) -> Check:
    """(5.63), the integral of (5.57) V3' <= -rho2 V3 + varsigma2: V3(t) <= (V3(0) - varsigma2/rho2) e^{-rho2 t}
    + varsigma2/rho2 on every kept sample, V3 of
    (5.51) with W* fitted on the visited states.  It bounds e_z, W~_M and W~_P (Theorem 5 (i)) and gives
    the bounds D_i of (5.61) in the root form its proof derives, (5.65); V3 is infinite where e_z has
    left the barrier."""
    nn, tr = r.cfg["neural"], r.trace
    n = int(nn["nodes"])
    WM, WP, errM, errP = optimal_weights(r)
    rho2, sig2 = rho2_varsigma2(nn, WM, WP)
    W = tr.x[:, 8:8 + 6 * n]
    dM = W[:, :4 * n].reshape(-1, 4, n) - WM
    dP = W[:, 4 * n:].reshape(-1, 2, n) - WP
    V2 = np.asarray(tr.signals["V2"], float).ravel()
    V3 = neural_dynamic.lyapunov(V2, np.sum(dM**2, axis=(1, 2)), np.sum(dP**2, axis=(1, 2)), nn["Gamma"], nn["Lambda"])
    V3 = np.where(np.isfinite(V3), V3, np.inf)
    bound = (V3[0] - sig2 / rho2) * np.exp(-rho2 * tr.t) + sig2 / rho2                       # (5.63)
    gap = (bound - V3)[1:]          # equality at t = 0 by construction
    k = int(np.argmin(gap)) + 1
    gap = np.concatenate([[np.inf], gap])
    frac = float(np.sqrt(-np.expm1(-2 * (V3[0] + sig2 / rho2))))                              # (5.65)
    worst = max(V3[0], sig2 / rho2)
    return Check(float(gap[k]), f"V3 of (5.51) against (5.63): worst margin {gap[k]:.4g} at t = {tr.t[k]:.2f} s "
                 f"(V3 = {V3[k]:.6g}, bound {bound[k]:.6g}); V3(0) = {V3[0]:.4g}, rho2 = {rho2:.3g}, varsigma2 = "
                 f"{sig2:.3g} (W* fitted on the visited states: worst fit errors {errM:.2g} for M_1^-1, {errP:.2g} "
                 f"for P); so |W~_M| <= {np.sqrt(2 * nn['Gamma'] * worst):.3g}, |W~_P| <= "
                 f"{np.sqrt(2 * nn['Lambda'] * worst):.3g} and the bounds D_i of (5.61) are {frac:.6f} of k_1, k_2",
                 {"V3_0": float(V3[0]), "rho2": rho2, "varsigma2": float(sig2), "fraction": frac,
                  "max_W_M": float(tr.signals["norm_W_M"].max()), "max_W_P": float(tr.signals["norm_W_P"].max())})


CLAIMS.append(Claim("ch5.theorem5-region", "(5.51)-(5.57), Theorem 5", "V3' <= -rho2 V3 + varsigma2 at every state "
                    "of the region (not only along the run)", "1e-9 of rho2 V3 + varsigma2 (sampled region + local "
                    "search)", lambda r: region_check(r.cfg), law=True,
                    certify=lambda r, options, worst: [certify_check(r.cfg, options, worst)]))
def _exact_inverse(cfg) -> dict:
    plain = schema.plain(cfg)
    return {**plain, "neural": {**plain["neural"], **EXACT_INVERSE}}


CLAIMS.append(Claim("ch5.theorem5-region-exact", "(5.40), (5.51)-(5.57), Theorem 5", "with (5.40) solved exactly "
                    "(ricl's guard on the inverse removed), V3' <= -rho2 V3 + varsigma2 at every state of the region",
                    "1e-9 of rho2 V3 + varsigma2 (sampled region + local search)",
                    lambda r: region_check(_exact_inverse(r.cfg)), law=True,
                    certify=lambda r, options, worst: [certify_check(_exact_inverse(r.cfg), options, worst)]))
CLAIMS.append(Claim("ch5.theorem5-V3", "(5.51)-(5.65), Theorem 5 (i)-(ii)", "V3 stays below the bound (5.63), so "
                    "e_z and the weight errors stay bounded and e_z within D_i of (5.61)", "exact (kept samples)",
                    _V3_bound, law=True))
