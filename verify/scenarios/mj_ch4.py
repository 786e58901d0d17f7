"""mj-ch4-lumibot: the keep-out experiment of 4.4-4.5 on a plant ricl did not write.  The social force model
(4.17) plans the reference around the humans (ricl's own, as on the robot's computer); the factory's
saturated kinematic controller (``saturated-kinematic``, (4.24)-(4.30)) and adaptive robust dynamic controller
(``robust-dynamic``, (4.39)-(4.40)) turn it into the generalised force tau of (4.9), which drives the wheel
motors of a MuJoCo two-wheeled base (:class:`ricl.ocp.mujoco_plants.DifferentialDrive`, torque actuation: the
chapter's mass and inertia, motor torque limits, wheel-floor friction) among the humans as moving bodies.  The
same controller classes drive ricl's reduced model (4.9) (:func:`ricl.ocp.plant.unicycle_dynamics`) through the
same loop.  The dynamic law needs z_c'; in this sampled loop it is the backward difference of the kinematic
commands (0 at the first step).  Both runs give a trace in ch4-keepout's format, so its claims (the proxemics
ones on the MuJoCo pose) run unchanged.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.ocp import mujoco_plants, validate
from ricl.ocp.errors import InputError
from ricl.ocp.plant import unicycle_dynamics
from ricl.ocp.simulate import Simulator, Trace
from ricl.ocp.unicycle import RobotParameters
from ricl.verify import schema
from ricl.verify.parts import mobile, plant_gap, social
from ricl.verify.scenarios import ch4_social
from ricl.verify.schema import Field, positive

#: the MuJoCo-only numbers of the base (the robot's m0, I0, l, r come from the ``robot`` table)
LUMIBOT_EXTRA = {k: v for k, v in mujoco_plants.LUMIBOT.items()
                 if k not in ("mass", "yaw_inertia", "wheel_base", "wheel_radius")}
SCHEMA = {**copy.deepcopy(ch4_social.SCHEMA), "compare": [], "lumibot": dict(LUMIBOT_EXTRA)}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **ch4_social.FIELDS,
    "lumibot.chassis_radius": Field("m", "MuJoCo base: chassis radius", positive),
    "lumibot.chassis_height": Field("m", "MuJoCo base: chassis height", positive),
    "lumibot.wheel_mass": Field("kg", "MuJoCo base: each wheel's mass (part of robot.m0)", positive),
    "lumibot.torque_limit": Field("N m", "MuJoCo base: each wheel motor's stall torque (the command's limit)",
                                  positive),
    "lumibot.no_load_speed": Field("rad/s", "MuJoCo base: each wheel motor's no-load speed (its torque falls "
                                            "linearly to 0 there)", positive),
    "lumibot.friction": Field("1", "MuJoCo base: wheel-floor Coulomb friction coefficient", positive),
    "lumibot.timestep": Field("s", "MuJoCo's time step (the controller's dt must be a multiple of it)", positive),
}


@dataclass
class MjCh4Run:
    """ch4-keepout's run record (cfg, humans, trace, wall_time_s, alternatives) for the MuJoCo plant, and the
    same controllers on ricl's model (``model``)."""

    cfg: dict
    humans: list
    trace: Trace
    wall_time_s: float
    model: Trace
    physics_s: float
    controller_s: float
    alternatives: dict

    def inner_loop_error(self, tr: Trace) -> np.ndarray:
        """e_z = z - z_c at every sample of the run ``tr``, the dynamic law's tracking error."""
        return tr.signals["e_z"]


def controllers_of(cfg):
    """Fresh factory controllers: the kinematic law (saturated, or Kanayama's) and the robust dynamic law."""
    g = cfg["gains"]
    if cfg["controller"] == "kanayama":
        k = cfg["kanayama"]
        kin = controllers.make("kanayama", k_x=k["k_x"], k_y=k["k_y"], k_theta=k["k_theta"])
    else:
        kin = controllers.make("saturated-kinematic", L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                               v_max=cfg["v_max"], omega_max=cfg["omega_max"], saturation=cfg["saturation"])
    return kin, controllers.make("robust-dynamic", K=g["K"], b=g["b"], a0=g["a0"], decay=g["decay"])


def drive(plant, kin, dyn, reference: np.ndarray, targets: np.ndarray, humans, dt: float):
    """The loop of a torque-driven base: at each period, the humans' bodies moved, the pose and velocities
    measured, z_c from the kinematic law, tau from the dynamic law (z_c' by backward difference), held on the
    plant for dt.  ``reference``: the social reference state per sample (n+1, 5); ``targets``: [p_r, z_r] per
    sample (n+1, 5).  Returns the trace in ch4-keepout's state layout, u = tau, the measurements, and the time
    [s] in [plant, controllers]."""
    n = reference.shape[0] - 1
    T = dt * np.arange(n + 1)
    X, U = np.empty((n + 1, 17)), np.empty((n, 2))
    measured: dict[str, list] = {}
    t_plant = t_ctrl = 0.0
    zc_prev = None
    for k in range(n + 1):
        t0 = time.perf_counter()
        if humans and hasattr(plant, "move_humans"):
            plant.move_humans([h.center + h.velocity * T[k] for h in humans])
        m = plant.measure()
        for key, v in m.items():
            measured.setdefault(key, []).append(v)
        X[k] = np.concatenate([reference[k], m["pose"], m["z"], getattr(kin, "eta", np.zeros(3)) if
                               getattr(kin, "n_eta", 0) else np.zeros(3), dyn.psi_hat])
        t1 = time.perf_counter()
        t_plant += t1 - t0
        if k == n:
            break
        z_c = kin.step(T[k], m["pose"], targets[k, :3], targets[k, 3:], dt)
        zc_dot = np.zeros(2) if zc_prev is None else (z_c - zc_prev) / dt
        zc_prev = z_c
        U[k] = dyn.step(T[k], m["pose"], m["z"], z_c, zc_dot, dt)
        t2 = time.perf_counter()
        t_ctrl += t2 - t1
        plant.apply(U[k], dt)
        t_plant += time.perf_counter() - t2
    names = ["x_r", "y_r", "xd_r", "yd_r", "theta_r", "x", "y", "theta", "v", "omega", *mobile.ETA_STATES,
             "psi1", "psi2", "psi3", "psi4"]
    return Trace(T, X, U, names), {k: np.array(v) for k, v in measured.items()}, [t_plant, t_ctrl]


def _signals(tr: Trace, sig: ca.Function, measured: dict) -> Trace:
    tr = plant_gap.with_signals(tr, sig, measured, ("margin_reference", "margin_robot"))
    tr.signals["tau_applied"] = np.vstack([tr.u, tr.u[-1:]])
    return tr


def _reference(cfg, humans, pose, n: int, dt: float):
    """The social reference (4.17)-(4.20) alone (it does not depend on the robot): its state and [p_r, z_r]
    at every sample."""
    t, rs = ca.SX.sym("t"), ca.SX.sym("r", 5)
    p_r, z_r, ref_dot, *_ = social.social_reference(cfg, humans, t, rs)
    ode = ca.Function("social_reference", [t, rs, ca.SX.sym("w", 1), ca.SX.sym("p", 1)], [ref_dot])
    ref0 = social.initial_reference(cfg, humans, None if cfg["initial_pose"] is None else pose)
    R = Simulator(ode, dt, jit=True).run(ref0, n).require_finite(dt)
    out = ca.Function("targets", [t, rs], [ca.vertcat(p_r, z_r)])
    return R.x, np.asarray(out.map(n + 1)(R.t[None, :], R.x.T), float).T


def run(cfg: dict) -> MjCh4Run:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    mujoco_plants.require()
    if cfg["nominal"] != "least-squares":
        raise InputError("nominal", "the factory's saturated-kinematic controller runs (4.30) ('least-squares')")
    if cfg["inner"] != "dynamic":
        raise InputError("inner", "the MuJoCo base is torque-driven: the dynamic inner loop runs ('dynamic')")
    humans = mobile.humans_of(cfg)
    _, sig = ch4_social.loop_functions(cfg, humans)
    dt = float(cfg["dt"])
    n = validate.steps("horizon", cfg["horizon"], dt)
    ts = float(cfg["lumibot"]["timestep"])
    if not np.isclose(dt / ts, round(dt / ts), rtol=0, atol=1e-9):
        raise InputError("lumibot.timestep", f"must divide the controller's dt = {dt:g} s; got {ts:g}")
    ref0 = social.initial_reference(cfg, humans)
    pose = ref0[[0, 1, 4]] if cfg["initial_pose"] is None else np.asarray(cfg["initial_pose"], float)
    reference, targets = _reference(cfg, humans, pose, n, dt)
    rb = cfg["robot"]
    params = {**dict(cfg["lumibot"]), "mass": rb["m0"], "yaw_inertia": rb["I0"], "wheel_base": rb["l"],
              "wheel_radius": rb["r"]}
    with_radius = [h.radius for h in humans]
    mj = mujoco_plants.DifferentialDrive(pose, params, actuation="torque", humans=with_radius)
    tr, measured, (physics, control) = drive(mj, *controllers_of(cfg), reference, targets, humans, dt)
    tr = _signals(tr.require_finite(dt), sig, measured)
    model, m_measured, _ = drive(unicycle_dynamics(RobotParameters(**rb), pose, dt), *controllers_of(cfg),
                                 reference, targets, humans, dt)
    model = _signals(model.require_finite(dt), sig, m_measured)
    return MjCh4Run(cfg, humans, tr, time.perf_counter() - t0, model, physics, control, {})


def gap(r: MjCh4Run) -> dict:
    """:func:`ricl.verify.parts.plant_gap.gap` of the two runs, and the largest wheel torque applied."""
    lim = float(r.cfg["lumibot"]["torque_limit"])
    rr, ll = r.cfg["robot"]["r"], r.cfg["robot"]["l"]
    u = r.trace.u
    wheels = np.column_stack([rr / 2 * u[:, 0] - rr / ll * u[:, 1], rr / 2 * u[:, 0] + rr / ll * u[:, 1]])
    return {**plant_gap.gap(r.trace, r.model, r.inner_loop_error(r.trace), r.inner_loop_error(r.model)),
            "max_wheel_torque_asked": float(np.abs(wheels).max()),
            "saturated_steps": int(np.sum(np.abs(wheels).max(axis=1) > lim)), "torque_limit": lim}


def summary(r: MjCh4Run) -> dict:
    s = ch4_social.summary(r)
    horizon = float(r.trace.t[-1])
    return {**{k: v for k, v in s.items() if k != "compare"}, "gap": gap(r), "physics_s": r.physics_s,
            "controller_s": r.controller_s, "real_time_factor": horizon / r.wall_time_s}


def trace(r: MjCh4Run) -> Trace:
    return r.trace


gain_documents = ch4_social.gain_documents


#: ch4-keepout's claims, evaluated on the MuJoCo run
CLAIMS = ch4_social.CLAIMS


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch4:SOCIAL_FIGURES", "mujoco:PLANT_FIGURES")

