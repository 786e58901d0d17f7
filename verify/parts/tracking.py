"""The mobile robot's tracking loop of chapter 4 (4.4, first experiment): the unicycle of 5.5 under the saturated
kinematic controller (4.24)-(4.30) (or Kanayama's [77]) and the adaptive robust dynamic controller (4.35)-(4.40):
its parameters, its vector field (:func:`robot_loop`, which the social loop of 4.2.3 drives too), Theorem 3's
region terms and check, and its ``ricl check`` documents.  The experiments are
:mod:`ricl.verify.scenarios.ch4` and :mod:`ricl.verify.scenarios.ch4_social`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import robust_dynamic
from ricl.ocp.loop import Loop
from ricl.ocp.unicycle import H_matrix, RobotParameters, Unicycle
from ricl.verify import config, region, schema
from ricl.verify.claims import Check
from ricl.verify.parts import mobile
from ricl.verify.properties import unicycle as unicycle_properties
from ricl.verify.schema import RUN, Field, choice, numeric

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
                           "is that multiple of I)", numeric),
    "gains.b": Field("1", "b_j of the adaptation law (4.40), one per regressor norm"),
    "gains.a0": Field("1", "a_j(0) = sigma_j(0) of (4.39)-(4.40)"),
    "gains.decay": Field("1/s", "rate of a_j(t) = sigma_j(t) = a0 e^(-decay t)"),
    **region.THEOREM2_FIELDS,
    **{f"region.{k}": Field(u, f"{d}", c) for k, (u, d, c) in region.THEOREM3_ITEMS.items()},
}


def controllers_of(cfg, adaptation: str = "printed"):
    """The factory's controllers of ``cfg``: the kinematic law (saturated, or Kanayama's) and the robust dynamic law
    (4.39)-(4.40) with (4.40) in the form ``adaptation``; fresh, their states at 0."""
    g, k = cfg["gains"], cfg["kanayama"]
    with config.within("gains", g):
        if cfg["controller"] == "kanayama":
            kin = controllers.make("kanayama", k_x=k["k_x"], k_y=k["k_y"], k_theta=k["k_theta"])
        else:
            kin = controllers.make("saturated-kinematic", L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                                   v_max=cfg["v_max"], omega_max=cfg["omega_max"], saturation=cfg["saturation"],
                                   nominal=cfg["nominal"], kanayama=(k["k_x"], k["k_y"], k["k_theta"]))
        dyn = controllers.make("robust-dynamic", K=g["K"], b=g["b"], a0=g["a0"], decay=g["decay"],
                               adaptation=adaptation)
    return kin, dyn


def robot_loop(cfg, loop: Loop, p_r, z_r, adaptation: str = "printed") -> dict:
    """The robot tracking p_r, z_r (expressions of the loop) in ``loop``: the blocks p (3), z (2), eta (3) and
    psi_hat (4), in that order, driven by the factory's controllers (:func:`controllers_of`) as the user's loop
    drives them, z_c' taken along the loop (:meth:`ricl.ocp.loop.Loop.derivative`, through any reference state
    p_r depends on).  With ``inner = "perfect"`` z = z_c and z, psi_hat stay as they start.  Records the signals
    and returns the blocks by name."""
    kin, dyn = controllers_of(cfg, adaptation)
    p = loop.state("p", ["x", "y", "theta"])
    z = loop.state("z", ["v", "omega"])
    z_c, out, eta = mobile.kinematic_block(loop, kin, p, p_r, z_r, "residual_4_30")
    if cfg["inner"] == "perfect":
        loop.rate("p", ca.mtimes(H_matrix(p[2]), z_c))
        loop.rate("z", ca.SX.zeros(2))
        loop.state("psi", ["psi1", "psi2", "psi3", "psi4"], rate=ca.SX.zeros(4))
        z_act, tau = z_c, ca.SX.zeros(2)
    else:
        loop.rate("p", ca.mtimes(H_matrix(p[2]), z))
        tau, _ = loop.law("psi", dyn.law, ["psi1", "psi2", "psi3", "psi4"], pose=p, z=z, z_c=z_c,
                                zc_dot=loop.derivative(z_c))
        loop.rate("z", Unicycle(RobotParameters(**cfg["robot"])).acceleration(p, z, tau))
        z_act = z
    loop.signal(e=out["e"], z_c=z_c, z=z_act, z_0=out["z_0"], eta=eta, V1=out["V1"],
                residual_4_30=out["residual_4_30"], p_r=p_r, e_z=z_act - z_c, tau=tau)
    kg = mobile.kinematic_gains(cfg)   # the kinematic gains (4.33) judges, whichever law runs
    return {"p": p, "z": z, "eta": eta, "psi": loop.state_of("psi"), "gains": kg, "dynamic": dyn}


#: the names of Theorem 3's region variables, in the order of :func:`theorem3_terms`'s z
THEOREM3_STATE = ["t", "theta", "e_x", "e_y", "e_theta", "eta_1", "eta_2", "eta_3", "v", "omega",
                  *[f"psi_hat_{j}" for j in range(1, 5)], "v_r", "omega_r", "a_v", "a_omega"]


def theorem3_terms(cfg, psi, adaptation: str = "printed"):
    """The decay of (4.42) at z = [t, theta, e (3), eta (3), z = [v, omega], psi_hat (4), z_r (2), z_r' (2)]:
    V2 of (4.35) differentiated along this loop's own vector field (:func:`robot_loop`, the dynamic inner
    loop (4.9) under (4.39)-(4.40), the reference moving with z_r and accelerating with z_r'), with the
    true bounds ``psi`` of Property 4.  Returns (V2' + e_z'K e_z - eps(t), z, e_z'K e_z + eps(t)): (4.42)
    says the first is <= 0, eps = sum sigma_j psi_j + 1/4 sum (a_j / b_j) psi_j^2.  ``adaptation``: (4.40) as
    printed or in the form the proof's (4.41) needs (:data:`robust_dynamic.ADAPTATION`)."""
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    loop = Loop()
    t, A_r = loop.t, ca.SX.sym("A_r", 2)
    P_r, Z_r = loop.state("P_r", ["x_r", "y_r", "theta_r"]), loop.state("Z_r", ["v_r", "omega_r"], rate=A_r)
    loop.rate("P_r", ca.mtimes(H_matrix(P_r[2]), Z_r))
    b = robot_loop({**cfg, "inner": "dynamic"}, loop, P_r, Z_r, adaptation)
    dg = b["dynamic"].gains
    e_z, psi = loop.signals["e_z"], ca.DM(psi)
    M1 = robot.reduced(b["p"], b["z"])[0]
    V2 = robust_dynamic.lyapunov(M1, e_z, b["psi"] - psi, dg.b)
    V2_dot = loop.derivative(V2)
    a = dg.a0 * ca.exp(-dg.decay * t)                                 # a_j = sigma_j (4.4)
    eps = a * ca.sum1(psi) + 0.25 * a * ca.sum1(psi**2 / ca.DM(dg.b))
    zKz = ca.mtimes([e_z.T, ca.DM(dg.K), e_z])
    z = ca.SX.sym("z", 18)
    th, e = z[1], z[2:5]
    R = ca.vertcat(ca.horzcat(ca.cos(th), -ca.sin(th)), ca.horzcat(ca.sin(th), ca.cos(th)))
    # the robot at the origin with heading theta, the reference where e puts it
    old = [t, b["p"], b["z"], b["eta"], b["psi"], P_r, Z_r, A_r]
    new = [z[0], ca.vertcat(0, 0, th), z[8:10], z[5:8], z[10:14], ca.vertcat(ca.mtimes(R, e[0:2]), th + e[2]),
           z[14:16], z[16:18]]
    g, scale = ca.substitute([V2_dot + zKz - eps, zKz + eps], old, new)
    return g, z, scale


def _theorem3_problem(cfg, adaptation: str):
    """Theorem 3's terms (:func:`theorem3_terms`) and its region's box (:func:`theorem3_check`)."""
    cfg = schema.parse(cfg, FIELDS)
    reg = cfg["region"]
    p = unicycle_properties.evaluate(Unicycle(RobotParameters(**cfg["robot"])))
    rr = mobile.reference_ranges(cfg, float(cfg["horizon"]))
    ew, hw, zw = np.asarray(reg["e"], float), float(reg["eta"]), np.asarray(reg["z"], float)
    lo = np.r_[0.0, -np.pi, -ew, [-hw] * 3, -zw, [0.0] * 4, [rr[k][0] for k in ("v_r", "omega_r", "a_v", "a_omega")]]
    hi = np.r_[float(cfg["horizon"]), np.pi, ew, [hw] * 3, zw, [float(reg["psi_hat"])] * 4,
               [rr[k][1] for k in ("v_r", "omega_r", "a_v", "a_omega")]]
    psi = [p["psi1"], p["psi_C"], p["psi_C"], p["psi4"]]
    return cfg, theorem3_terms(cfg, psi, adaptation), lo, hi


def theorem3_check(cfg, adaptation: str = "printed") -> Check:
    """(4.42) over Theorem 3's region (:func:`ricl.verify.region.theorem3`): the errors of ``region.e``,
    ``region.eta``, the velocities ``region.z``, the estimates ``region.psi_hat``, t in [0, horizon], any
    heading, the reference's velocities and accelerations along its path; psi of Property 4 (sampled);
    (4.40) in the form ``adaptation``."""
    cfg, terms, lo, hi = _theorem3_problem(cfg, adaptation)
    reg = cfg["region"]
    return region.theorem3(terms, THEOREM3_STATE, lo, hi, samples=int(reg["samples"]), searches=int(reg["searches"]),
                           seed=int(cfg["seed"]))


def certify_check(cfg, options: dict | None = None, worst: dict | None = None, adaptation: str = "printed") -> dict:
    """:func:`ricl.verify.region.certified` of (4.42), V2' + e_z'K e_z - eps(t) <= 0, over the box of
    :func:`theorem3_check` with (4.40) in the form ``adaptation`` (default: as the factory's controller integrates
    it, printed); eps(t) > 0 keeps g < 0 at e_z = 0, so no ball is left out."""
    _, (g, z, _), lo, hi = _theorem3_problem(cfg, adaptation)
    form = "as printed" if adaptation == "printed" else f"in the form {adaptation!r}"
    return region.certified(g, z, THEOREM3_STATE, lo, hi, what=f"(4.42) V2' + e_z'K e_z - eps(t) <= 0, (4.40) {form}",
                            options=options, worst=worst)


def gain_documents(cfg: dict) -> list[dict]:
    """The kinematic law's document and, with the dynamic inner loop, the robust law's (4.39)-(4.40)."""
    docs = [mobile.kinematic_gain_document(cfg, cfg["v_max"], cfg["omega_max"])]
    if cfg.get("inner") == "dynamic":
        docs.append({"controller": "robust-dynamic",
                     "gains": {k: cfg["gains"][k] for k in ("K", "b", "a0", "decay") if k in cfg["gains"]}})
    return docs


def region_check(cfg) -> Check:
    """The region check of ``ricl check --region`` for ``robust-dynamic``: (4.42) with (4.40) as printed, the form
    the factory's controller integrates."""
    return theorem3_check(cfg, "printed")
