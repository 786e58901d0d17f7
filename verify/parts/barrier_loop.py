"""The barrier-Lyapunov kinematic loop of chapter 5 (5.2-5.3, 5.6): the law (5.9)-(5.17) with ellipsoidal keep-out
zones and velocity limits (5.6)/(5.8) (or Kanayama's [77] without constraint) on a perfect inner loop z = z_c, or
the factory's controller on MuJoCo's differential-drive base (``plant = 'mujoco'``) or a user's controller on the
model: its parameters, its run, Theorem 4's region check and its ``ricl check`` document.  The experiment is
:mod:`ricl.verify.scenarios.ch5_kinematic`; the safety filters' scenario (:mod:`ricl.verify.scenarios.cbf`) runs
the same loop as a nominal.

State s = [p (3), eta (3)].  Reference (5.6): x_r = c t, y_r = sin(x_r).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import kinematic
from ricl.ocp import mujoco_plants, proxemics, validate
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.simulate import Simulator, Trace
from ricl.ocp.unicycle import H_matrix
from ricl.verify import config, region, schema
from ricl.verify.claims import Check
from ricl.verify.parts import compiled, mobile
from ricl.verify.schema import RUN, Field, choice, positive

SCHEMA = {
    "dt": 1e-3, "horizon": 30.0, "seed": 0, "initial_pose": [0.0, 0.0, 0.0], "eta0": [0.0, 0.0, 0.0],
    "v_max": 0.40, "omega_max": 0.40,
    "reference": {"speed": 0.2, "phase": 0.0},
    "humans": [{"center": [1.0, -0.3], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 0.40, "enter_radius": None}],
    "controller": "blf",
    "gains": {"L1": 114.0, "L2": 3.3, "L3": 0.4, "chi": 0.001},
    "kanayama": {"k_x": 10.0, "k_y": 64.0, "k_theta": 16.0},
    "region": dict(region.THEOREM4),
    "plant": "model",
    "kobuki": dict(mujoco_plants.KOBUKI),
}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **RUN, **{k: f for k, f in mobile.FIELDS.items() if not k.startswith("robot.")},
    "controller": Field(None, "the kinematic law: 'blf' ((5.12)-(5.17)) or 'kanayama' ([77], no constraint)",
                        choice("blf", "kanayama", what=" ((5.12)-(5.17) or [77])")),
    **region.THEOREM4_FIELDS,
    "plant": Field(None, "'model': ricl's model of 5.6 (the perfect inner loop z = z_c); 'mujoco': the factory's "
                   "controller on a MuJoCo differential-drive base and, beside it, on the model",
                   choice("model", "mujoco", what=" (ricl's model of 5.6, or MuJoCo's base)")),
    "kobuki.chassis_radius": Field("m", "MuJoCo base: chassis radius (the Kobuki's 0.176)", positive),
    "kobuki.chassis_height": Field("m", "MuJoCo base: chassis height", positive),
    "kobuki.wheel_radius": Field("m", "MuJoCo base: wheel radius (the Kobuki's 0.035)", positive),
    "kobuki.wheel_base": Field("m", "MuJoCo base: wheel separation (the Kobuki's 0.23)", positive),
    "kobuki.mass": Field("kg", "MuJoCo base: total mass (the Kobuki's 2.35)", positive),
    "kobuki.wheel_mass": Field("kg", "MuJoCo base: each wheel's mass", positive),
    "kobuki.kv": Field("N m s/rad", "MuJoCo base: wheel velocity-servo gain (torque = kv (omega_cmd - omega))",
                       positive),
    "kobuki.torque_limit": Field("N m", "MuJoCo base: each wheel motor's torque limit", positive),
    "kobuki.friction": Field("1", "MuJoCo base: wheel-floor Coulomb friction coefficient", positive),
    "kobuki.timestep": Field("s", "MuJoCo's time step (the controller's dt must be a multiple of it)", positive),
}


@dataclass
class Ch5Run:
    cfg: dict
    humans: list
    trace: Trace
    rho: dict
    wall_time_s: float
    controller: str | None = None   # the user's controller that drove the run (None: the scenario's own law)


@dataclass
class Ch5MujocoRun(Ch5Run):
    """The run on MuJoCo (``plant = 'mujoco'``): the trace is the MuJoCo base's, ``model`` the same factory
    controller's run on ricl's model, and the time [s] spent in the physics and in the controller."""

    model: Trace | None = None
    physics_s: float = 0.0
    controller_s: float = 0.0

    def inner_loop_error(self, tr: Trace) -> np.ndarray:
        """z - z_c per control period on the run ``tr`` (:func:`inner_loop_error`)."""
        return inner_loop_error(tr)


def loop_functions(cfg, humans, parametric: bool = False):
    """The closed loop (5.9)-(5.17) (or Kanayama's [77]) on s = [p, eta] and its signals, as CasADi Functions: the
    factory's controller of ``cfg`` (:func:`controller_of`) driving the perfect inner loop of 5.6, p' = H(theta) z_c.

    ``parametric``: the zones' centres, velocities and radii are the input ``p`` (:func:`proxemics.parametric`;
    the value to pass is returned fourth), so that one compiled loop serves every zone placement."""
    kg = mobile.kinematic_gains(cfg)
    kin = controller_of(cfg, humans)
    par, value = None, np.zeros(1)
    if parametric:
        humans, par, value = proxemics.parametric(humans)
    loop = Loop(par)
    t = loop.t
    p = loop.state("p", ["x", "y", "theta"])
    p_r, z_r = mobile.configured_reference(cfg, t)
    xi, xi_r = p[0:2], p_r[0:2]
    gs = [h.g(xi, t) for h in humans]
    # the law's zones read the loop's parameter: proxemics.parametric of the same humans
    z_c, out, eta = mobile.kinematic_block(loop, kin, p, p_r, z_r, "residual_5_17", par if humans else None)
    loop.rate("p", ca.mtimes(H_matrix(p[2]), z_c))
    none = ca.SX.zeros(0)
    loop.signal(e=out["e"], z_c=z_c, z=z_c, z_0=out["z_0"], eta=eta, V1=out["V1"], residual_5_17=out["residual_5_17"],
                p_r=p_r, g=ca.vertcat(*gs) if gs else none,
                g_reference=ca.vertcat(*[h.g(xi_r, t) for h in humans]) if humans else none,
                margin_robot=ca.vertcat(*[h.margin(xi, t) for h in humans]) if humans else none,
                margin_reference=ca.vertcat(*[h.margin(xi_r, t) for h in humans]) if humans else none)
    ode, sig = loop.functions("ch5k")
    return (ode, sig, kg, value) if parametric else (ode, sig, kg)


def _compiled(cfg: dict, humans) -> tuple:
    """The loop's Simulator (signals in its chain) and kinematic gains, built once per structure in a process:
    the zones' motions' parameters and radii are its parameter, so a sweep over them reuses it."""
    import json

    shape = [{"motion": type(h.motion).__name__, "Q": np.asarray(h.Q).tolist(), "enter_radius": h.enter_radius}
             for h in humans]
    key = json.dumps({**{k: v for k, v in cfg.items() if k not in ("horizon", "seed", "initial_pose", "eta0",
                                                                    "humans")}, "humans": shape},
                     sort_keys=True, default=str)

    def build():
        ode, sig, kg, _ = loop_functions(cfg, humans, parametric=True)
        return Simulator(ode, float(cfg["dt"]), ["x", "y", "theta", *mobile.ETA_STATES], jit=True, signals=sig), kg
    return compiled.loop("ch5_kinematic", key, build)


def run(cfg: dict, controller=None) -> Ch5Run:
    """The closed loop of ``cfg``; with ``controller`` (any object with ``step(t, pose, p_r, z_r, dt) -> z_c``, as
    the factory's kinematic controllers have) that controller drives ricl's model of 5.6 (the perfect inner loop,
    :func:`ricl.ocp.plant.unicycle_kinematics`) from the same start along the same reference, at dt."""
    cfg = schema.parse(cfg, FIELDS)
    schema.unused(cfg, "kobuki", SCHEMA["kobuki"], "MuJoCo base", "plant", "mujoco")
    if cfg["plant"] == "mujoco":
        return _run_mujoco(cfg, controller)
    if controller is not None:
        return _run_user(cfg, controller)
    t0 = time.perf_counter()
    humans = mobile.humans_of(cfg)
    sim, kg = _compiled(cfg, humans)
    par = proxemics.parametric(humans)[2]
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose = np.asarray(cfg.initial_pose, float)
    if cfg["controller"] == "blf":
        mobile.check_preconditions(cfg, humans, pose, n * dt, dt)
    tr = sim.run(np.concatenate([pose, np.asarray(cfg.eta0, float)]), n, p=par).require_finite(dt)
    for key in ("g", "g_reference", "margin_robot", "margin_reference"):
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)
    return Ch5Run(cfg, humans, tr, rho, time.perf_counter() - t0)


def _run_user(cfg: dict, controller) -> Ch5Run:
    """A user's controller in the scenario (:func:`run`): the trace in the scenario's format (the zones' barriers
    and margins along the measured poses, z_c the user's commands), the thesis's law's claims precondition-failed."""
    from ricl.ocp.plant import unicycle_kinematics
    from ricl.verify.parts.velocity_loop import drive, signals_on

    who = mobile.user_controller(controller)
    t0 = time.perf_counter()
    humans = mobile.humans_of(cfg)
    _, sig, kg = loop_functions(cfg, humans)
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose = np.asarray(cfg.initial_pose, float)
    t = ca.SX.sym("t")
    reference = ca.Function("reference", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))])
    tr, measured, _ = drive(unicycle_kinematics(pose, dt), controller, reference, n, dt)
    tr = _user_commands(signals_on(tr.require_finite(dt), sig, measured), controller)
    return Ch5Run(cfg, humans, tr, kinematic.rho_condition(kg.L1, kg.L2, kg.L3), time.perf_counter() - t0,
                  who)


def controller_of(cfg, humans):
    """A fresh factory controller of the configured law (its eta starts at 0)."""
    if cfg["controller"] == "kanayama":
        k = cfg["kanayama"]
        return controllers.make("kanayama", k_x=k["k_x"], k_y=k["k_y"], k_theta=k["k_theta"])
    g = cfg["gains"]
    return controllers.make("blf-kinematic", humans=humans, L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                            v_max=cfg["v_max"], omega_max=cfg["omega_max"])


def _run_mujoco(cfg, controller=None) -> Ch5MujocoRun:
    """5.6 on a plant ricl did not write: the factory's controller (or a user's, reset between the runs) drives a
    MuJoCo differential-drive base (:class:`ricl.ocp.mujoco_plants.DifferentialDrive`: wheel-velocity servos with a
    torque limit, wheel-floor friction, casters) through velocity commands at the controller's rate, as the Kobuki
    is driven, and ricl's model of 5.6 through the same loop (:mod:`ricl.verify.parts.velocity_loop`).  Both traces
    are in the family's format, so its claims and figures run on the MuJoCo trace unchanged."""
    from ricl.ocp.plant import unicycle_kinematics
    from ricl.verify.parts.velocity_loop import drive, signals_on

    t0 = time.perf_counter()
    mujoco_plants.require()
    humans = mobile.humans_of(cfg)
    _, sig, kg = loop_functions(cfg, humans)
    dt = float(cfg["dt"])
    n = validate.steps("horizon", cfg["horizon"], dt)
    pose = np.asarray(cfg["initial_pose"], float)
    if cfg["controller"] == "blf" and controller is None:   # the law's premises
        mobile.check_preconditions(cfg, humans, pose, n * dt, dt)
    mujoco_plants.check_timestep("kobuki.timestep", cfg["kobuki"]["timestep"], dt)
    t = ca.SX.sym("t")
    p_r, z_r = mobile.configured_reference(cfg, t)
    reference = ca.Function("reference", [t], [ca.vertcat(p_r, z_r)])
    who = None if controller is None else mobile.user_controller(controller)
    if controller is not None:
        mobile.twice(controller)
        controller.reset()
    mj = mujoco_plants.DifferentialDrive(pose, dict(cfg["kobuki"]))
    tr, measured, (physics, control) = drive(mj, controller or controller_of(cfg, humans), reference, n, dt)
    tr = _user_commands(signals_on(tr.require_finite(dt), sig, measured), controller)
    if controller is not None:
        controller.reset()
    model, m_measured, _ = drive(unicycle_kinematics(pose, dt), controller or controller_of(cfg, humans), reference,
                                 n, dt)
    model = _user_commands(signals_on(model.require_finite(dt), sig, m_measured), controller)
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)
    return Ch5MujocoRun(cfg, humans, tr, rho, time.perf_counter() - t0, who, model, physics, control)


def _user_commands(tr: Trace, controller) -> Trace:
    """With a user's controller, z_c the commands it gave (not the law's at the recorded states)."""
    if controller is not None:
        tr.signals["z_c"] = np.vstack([tr.u, tr.u[-1:]])
    return tr


def inner_loop_error(tr: Trace) -> np.ndarray:
    """z - z_c per control period: the velocity measured at the end of period k against the command held over
    it (0 for the perfect inner loop)."""
    return tr.signals["z"][1:] - tr.u


def _theorem4_problem(cfg):
    """Theorem 4's region of ``cfg``: (gains, rho, humans, e, eta, x, y, v_r, omega_r) as region.theorem4 takes
    them, v_r in [c, c sqrt 2] and |omega_r| <= c of the sine path unless given."""
    reg = cfg["region"]
    kg = mobile.kinematic_gains(cfg)
    c = float(cfg["reference"]["speed"])
    v_r = (c, c * np.sqrt(2)) if reg["v_r"] is None else reg["v_r"]
    omega_r = (-c, c) if reg["omega_r"] is None else reg["omega_r"]
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)["rho"]
    return kg, rho, mobile.humans_of(cfg), reg["e"], reg["eta"], reg["x"], reg["y"], v_r, omega_r


def certify_check(cfg, options: dict | None = None, worst: dict | None = None) -> dict:
    """:func:`ricl.verify.region.certify_theorem4` over the region of :func:`region_check`."""
    return region.certify_theorem4(*_theorem4_problem(schema.parse(cfg, FIELDS)), options=options, worst=worst)


def region_check(cfg) -> Check:
    """(5.20)/(5.22) over Theorem 4's region (:func:`ricl.verify.region.theorem4`), the zones at rest."""
    cfg = schema.parse(cfg, FIELDS)
    reg = cfg["region"]
    check = region.theorem4(*_theorem4_problem(cfg), samples=int(reg["samples"]), searches=int(reg["searches"]),
                            seed=int(cfg["seed"]))
    if check.margin >= 0:
        return check
    return Check(check.margin, f"{check.detail}; {_counterexample_line(cfg, check.numbers)}", check.numbers)


def _counterexample_line(cfg, numbers: dict) -> str:
    """A ``ricl verify`` line from the worst state: the robot where the Kanayama error (4.21) to the
    reference at t = 0 is the worst e, and every zone moved rigidly with it (translated and turned by the
    heading difference, Q turned too), so that the barriers g_k and their gradients in the robot's frame are
    the worst state's; or why no run of the scenario starts there (a precondition it refuses)."""
    t = ca.SX.sym("t")
    pr0 = np.asarray(ca.Function("p_r0", [t], [mobile.configured_reference(cfg, t)[0]])(0.0)).ravel()
    e = np.array([numbers[f"at_e_{k}"] for k in ("x", "y", "theta")])
    th = pr0[2] - e[2]
    rot = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # noqa: E731
    xy = pr0[:2] - rot(th) @ e[:2]
    turn = rot(th - numbers["at_theta"])
    worst_xy = np.array([numbers["at_x"], numbers["at_y"]])
    humans = []
    for h in mobile.humans_of(cfg):    # parsed: every key with its default (a gain file may give only some)
        Q = turn @ h.Q @ turn.T
        humans.append({"center": [float(c) for c in xy + turn @ (h.motion.position(0.0) - worst_xy)],
                       "velocity": [float(v) for v in h.motion.rate(0.0)],
                       "Q": float(Q[0, 0]) if np.allclose(Q, Q[0, 0] * np.eye(2)) else Q.tolist(),
                       "radius": h.radius, "enter_radius": h.enter_radius})
    start = {"initial_pose": [float(xy[0]), float(xy[1]), float(th)],
             "eta0": [float(numbers[f"at_eta_{i}"]) for i in (1, 2, 3)], "humans": humans}
    try:
        trial = schema.parse(config.merge(SCHEMA, {**schema.plain(cfg), **start}), FIELDS)
        mobile.check_preconditions(trial, mobile.humans_of(trial), np.asarray(trial["initial_pose"], float),
                                   float(trial["horizon"]), float(trial["dt"]))
    except InputError as exc:
        return f"no run of the scenario starts there ({exc.field}: {exc.message})"
    return ("a run from there (the reference's own velocity at t = 0, the zones moved with the robot): "
            + region.verify_line("ch5-kobuki", SCHEMA, cfg, start))


def gain_documents(cfg: dict) -> list[dict]:
    """The barrier-Lyapunov kinematic law's document (zones and initial pose included), or Kanayama's."""
    return [mobile.kinematic_gain_document(cfg, cfg["v_max"], cfg["omega_max"], blf=True)]
