"""The social loop of chapter 4 (4.2-4.4): the target social force model (4.17) of :mod:`ricl.verify.parts.social`
generates the reference xi_r from the desired trajectory xi_d and the proxemics field of the humans; the robot
tracks it with the tracking loop's controllers (:mod:`ricl.verify.parts.tracking`), on ricl's model (4.9) or, with
``plant = 'mujoco'``, the factory's controllers on a MuJoCo two-wheeled base.  Its parameters, its run (and ricl's
laws beside it, ``compare``), the run's summary and the sweep over alpha.  xi_r(0) is the robot's initial position
when ``initial_pose`` is given (else xi_d(0)), xi_r'(0) = xi_d'(0).  State s = [xi_r (2), xi_r' (2), theta_r,
robot (12)].  The experiments are :mod:`ricl.verify.scenarios.ch4_social` and
:mod:`ricl.verify.scenarios.ch4_alpha`.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ricl.ocp import mujoco_plants, validate
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.simulate import Simulator, Trace
from ricl.verify import schema
from ricl.verify.parts import filter_loop, mobile, plant_gap, social, tracking
from ricl.verify.schema import Field, choice, names_among, optional, pose, positive, values

#: ricl's laws, run beside the thesis's least-squares (4.30) on the same task when ``compare`` names them
ALTERNATIVES = ("kanayama-saturated", "cbf-guard")

#: the MuJoCo-only numbers of the base (the robot's m0, I0, l, r come from the ``robot`` table)
LUMIBOT_EXTRA = {k: v for k, v in mujoco_plants.LUMIBOT.items()
                 if k not in ("mass", "yaw_inertia", "wheel_base", "wheel_radius")}

SCHEMA = {**tracking.SCHEMA,
          "initial_pose": None, **copy.deepcopy(social.SCHEMA),
          "humans": [{"center": [3.0, float(np.sin(3.0))], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 1.2,
                      "enter_radius": None}],
          "alpha_values": [0.0, 0.5, 1.0, 2.0], "compare": list(ALTERNATIVES), "plant": "model",
          "lumibot": dict(LUMIBOT_EXTRA)}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **tracking.FIELDS, "humans": mobile.FIELDS["humans"],
    "initial_pose": Field(None, "the robot's initial pose [x m, y m, theta rad] (null: at xi_d(0), heading along it)",
                          optional(pose())),
    **social.FIELDS,
    "alpha_values": Field(None, "the alphas of the alpha sweep (4.4 case 1), as social.alpha, at most 20",
                          values(20)),
    "compare": Field(None, "ricl's laws run beside the thesis's (4.30) on the same task: 'kanayama-saturated' "
                           "(Kanayama's law [77] as z_0 inside (4.26)-(4.27), the same inner loop), 'cbf-guard' "
                           "(Kanayama's law on the same reference (4.17) guarded by the CBF filter of cbf-keepout, "
                           "commands = velocities)", names_among(*ALTERNATIVES)),
    "plant": Field(None, "'model': ricl's reduced model (4.9); 'mujoco': the factory's controllers on a MuJoCo "
                   "two-wheeled base among the humans as bodies and, beside it, on the model",
                   choice("model", "mujoco", what=" (ricl's model (4.9), or MuJoCo's base)")),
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
class SocialRun:
    cfg: dict
    humans: list
    trace: Trace
    wall_time_s: float
    #: ricl's laws on the same task, by name (``compare``): SocialRun or filter_loop.CbfRun
    alternatives: dict = field(default_factory=dict)
    controller: str | None = None   # the user's controller that drove the run (None: the scenario's own law)


@dataclass
class SocialMujocoRun(SocialRun):
    """The run on MuJoCo (``plant = 'mujoco'``): the trace is the MuJoCo base's, ``model`` the same factory
    controllers' run on ricl's model (4.9), and the time [s] spent in the physics and in the controllers."""

    model: Trace | None = None
    physics_s: float = 0.0
    controller_s: float = 0.0

    def inner_loop_error(self, tr: Trace) -> np.ndarray:
        """e_z = z - z_c at every sample of the run ``tr``, the dynamic law's tracking error."""
        return tr.signals["e_z"]


def loop_functions(cfg, humans):
    """The social loop: the reference of the social force model (4.2.3) as a block ``ref`` [x_r, y_r, xd_r, yd_r,
    theta_r], the robot tracking it (:func:`ricl.verify.parts.tracking.robot_loop`); (ode, signals, state names)."""
    loop = Loop()
    ref_state = loop.state("ref", ["x_r", "y_r", "xd_r", "yd_r", "theta_r"])
    t, xr = loop.t, ref_state[0:2]
    p_r, z_r, ref_dot, xd, xd_d, f_i = social.social_reference(cfg, humans, t, ref_state)
    loop.rate("ref", ref_dot)
    robot_xy = tracking.robot_loop(cfg, loop, p_r, z_r)["p"][0:2]
    loop.signal(xi_d=xd, f_i=f_i,
                margin_reference=ca.vertcat(*[h.margin(xr, t) for h in humans]) if humans else ca.SX.zeros(0),
                margin_robot=ca.vertcat(*[h.margin(robot_xy, t) for h in humans]) if humans else ca.SX.zeros(0),
                human=ca.vertcat(*[h.position(t) for h in humans]) if humans else ca.SX.zeros(0))
    return *loop.functions("social"), loop.state_names


def run(cfg: dict, controller=None) -> SocialRun:
    """The social loop of ``cfg``; ``controller``: a user's kinematic controller (``step(t, pose, p_r, z_r, dt) ->
    z_c``) in place of the scenario's kinematic law (:func:`_run_user`)."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    schema.unused(cfg, "lumibot", SCHEMA["lumibot"], "MuJoCo base", "plant", "mujoco")
    if cfg["plant"] == "mujoco":
        return _run_mujoco(cfg, controller)
    if controller is not None:
        return _run_user(cfg, controller)
    humans = mobile.humans_of(cfg)
    ode, sig, names = loop_functions(cfg, humans)
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    if cfg.initial_pose is None:
        ref0 = social.initial_reference(cfg, humans)
        pose = ref0[[0, 1, 4]]
    else:  # the reference starts where the robot does, moving with the desired velocity
        pose = np.asarray(cfg.initial_pose, float)
        ref0 = social.initial_reference(cfg, humans, pose)
    sim = Simulator(ode, dt, names, jit=True, signals=sig)
    tr = sim.run(np.concatenate([ref0, pose, np.zeros(2), np.asarray(cfg.eta0, float), np.zeros(4)]),
                 n).require_finite(dt)
    if not np.all(np.isfinite(tr.x)):
        raise InputError("social", "the social force model diverged (a reference started inside a zone, or "
                         "dt is too coarse for m delta)")
    for key in ("margin_reference", "margin_robot"):
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    alternatives = {name: _alternative(name, schema.plain(cfg), pose) for name in _compared(cfg)}
    return SocialRun(cfg, humans, tr, time.perf_counter() - t0, alternatives)


def _compared(cfg) -> list[str]:
    """The alternatives of ``compare``, none when the run is itself one of ricl's laws."""
    names = cfg["compare"] if isinstance(cfg["compare"], list) else [cfg["compare"]]
    return [] if cfg["nominal"] != "least-squares" else list(dict.fromkeys(names))


def _alternative(name: str, cfg: dict, pose: np.ndarray):
    """ricl's law ``name`` on the task of ``cfg``, from the same pose."""
    if name == "kanayama-saturated":
        return run({**copy.deepcopy(cfg), "nominal": "kanayama", "compare": []})
    d = cfg["desired"]
    return filter_loop.run({**copy.deepcopy(filter_loop.SCHEMA), **{k: copy.deepcopy(cfg[k]) for k in (
        "dt", "horizon", "seed", "v_max", "omega_max", "humans", "social", "kanayama")},
        "initial_pose": pose.tolist(), "nominal": "social", "desired": {"kind": d["kind"]},
        "reference": {"speed": d["speed"], "phase": 0.0}})


def _plant_signals(tr: Trace, sig: ca.Function, measured: dict, user: bool = False) -> Trace:
    """The family's signals on a trace of :func:`ricl.verify.parts.torque_loop.drive`; with ``user`` z_c (and
    e_z = z - z_c) the commands the user's controller gave, not the scenario's law's at the recorded states."""
    applied = tr.signals.pop("z_c")
    tr = plant_gap.with_signals(tr, sig, measured, ("margin_reference", "margin_robot"))
    tr.signals["tau_applied"] = np.vstack([tr.u, tr.u[-1:]])
    if user:
        tr.signals["z_c"], tr.signals["e_z"] = applied, tr.signals["z"] - applied
    return tr


def _run_user(cfg, controller) -> SocialRun:
    """A user's kinematic controller in the scenario (:func:`run`): the social reference planned as in the run, the
    user's z_c turned into tau by the scenario's robust dynamic law (the factory's, ``inner = 'dynamic'``) on ricl's
    reduced model (4.9), or held on the perfect inner loop (``inner = 'perfect'``), through the loop of
    :mod:`ricl.verify.parts.torque_loop`; the trace in the family's format, the thesis's law's claims
    precondition-failed."""
    from ricl.ocp.plant import unicycle_dynamics, unicycle_kinematics
    from ricl.ocp.unicycle import RobotParameters
    from ricl.verify.parts.torque_loop import drive

    who = mobile.user_controller(controller)
    t0 = time.perf_counter()
    humans = mobile.humans_of(cfg)
    _, sig, _ = loop_functions(cfg, humans)
    dt = float(cfg["dt"])
    n = validate.steps("horizon", cfg["horizon"], dt)
    ref0 = social.initial_reference(cfg, humans)
    pose = ref0[[0, 1, 4]] if cfg["initial_pose"] is None else np.asarray(cfg["initial_pose"], float)
    reference, targets = social_targets(cfg, humans, pose, n, dt)
    if cfg["inner"] == "dynamic":
        plant, dyn = unicycle_dynamics(RobotParameters(**cfg["robot"]), pose, dt), tracking.controllers_of(cfg)[1]
    else:
        plant, dyn = unicycle_kinematics(pose, dt), None
    tr, measured, _ = drive(plant, controller, dyn, reference, targets, humans, dt, SOURCE)
    tr = _plant_signals(tr.require_finite(dt), sig, measured, user=True)
    alternatives = {name: _alternative(name, schema.plain(cfg), pose) for name in _compared(cfg)}
    return SocialRun(cfg, humans, tr, time.perf_counter() - t0, alternatives, who)


def social_targets(cfg, humans, pose, n: int, dt: float):
    """The social reference (4.17)-(4.20) alone (it does not depend on the robot): its state and [p_r, z_r]
    at every sample."""
    t, rs = ca.SX.sym("t"), ca.SX.sym("r", 5)
    p_r, z_r, ref_dot, *_ = social.social_reference(cfg, humans, t, rs)
    ode = ca.Function("social_reference", [t, rs, ca.SX.sym("w", 1), ca.SX.sym("p", 1)], [ref_dot])
    ref0 = social.initial_reference(cfg, humans, None if cfg["initial_pose"] is None else pose)
    R = Simulator(ode, dt, jit=True).run(ref0, n).require_finite(dt)
    out = ca.Function("targets", [t, rs], [ca.vertcat(p_r, z_r)])
    return R.x, np.asarray(out.map(n + 1)(R.t[None, :], R.x.T), float).T


#: the MuJoCo base's parameters that the robot table sets (mj-ch4-lumibot), by the base's key
#: the keys that set the social reference (4.17) the loops' controllers follow: the desired path, the social forces
#: and the humans whose zones push it
SOURCE = "desired, social, humans"
FROM_ROBOT = {"lumibot.mass": "robot.m0", "lumibot.yaw_inertia": "robot.I0", "lumibot.wheel_base": "robot.l",
              "lumibot.wheel_radius": "robot.r"}


def _run_mujoco(cfg, controller=None) -> SocialMujocoRun:
    """4.4-4.5 on a plant ricl did not write: the social reference (4.17) planned by ricl (as on the robot's
    computer), the factory's ``saturated-kinematic`` (or a user's kinematic controller, reset between the runs) and
    ``robust-dynamic`` turning it into tau (z_c' the backward difference of the commands, 0 at the first step), the
    wheel motors of a MuJoCo two-wheeled base (:class:`ricl.ocp.mujoco_plants.DifferentialDrive`, torque actuation)
    among the humans as moving bodies; and the same controllers on ricl's reduced model (4.9) through the same loop
    (:mod:`ricl.verify.parts.torque_loop`)."""
    from ricl.ocp.plant import unicycle_dynamics
    from ricl.ocp.unicycle import RobotParameters
    from ricl.verify.parts.torque_loop import drive

    t0 = time.perf_counter()
    mujoco_plants.require()
    if cfg["compare"]:
        raise InputError("compare", "ricl's laws run beside the thesis's on ricl's model; give compare = [] with "
                                    "plant = 'mujoco'")
    if cfg["nominal"] != "least-squares" and controller is None:
        raise InputError("nominal", "the factory's saturated-kinematic controller runs (4.30) ('least-squares')")
    who = None if controller is None else mobile.user_controller(controller)
    if controller is not None:
        mobile.twice(controller)
    if cfg["inner"] != "dynamic":
        raise InputError("inner", "the MuJoCo base is torque-driven: the dynamic inner loop runs ('dynamic')")
    humans = mobile.humans_of(cfg)
    _, sig, _ = loop_functions(cfg, humans)
    dt = float(cfg["dt"])
    n = validate.steps("horizon", cfg["horizon"], dt)
    mujoco_plants.check_timestep("lumibot.timestep", cfg["lumibot"]["timestep"], dt)
    ref0 = social.initial_reference(cfg, humans)
    pose = ref0[[0, 1, 4]] if cfg["initial_pose"] is None else np.asarray(cfg["initial_pose"], float)
    reference, targets = social_targets(cfg, humans, pose, n, dt)
    rb = cfg["robot"]
    params = {**dict(cfg["lumibot"]), "mass": rb["m0"], "yaw_inertia": rb["I0"], "wheel_base": rb["l"],
              "wheel_radius": rb["r"]}
    with_radius = [h.radius for h in humans]
    try:
        mj = mujoco_plants.DifferentialDrive(pose, params, actuation="torque", humans=with_radius)
    except InputError as exc:   # the base's mass, inertia and wheels are the robot table's: named by its keys
        fields = [FROM_ROBOT.get(f, f) for f in exc.field.split(", ")]
        raise InputError(", ".join(fields + (["robot"] if exc.field == "lumibot" else [])), exc.message) from None
    user = controller is not None

    def controllers():   # fresh for each plant
        kin, dyn = tracking.controllers_of(cfg)
        if user:
            controller.reset()
        return (controller if user else kin), dyn

    tr, measured, (physics, control) = drive(mj, *controllers(), reference, targets, humans, dt, SOURCE)
    tr = _plant_signals(tr.require_finite(dt), sig, measured, user)
    model, m_measured, _ = drive(unicycle_dynamics(RobotParameters(**rb), pose, dt), *controllers(), reference,
                                 targets, humans, dt, SOURCE)
    model = _plant_signals(model.require_finite(dt), sig, m_measured, user)
    return SocialMujocoRun(cfg, humans, tr, time.perf_counter() - t0, {}, who, model, physics, control)


def gap(r: SocialMujocoRun) -> dict:
    """:func:`ricl.verify.parts.plant_gap.gap` of the two runs, and the largest wheel torque applied."""
    lim = float(r.cfg["lumibot"]["torque_limit"])
    rr, ll = r.cfg["robot"]["r"], r.cfg["robot"]["l"]
    u = r.trace.u
    wheels = np.column_stack([rr / 2 * u[:, 0] - rr / ll * u[:, 1], rr / 2 * u[:, 0] + rr / ll * u[:, 1]])
    return {**plant_gap.gap(r.trace, r.model, r.inner_loop_error(r.trace), r.inner_loop_error(r.model)),
            "max_wheel_torque_asked": float(np.abs(wheels).max()),
            "saturated_steps": int(np.sum(np.abs(wheels).max(axis=1) > lim)), "torque_limit": lim}


def _mujoco_summary(r: SocialMujocoRun) -> dict:
    s = _summary(r)
    horizon = float(r.trace.t[-1])
    return {**{k: v for k, v in s.items() if k != "compare"}, "gap": gap(r), "physics_s": r.physics_s,
            "controller_s": r.controller_s, "real_time_factor": horizon / r.wall_time_s}


def summary(r: SocialRun) -> dict:
    return _mujoco_summary(r) if isinstance(r, SocialMujocoRun) else _summary(r)


def _summary(r: SocialRun) -> dict:
    tr = r.trace
    err = np.linalg.norm(tr.x[:, 0:2] - tr.x[:, 5:7], axis=1)
    z, zc = tr.signals["z"], tr.signals["z_c"]
    k = np.array([r.cfg["v_max"], r.cfg["omega_max"]])
    mr, mb = tr.signals["margin_robot"], tr.signals["margin_reference"]
    dev = np.linalg.norm(tr.x[:, 0:2] - tr.signals["xi_d"], axis=1)
    return {"min_zone_margin_robot": float(mr.min()) if mr.size else None,
            "min_zone_margin_reference": float(mb.min()) if mb.size else None,
            "min_zone_margin_robot_per_human": mr.min(axis=0).tolist() if mr.size else [],
            "min_zone_margin_reference_per_human": mb.min(axis=0).tolist() if mb.size else [],
            "max_abs_v_c": float(np.abs(zc[:, 0]).max()), "max_abs_omega_c": float(np.abs(zc[:, 1]).max()),
            "max_abs_v": float(np.abs(z[:, 0]).max()), "max_abs_omega": float(np.abs(z[:, 1]).max()),
            "final_tracking_error": float(err[-1]), "rms_tracking_error": float(np.sqrt(np.mean(err**2))),
            "max_deviation_from_desired": float(dev.max()), "min_barrier_g": None,
            "max_velocity_ratio": float(np.max(np.abs(z) / k)),
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s,
            "compare": {name: _side(x) for name, x in r.alternatives.items()}}


def _side(x) -> dict:
    """What a user compares between laws on the same task."""
    tr = x.trace
    mr, mb = (mobile.zone_extremes(tr, key, getattr(x, "zones", None)) for key in ("margin_robot", "margin_reference"))
    ref = tr.x[:, 0:2] if isinstance(x, SocialRun) else tr.signals["p_r"][:, 0:2]
    robot = tr.x[:, 5:7] if isinstance(x, SocialRun) else tr.x[:, 0:2]
    err = np.linalg.norm(ref - robot, axis=1)
    zc = tr.signals["z_c"]
    return {"min_zone_margin_robot": mr.min() if mr.zones else None,
            "min_zone_margin_reference": mb.min() if mb.zones else None,
            "rms_tracking_error": float(np.sqrt(np.mean(err**2))),
            "max_abs_v_c": float(np.abs(zc[:, 0]).max()), "max_abs_omega_c": float(np.abs(zc[:, 1]).max()),
            "wall_time_s": x.wall_time_s}




def alpha_sweep(cfg: dict) -> list:
    """Runs of ``cfg`` for every alpha of ``alpha_values`` (for the trend claim)."""
    alphas = [validate.positive(f"alpha_values.{i}", a, allow_zero=True)
              for i, a in enumerate(validate.vector("alpha_values", cfg["alpha_values"]).tolist())]
    runs = []
    for a in alphas:
        c = copy.deepcopy(cfg)
        c["social"]["alpha"] = a
        c["compare"] = []
        runs.append(run(c))
    return runs


#: every run uses the tracking loop's controllers
gain_documents = tracking.gain_documents
