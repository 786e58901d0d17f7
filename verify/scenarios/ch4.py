"""Chapter 4, tracking part (4.4, first experiment): the unicycle of 5.5 under the saturated
kinematic controller (4.24)-(4.30) and the adaptive robust dynamic controller (4.35)-(4.40),
following x_r = c t, y_r = sin(x_r) (4.46).  ``controller = "kanayama"`` replaces the kinematic
law by [77]; ``inner = "perfect"`` assumes z = z_c (no dynamics).

State s = [p (3), z (2), eta (3), psi_hat (4)] (z and psi_hat unused with a perfect inner loop).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.controllers import kinematic, robust_dynamic
from ricl.ocp import validate
from ricl.ocp.simulate import Simulator, Trace
from ricl.ocp.unicycle import H_matrix, RobotParameters, Unicycle, kanayama_error
from ricl.verify import config, region, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import compiled, mobile
from ricl.verify.properties import unicycle as unicycle_properties
from ricl.verify.schema import RUN, Field, choice

SCHEMA = {
    "dt": 1e-3, "horizon": 60.0, "seed": 0, "initial_pose": [-0.5, 0.5, float(np.pi / 3)], "eta0": [0.0, 0.0, 0.0],
    "v_max": 0.35, "omega_max": 0.3,
    "reference": {"speed": 0.1, "phase": 0.0},
    "controller": "saturated", "inner": "dynamic", "saturation": "unit-slope", "nominal": "least-squares",
    "gains": {"L1": 10.0, "L2": 20.0, "L3": 20.0, "chi": 0.02, "K": 15.0, "b": 0.01, "a0": 1.0, "decay": 0.01},
    "kanayama": {"k_x": 10.0, "k_y": 64.0, "k_theta": 16.0},
    "robot": {"m0": 2.0, "I0": 0.5, "l": 0.09, "r": 0.02, "friction_v": 0.0, "friction_omega": 0.0},
    "region": {**region.THEOREM2, **region.THEOREM3},
}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **RUN, **{k: f for k, f in mobile.FIELDS.items() if k != "humans"},
    "controller": Field(None, "the kinematic law: 'saturated' ((4.24)-(4.30)) or 'kanayama' ([77], no limits)",
                        choice("saturated", "kanayama")),
    "inner": Field(None, "'dynamic' (the robust adaptive law (4.39)-(4.40) on the model (4.9)) or 'perfect' (z = z_c)",
                   choice("dynamic", "perfect")),
    "saturation": Field(None, "'unit-slope' (ricl's reading of (4.26)) or 'as-printed'",
                        choice("unit-slope", "as-printed")),
    "nominal": Field(None, "z_0: 'least-squares' (4.30) or 'kanayama' (ricl's alternative inside the saturation)",
                     choice("least-squares", "kanayama", what=" ((4.30) or Kanayama's law inside the saturation)")),
    "gains.K": Field(None, "K of the robust law (4.39), torque per velocity error: N s on v, N m s on omega (a scalar "
                           "is that multiple of I)"),
    "gains.b": Field("1", "b_j of the adaptation law (4.40), one per regressor norm"),
    "gains.a0": Field("1", "a_j(0) = sigma_j(0) of (4.39)-(4.40)"),
    "gains.decay": Field("1/s", "rate of a_j(t) = sigma_j(t) = a0 e^(-decay t)"),
    **region.THEOREM2_FIELDS,
    **{f"region.{k}": Field(u, f"{d}", c) for k, (u, d, c) in region.THEOREM3_ITEMS.items()},
}


@dataclass
class Ch4Run:
    cfg: dict
    trace: Trace
    rho: dict
    properties: dict
    wall_time_s: float


def robot_terms(cfg, t, s_robot, p_r, z_r, ref_state=None, ref_state_dot=None, adaptation: str = "printed"):
    """Kinematic + dynamic control of the robot tracking the reference pose p_r, z_r.

    ``s_robot`` = [p (3), z (2), eta (3), psi_hat (4)]; ``ref_state``/``ref_state_dot``: states
    the reference depends on (e.g. the social force model's) and their derivatives, so that z_c'
    is the full time derivative; ``adaptation``: the form of (4.40) (:data:`robust_dynamic.ADAPTATION`).
    Returns (rhs of s_robot, named outputs, kinematic gains).
    """
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    gk = cfg["gains"]
    with config.within("gains", gk):
        kg = kinematic.SaturatedGains.from_table(gk, cfg["v_max"], cfg["omega_max"])
        dg = robust_dynamic.RobustGains.make(gk["K"], gk["b"], gk["a0"], gk["decay"])
    p, z, eta, psi_hat = s_robot[0:3], s_robot[3:5], s_robot[5:8], s_robot[8:12]
    e = kanayama_error(p_r, p)
    kn = cfg["kanayama"]
    if cfg["controller"] == "saturated":
        nominal = None if cfg["nominal"] == "least-squares" else kinematic.kanayama(
            e, z_r, (kn["k_x"], kn["k_y"], kn["k_theta"]))
        z_c, eta_dot, z0, resid = kinematic.saturated(kg, e, eta, z_r, cfg["saturation"] == "unit-slope", nominal)
    else:
        z_c = kinematic.kanayama(e, z_r, (kn["k_x"], kn["k_y"], kn["k_theta"]))
        eta_dot, z0, resid = ca.SX.zeros(3), z_c, ca.SX.zeros(3)
    H = H_matrix(p[2])
    if cfg["inner"] == "perfect":
        z_act = z_c
        z_dot, psi_dot, tau = ca.SX.zeros(2), ca.SX.zeros(4), ca.SX.zeros(2)
    else:
        z_act = z
        p_dot = ca.mtimes(H, z)
        wrt, along = [t, p, eta], [ca.SX(1), p_dot, eta_dot]
        if ref_state is not None:
            wrt.append(ref_state)
            along.append(ref_state_dot)
        zc_dot = ca.jtimes(z_c, ca.vertcat(*wrt), ca.vertcat(*along))
        H_dot = ca.reshape(ca.jtimes(ca.vec(H), p, p_dot), 3, 2)
        phi = robust_dynamic.regressor_norms(H, H_dot, p_dot, z_c, zc_dot)
        tau, psi_dot = robust_dynamic.law(dg, t, z - z_c, phi, psi_hat, adaptation)
        z_dot = robot.acceleration(p, z, tau)
    rhs = ca.vertcat(ca.mtimes(H, z_act), z_dot, eta_dot, psi_dot)
    out = {"e": e, "z_c": z_c, "z": z_act, "z_0": z0, "eta": eta, "V1": kinematic.lyapunov(e, eta),
           "residual_4_30": ca.norm_2(resid), "p_r": p_r, "e_z": z_act - z_c, "tau": tau}
    return rhs, out, kg


#: the names of Theorem 3's region variables, in the order of :func:`theorem3_terms`'s z
THEOREM3_STATE = ["t", "theta", "e_x", "e_y", "e_theta", "eta_1", "eta_2", "eta_3", "v", "omega",
                  *[f"psi_hat_{j}" for j in range(1, 5)], "v_r", "omega_r", "a_v", "a_omega"]


def theorem3_terms(cfg, psi, adaptation: str = "printed"):
    """The decay of (4.42) at z = [t, theta, e (3), eta (3), z = [v, omega], psi_hat (4), z_r (2), z_r' (2)]:
    V2 of (4.35) differentiated along this loop's own vector field (:func:`robot_terms`, the dynamic inner
    loop (4.9) under (4.39)-(4.40), the reference moving with z_r and accelerating with z_r'), with the
    true bounds ``psi`` of Property 4.  Returns (V2' + e_z'K e_z - eps(t), z, e_z'K e_z + eps(t)): (4.42)
    says the first is <= 0, eps = sum sigma_j psi_j + 1/4 sum (a_j / b_j) psi_j^2.  ``adaptation``: (4.40) as
    printed or in the form the proof's (4.41) needs (:data:`robust_dynamic.ADAPTATION`)."""
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    gk = cfg["gains"]
    dg = robust_dynamic.RobustGains.make(gk["K"], gk["b"], gk["a0"], gk["decay"])
    t, s, P_r, Z_r, A_r = (ca.SX.sym(n, k) for n, k in (("t", 1), ("s", 12), ("P_r", 3), ("Z_r", 2), ("A_r", 2)))
    ref_dot = ca.vertcat(ca.mtimes(H_matrix(P_r[2]), Z_r), A_r)
    rhs, out, _ = robot_terms({**cfg, "inner": "dynamic"}, t, s, P_r, Z_r, ca.vertcat(P_r, Z_r), ref_dot, adaptation)
    e_z, psi = out["e_z"], ca.DM(psi)
    M1 = robot.reduced(s[0:3], s[3:5])[0]
    V2 = robust_dynamic.lyapunov(M1, e_z, s[8:12] - psi, dg.b)
    V2_dot = ca.jtimes(V2, ca.vertcat(t, s, P_r, Z_r), ca.vertcat(1, rhs, ref_dot))
    a = dg.a0 * ca.exp(-dg.decay * t)                                 # a_j = sigma_j (4.4)
    eps = a * ca.sum1(psi) + 0.25 * a * ca.sum1(psi**2 / ca.DM(dg.b))
    zKz = ca.mtimes([e_z.T, ca.DM(dg.K), e_z])
    z = ca.SX.sym("z", 18)
    th, e = z[1], z[2:5]
    R = ca.vertcat(ca.horzcat(ca.cos(th), -ca.sin(th)), ca.horzcat(ca.sin(th), ca.cos(th)))
    old = [t, s, P_r, Z_r, A_r]      # the robot at the origin with heading theta, the reference where e puts it
    new = [z[0], ca.vertcat(0, 0, th, z[8:10], z[5:8], z[10:14]), ca.vertcat(ca.mtimes(R, e[0:2]), th + e[2]),
           z[14:16], z[16:18]]
    g, scale = ca.substitute([V2_dot + zKz - eps, zKz + eps], old, new)
    return g, z, scale


def _functions(cfg):
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 12)
    w, par = ca.SX.sym("w", 1), ca.SX.sym("par", 1)
    p_r, z_r = mobile.configured_reference(cfg, t)
    rhs, out, kg = robot_terms(cfg, t, s, p_r, z_r)
    names = ["t", "s", "w", "p"]
    sig = ca.Function("ch4_signals", [t, s, w, par], list(out.values()), names, list(out))
    return ca.Function("ch4_loop", [t, s, w, par], [rhs], names, ["sdot"]), sig, kg


def _compiled(cfg: dict, dt: float):
    """The loop's Simulator (signals inside its chain), its kinematic gains and the robot's properties
    (:mod:`ricl.verify.properties.unicycle`), built once per structure in a process."""
    import json

    key = json.dumps({k: v for k, v in cfg.items() if k not in ("horizon", "seed", "initial_pose", "eta0")},
                     sort_keys=True)

    def build():
        ode, sig, kg = _functions(cfg)
        sim = Simulator(ode, dt, ["x", "y", "theta", "v", "omega", *mobile.ETA_STATES,
                                  "psi1", "psi2", "psi3", "psi4"], jit=True, signals=sig)
        return sim, kg, unicycle_properties.evaluate(Unicycle(RobotParameters(**cfg["robot"])))
    return compiled.loop("ch4", key, build)


def run(cfg: dict) -> Ch4Run:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    dt = float(cfg.dt)
    sim, kg, props = _compiled(cfg, dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose = np.asarray(cfg.initial_pose, float)
    tr = sim.run(np.concatenate([pose, np.zeros(2), np.asarray(cfg.eta0, float), np.zeros(4)]), n).require_finite(dt)
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)
    return Ch4Run(cfg, tr, rho, props, time.perf_counter() - t0)


def summary(r: Ch4Run) -> dict:
    tr = r.trace
    pos_err = np.linalg.norm(tr.signals["p_r"][:, :2] - tr.x[:, :2], axis=1)
    z, zc = tr.signals["z"], tr.signals["z_c"]
    k = np.array([r.cfg["v_max"], r.cfg["omega_max"]])
    return {"min_zone_margin_robot": None, "min_zone_margin_reference": None,
            "max_abs_v_c": float(np.abs(zc[:, 0]).max()), "max_abs_omega_c": float(np.abs(zc[:, 1]).max()),
            "max_abs_v": float(np.abs(z[:, 0]).max()), "max_abs_omega": float(np.abs(z[:, 1]).max()),
            "final_tracking_error": float(pos_err[-1]), "rms_tracking_error": float(np.sqrt(np.mean(pos_err**2))),
            "min_barrier_g": None, "max_velocity_ratio": float(np.max(np.abs(z) / k)),
            "rho": r.rho["rho"], "sigma_best": r.rho["sigma_best"],
            "max_residual_4_30": float(tr.signals["residual_4_30"].max()),
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s}


def trace(r: Ch4Run) -> Trace:
    return r.trace


def _V1_without_eta(e, p, t, humans):
    """V1 of (4.28) with eta = 0 (the auxiliary system stays 0 from the thesis's eta(0) = 0)."""
    return kinematic.lyapunov(e, ca.MX.zeros(3))


def _is_saturated(r: Ch4Run) -> bool:
    """Theorem 2's bound is derived for (4.26)-(4.30) with the least-squares z_0 of (4.30)."""
    return r.cfg["controller"] == "saturated" and r.cfg["nominal"] == "least-squares"


def _theorem2_kind(r: Ch4Run) -> str:
    """Convergence under the thesis's law is its statement; under Kanayama's nominal it is ricl's target."""
    return "thesis" if r.cfg["nominal"] == "least-squares" else "ricl"


def _region(r: Ch4Run) -> Check:
    """(4.33) over Theorem 2's region (:func:`ricl.verify.region.theorem2`): the error box of ``region``,
    |eta_i| <= region.eta and every reference velocity of the sine path (4.46), v_r in [c, c sqrt 2],
    |omega_r| <= c."""

    cfg = r.cfg
    gk = cfg["gains"]
    kg = kinematic.SaturatedGains.from_table(gk, cfg["v_max"], cfg["omega_max"])
    c = float(cfg["reference"]["speed"])
    check = region.theorem2(kg, r.rho["rho"], cfg["region"]["e"], cfg["region"]["eta"], (c, c * np.sqrt(2)), (-c, c),
                            samples=int(cfg["region"]["samples"]), searches=int(cfg["region"]["searches"]),
                            seed=int(cfg["seed"]), unit_slope=cfg["saturation"] == "unit-slope")
    if check.margin >= 0:
        return check
    pose, eta0 = counterexample_start(cfg, check.numbers)
    line = region.verify_line("ch4-tracking", cfg, {"inner": "perfect", "initial_pose": pose, "eta0": eta0})
    return Check(check.margin, f"{check.detail}; a run from there (with the reference's own velocity at t = 0): "
                 f"{line}", {**check.numbers, "initial_pose": pose, "eta0": eta0})


def counterexample_start(cfg: dict, numbers: dict) -> tuple[list, list]:
    """The initial pose and eta(0) that put the Kanayama error (4.21) at t = 0 on the region check's worst
    state: theta = theta_r(0) - e_theta, xi = xi_r(0) - R(theta)' [e_x, e_y]."""
    t = ca.SX.sym("t")
    p_r = mobile.configured_reference(cfg, t)[0]
    pr0 = np.asarray(ca.Function("p_r0", [t], [p_r])(0.0)).ravel()
    e = np.array([numbers["at_e_x"], numbers["at_e_y"], numbers["at_e_theta"]])
    th = pr0[2] - e[2]
    R = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    xy = pr0[:2] - R.T @ e[:2]
    return [float(xy[0]), float(xy[1]), float(th)], [float(numbers[f"at_eta_{i}"]) for i in (1, 2, 3)]


def _bound(r: Ch4Run) -> Check:
    tr = r.trace
    V1 = tr.signals["V1"]
    rho = r.rho["rho"]
    bound, excess = mobile.decay_excess(V1, tr.t, rho)
    k = int(np.argmax(excess))
    res = float(tr.signals["residual_4_30"].max())
    detail = (f"V1(t) <= V1(0) e^(-rho t) with rho = {rho:.4g} (sigma = {r.rho['sigma_best']:.4g}, (4.33)): "
              f"worst V1 - bound = {excess[k]:.3g} V1(0) at t = {tr.t[k]:.3f} s (V1 = {V1[k]:.3g}, bound "
              f"{bound[k]:.3g}); max |residual of (4.30)| = {res:.3g}")
    return Check(-float(excess[k]), detail,
                 {"worst_excess": float(excess[k]), "t": float(tr.t[k]), "rho": rho})


def theorem3_check(cfg, adaptation: str = "printed") -> Check:
    """(4.42) over Theorem 3's region (:func:`ricl.verify.region.theorem3`): the errors of ``region.e``,
    ``region.eta``, the velocities ``region.z``, the estimates ``region.psi_hat``, t in [0, horizon], any
    heading, the reference's velocities and accelerations along its path; psi of Property 4 (sampled);
    (4.40) in the form ``adaptation``."""
    cfg = schema.parse(cfg, FIELDS)
    reg = cfg["region"]
    p = unicycle_properties.evaluate(Unicycle(RobotParameters(**cfg["robot"])))
    rr = mobile.reference_ranges(cfg, float(cfg["horizon"]))
    ew, hw, zw = np.asarray(reg["e"], float), float(reg["eta"]), np.asarray(reg["z"], float)
    lo = np.r_[0.0, -np.pi, -ew, [-hw] * 3, -zw, [0.0] * 4, [rr[k][0] for k in ("v_r", "omega_r", "a_v", "a_omega")]]
    hi = np.r_[float(cfg["horizon"]), np.pi, ew, [hw] * 3, zw, [float(reg["psi_hat"])] * 4,
               [rr[k][1] for k in ("v_r", "omega_r", "a_v", "a_omega")]]
    psi = [p["psi1"], p["psi_C"], p["psi_C"], p["psi4"]]
    return region.theorem3(theorem3_terms(cfg, psi, adaptation), THEOREM3_STATE, lo, hi, samples=int(reg["samples"]),
                           searches=int(reg["searches"]), seed=int(cfg["seed"]))


def _tail_ratio(x: np.ndarray, t: np.ndarray) -> float:
    nrm = np.linalg.norm(x, axis=1) if x.ndim > 1 else np.abs(x)
    return float(nrm[t >= 0.9 * t[-1]].max() / max(nrm.max(), 1e-300))


def _convergence(r: Ch4Run) -> Check:
    q = _tail_ratio(r.trace.signals["e"], r.trace.t)
    return Check(0.01 - q, f"max |e| over the last 10 % of the run / max |e| = {q:.3g} (tolerance 0.01)", {"ratio": q})


def _is_dynamic(r: Ch4Run) -> bool:
    """Theorem 3 is about the dynamic inner loop (a perfect one has z = z_c by assumption)."""
    return r.cfg["inner"] == "dynamic"


def _decaying(r: Ch4Run) -> str | None:
    """Theorem 3's premise (4.40): a_j = sigma_j = a0 exp(-decay t) with a0 > 0 and decay > 0, whose integral is
    finite (what ricl check asks of the same gains)."""
    g = r.cfg["gains"]
    if not (float(g["a0"]) > 0 and float(g["decay"]) > 0):
        return (f"Theorem 3 assumes a_j = sigma_j = a0 exp(-decay t) with a0 > 0 and decay > 0 (a finite integral); "
                f"here a0 = {g['a0']}, decay = {g['decay']}")
    return None


def _theorem3(r: Ch4Run) -> Check:
    q = _tail_ratio(r.trace.signals["e_z"], r.trace.t)
    psi = r.trace.x[:, 8:12]
    return Check(0.01 - q, f"max |e_z| over the last 10 % / max |e_z| = {q:.3g} (tolerance 0.01); psi_hat stays in "
                 f"[{psi.min():.3g}, {psi.max():.3g}]", {"ratio": q, "psi_hat_max": float(psi.max())})


def gain_documents(cfg: dict) -> list[dict]:
    """The kinematic law's document and, with the dynamic inner loop, the robust law's (4.39)-(4.40)."""
    docs = [mobile.kinematic_gain_document(cfg, cfg["v_max"], cfg["omega_max"])]
    if cfg.get("inner") == "dynamic":
        docs.append({"controller": "robust-dynamic",
                     "gains": {k: cfg["gains"][k] for k in ("K", "b", "a0", "decay") if k in cfg["gains"]}})
    return docs


#: what ``ricl report --sweep`` varies by default
SWEEP_VARY = {"initial_pose.0": "uniform(-0.7, -0.3)", "initial_pose.1": "uniform(0.3, 0.7)",
              "initial_pose.2": "uniform(0.5, 1.5)"}


CLAIMS = [
    *unicycle_properties.CLAIMS,
    *mobile.gain_claims(4),
    mobile.auxiliary_claim(4),
    Claim("ch4.velocity-limits", "(4.24), (4.26)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
          "exact", mobile.velocity_limits, kind=mobile.unconstrained_baseline("thesis")),
    Claim("ch4.theorem2-bound", "(4.33), Theorem 2", "V1(t) <= V1(0) exp(-rho t)", "exact", _bound,
          lambda r: mobile.off_reference(r) or mobile.positive_rate(r, "(4.33)"), applies=_is_saturated),
    Claim("ch4.theorem2-region", "(4.28)-(4.33), Theorem 2", "V1' <= -rho V1 at every state of the region "
          "(not only along the run)", "1e-9 rho on (V1' + rho V1) / V1 (sampled region + local search)", _region,
          lambda r: mobile.positive_rate(r, "(4.33)"), applies=_is_saturated),
    Claim("ch4.theorem2-attainable", "(4.33), Theorem 2", "some command within the limits |v| <= k_1, "
          "|omega| <= k_2 meets V1(t) <= V1(0) exp(-rho t)", "least reachable V1 <= bound at t = 0.2, 0.5, 1 s",
          mobile.attainable(_V1_without_eta, "Theorem 2"),
          lambda r: mobile.positive_rate(r, "(4.33)"), kind="finding", applies=_is_saturated),
    Claim("ch4.theorem2-convergence", "Theorem 2", "the tracking error e converges to 0", "1 % of its peak",
          _convergence, lambda r: mobile.positive_rate(r, "(4.33)") if _theorem2_kind(r) == "thesis" else None,
          kind=_theorem2_kind, applies=lambda r: r.cfg["controller"] == "saturated"),
    Claim("ch4.theorem3", "(4.39)-(4.40), Theorem 3", "e_z converges to 0 with psi_hat bounded", "1 % of its peak",
          _theorem3, _decaying, applies=_is_dynamic),
    Claim("ch4.theorem3-region", "(4.35)-(4.42), Theorem 3", "with (4.40) in the form (4.41) needs (||e_z||^2), "
          "V2' <= -e_z'K e_z + eps(t) at every state of the region (not only along the run)",
          "1e-9 of e_z'K e_z + eps (sampled region + local search)", lambda r: theorem3_check(r.cfg, "proof"),
          _decaying, applies=_is_dynamic),
    Claim("ch4.theorem3-region-printed", "(4.40)-(4.42)", "with (4.40) as printed (||e_z||), V2' <= -e_z'K e_z + "
          "eps(t) at every state of the region", "1e-9 of e_z'K e_z + eps (sampled region + local search)",
          lambda r: theorem3_check(r.cfg, "printed"), _decaying, kind="finding", applies=_is_dynamic),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch4:FIGURES",)
