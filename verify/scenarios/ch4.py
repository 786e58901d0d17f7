"""Chapter 4, tracking part (4.4, first experiment): the unicycle of 5.5 under the saturated
kinematic controller (4.24)-(4.30) and the adaptive robust dynamic controller (4.35)-(4.40),
following x_r = c t, y_r = sin(x_r) (4.46).  ``controller = "kanayama"`` replaces the kinematic
law by [77]; ``inner = "perfect"`` assumes z = z_c (no dynamics).  The loop, its parameters and
Theorem 3's region check are the family's part (:mod:`ricl.verify.parts.tracking`).

State s = [p (3), z (2), eta (3), psi_hat (4)] (z and psi_hat unused with a perfect inner loop).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.controllers import kinematic
from ricl.ocp import validate
from ricl.ocp.loop import Loop
from ricl.ocp.simulate import Simulator, Trace
from ricl.ocp.unicycle import RobotParameters, Unicycle
from ricl.verify import region, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import compiled, mobile

# the family's part builds the loop; the scenario protocol reads FIELDS, SCHEMA and gain_documents here
from ricl.verify.parts.tracking import (  # noqa: F401 (the scenario protocol reads FIELDS, SCHEMA here)
    FIELDS,
    SCHEMA,
    certify_check,
    gain_documents,
    robot_loop,
    theorem3_check,
)
from ricl.verify.properties import unicycle as unicycle_properties


@dataclass
class Ch4Run:
    cfg: dict
    trace: Trace
    rho: dict
    properties: dict
    wall_time_s: float
    controller: str | None = None   # the user's controller that drove the run (None: the scenario's own law)


def _functions(cfg):
    loop = Loop()
    p_r, z_r = mobile.configured_reference(cfg, loop.t)
    kg = robot_loop(cfg, loop, p_r, z_r)["gains"]
    return *loop.functions("ch4"), kg, loop.state_names


def _compiled(cfg: dict, dt: float):
    """The loop's Simulator (signals inside its chain), its kinematic gains and the robot's properties
    (:mod:`ricl.verify.properties.unicycle`), built once per structure in a process."""
    import json

    key = json.dumps({k: v for k, v in cfg.items() if k not in ("horizon", "seed", "initial_pose", "eta0")},
                     sort_keys=True)

    def build():
        ode, sig, kg, names = _functions(cfg)
        sim = Simulator(ode, dt, names, jit=True, signals=sig)
        return sim, kg, unicycle_properties.evaluate(Unicycle(RobotParameters(**cfg["robot"])))
    return compiled.loop("ch4", key, build)


def run(cfg: dict, controller=None) -> Ch4Run:
    """The closed loop of ``cfg``; ``controller``: a user's kinematic controller (``step(t, pose, p_r, z_r, dt) ->
    z_c``) in place of the scenario's kinematic law (:func:`_run_user`)."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    if controller is not None:
        return _run_user(cfg, controller)
    dt = float(cfg.dt)
    sim, kg, props = _compiled(cfg, dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose = np.asarray(cfg.initial_pose, float)
    tr = sim.run(np.concatenate([pose, np.zeros(2), np.asarray(cfg.eta0, float), np.zeros(4)]), n).require_finite(dt)
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)
    return Ch4Run(cfg, tr, rho, props, time.perf_counter() - t0)


def _run_user(cfg, controller) -> Ch4Run:
    """A user's kinematic controller on the scenario's robot and sine reference: its z_c turned into tau by the
    scenario's robust dynamic law (the factory's) on ricl's reduced model (4.9) (``inner = 'dynamic'``), or held on
    the perfect inner loop, through :mod:`ricl.verify.parts.torque_loop`; the trace in the scenario's format (the
    law's signals evaluated on the user's states, z_c the user's commands), the thesis's law's claims
    precondition-failed."""
    from ricl.ocp.plant import unicycle_dynamics, unicycle_kinematics
    from ricl.verify.parts import plant_gap, tracking
    from ricl.verify.parts.torque_loop import drive

    who = mobile.user_controller(controller)
    t0 = time.perf_counter()
    _, sig, kg, names = _functions(cfg)
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose = np.asarray(cfg.initial_pose, float)
    t = ca.SX.sym("t")
    targets = np.asarray(ca.Function("targets", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))]).map(
        n + 1)(dt * np.arange(n + 1)[None, :]), float).T
    if cfg["inner"] == "dynamic":
        plant, dyn = unicycle_dynamics(RobotParameters(**cfg["robot"]), pose, dt), tracking.controllers_of(cfg)[1]
    else:
        plant, dyn = unicycle_kinematics(pose, dt), None
    tr, measured, _ = drive(plant, controller, dyn, None, targets, (), dt)
    applied = tr.signals.pop("z_c")
    tr = plant_gap.with_signals(Trace(tr.t, tr.x, tr.u, names), sig, measured, ())
    tr.signals["z_c"], tr.signals["e_z"] = applied, tr.signals["z"] - applied
    return Ch4Run(cfg, tr.require_finite(dt), kinematic.rho_condition(kg.L1, kg.L2, kg.L3),
                  unicycle_properties.evaluate(Unicycle(RobotParameters(**cfg["robot"]))), time.perf_counter() - t0,
                  who)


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
    """Convergence under the thesis's law is its statement; under Kanayama's nominal or a user's controller it is
    ricl's target."""
    return "thesis" if r.cfg["nominal"] == "least-squares" and not r.controller else "ricl"


def _region(r: Ch4Run) -> Check:
    """(4.33) over Theorem 2's region (:func:`ricl.verify.region.theorem2`): the error box of ``region``,
    |eta_i| <= region.eta and every reference velocity of the sine path (4.46), v_r in [c, c sqrt 2],
    |omega_r| <= c."""

    cfg = r.cfg
    kg = mobile.kinematic_gains(cfg)
    c = float(cfg["reference"]["speed"])
    check = region.theorem2(kg, r.rho["rho"], cfg["region"]["e"], cfg["region"]["eta"], (c, c * np.sqrt(2)), (-c, c),
                            samples=int(cfg["region"]["samples"]), searches=int(cfg["region"]["searches"]),
                            seed=int(cfg["seed"]), unit_slope=cfg["saturation"] == "unit-slope")
    if check.margin >= 0:
        return check
    pose, eta0 = counterexample_start(cfg, check.numbers)
    line = region.verify_line("ch4-tracking", SCHEMA, cfg, {"inner": "perfect", "initial_pose": pose, "eta0": eta0})
    return Check(check.margin, f"{check.detail}; a run from there (with the reference's own velocity at t = 0): "
                 f"{line}", {**check.numbers, "initial_pose": pose, "eta0": eta0})


def _certify_region(r: Ch4Run, options: dict, worst: dict) -> list[dict]:
    """(4.33) over the box of :func:`_region` put to the certifier (:func:`ricl.verify.region.certify_theorem2`)."""
    cfg, c = r.cfg, float(r.cfg["reference"]["speed"])
    return [region.certify_theorem2(mobile.kinematic_gains(cfg), r.rho["rho"], cfg["region"]["e"], cfg["region"]["eta"],
                                    (c, c * np.sqrt(2)), (-c, c), unit_slope=cfg["saturation"] == "unit-slope",
                                    options=options, worst=worst)]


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
          lambda r: mobile.off_reference(r) or mobile.positive_rate(r, "(4.33)"), applies=_is_saturated, law=True),
    Claim("ch4.theorem2-region", "(4.28)-(4.33), Theorem 2", "V1' <= -rho V1 at every state of the region "
          "(not only along the run)", "1e-9 rho on (V1' + rho V1) / V1 (sampled region + local search)", _region,
          lambda r: mobile.positive_rate(r, "(4.33)"), applies=_is_saturated, law=True, certify=_certify_region),
    Claim("ch4.theorem2-attainable", "(4.33), Theorem 2", "some command within the limits |v| <= k_1, "
          "|omega| <= k_2 meets V1(t) <= V1(0) exp(-rho t)", "least reachable V1 <= bound at t = 0.2, 0.5, 1 s",
          mobile.attainable(_V1_without_eta, "Theorem 2"),
          lambda r: mobile.positive_rate(r, "(4.33)"), kind="finding", applies=_is_saturated, law=True),
    Claim("ch4.theorem2-convergence", "Theorem 2", "the tracking error e converges to 0", "1 % of its peak",
          _convergence, lambda r: mobile.positive_rate(r, "(4.33)") if _theorem2_kind(r) == "thesis" else None,
          kind=_theorem2_kind, applies=lambda r: r.cfg["controller"] == "saturated"),
    Claim("ch4.theorem3", "(4.39)-(4.40), Theorem 3", "e_z converges to 0 with psi_hat bounded", "1 % of its peak",
          _theorem3, _decaying, applies=_is_dynamic),
    Claim("ch4.theorem3-region", "(4.35)-(4.42), Theorem 3", "with (4.40) in the form (4.41) needs (||e_z||^2), "
          "V2' <= -e_z'K e_z + eps(t) at every state of the region (not only along the run)",
          "1e-9 of e_z'K e_z + eps (sampled region + local search)", lambda r: theorem3_check(r.cfg, "proof"),
          _decaying, applies=_is_dynamic, certify=lambda r, options, worst: [certify_check(r.cfg, options, worst,
                                                                                          "proof")]),
    Claim("ch4.theorem3-region-printed", "(4.40)-(4.42)", "with (4.40) as printed (||e_z||), V2' <= -e_z'K e_z + "
          "eps(t) at every state of the region", "1e-9 of e_z'K e_z + eps (sampled region + local search)",
          lambda r: theorem3_check(r.cfg, "printed"), _decaying, kind="finding", applies=_is_dynamic,
          certify=lambda r, options, worst: [certify_check(r.cfg, options, worst)]),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch4:FIGURES",)
