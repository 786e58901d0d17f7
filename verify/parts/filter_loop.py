"""The safety filters' loop: a nominal kinematic law (Kanayama's [77], chapter 5's barrier-Lyapunov law, or
Kanayama's on the social reference of 4.2.3) for the unicycle with a perfect inner loop (commands are the
velocities, as on the Kobuki of 5.6), guarded by the CBF filter of :mod:`ricl.controllers.unicycle_cbf` once per
step (zero-order hold, dt); its parameters, its run and the filter's ``ricl check`` document.  The experiment is
:mod:`ricl.verify.scenarios.cbf`; chapter 4's social scenario runs the same loop as its ``cbf-guard``
alternative.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ricl.controllers import kinematic
from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.native import NativeFunction
from ricl.ocp.proxemics import zone_function
from ricl.ocp.simulate import Trace, evaluate_signals, rk4_step
from ricl.ocp.unicycle import H_matrix, kanayama_error
from ricl.verify import config, schema
from ricl.verify.parts import barrier_loop, filter_checks, mobile, social
from ricl.verify.parts.zones import CHUNK, Stream, ZoneExtremes
from ricl.verify.schema import RUN, Field, choice, flag, pick

#: the nominal laws the filter can guard
NOMINALS = ("kanayama", "blf", "social")

SCHEMA = {
    "dt": 1e-3, "horizon": 60.0, "seed": 0, "initial_pose": [0.0, 0.0, float(np.pi / 4)],
    "v_max": 0.35, "omega_max": 0.3,
    "reference": {"speed": 0.1, "phase": 0.0},
    "humans": [{"center": [3.0, float(np.sin(3.0))], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 1.2,
                "enter_radius": None}],
    "nominal": "kanayama",
    "social": dict(social.SCHEMA["social"]), "desired": {"kind": "sine"},
    "kanayama": {"k_x": 10.0, "k_y": 64.0, "k_theta": 16.0},
    "filter": {"enabled": True, "lookahead": 0.1, "gamma": 1.0, "reverse": True},
    "compare_blf": False,
    "gains": dict(barrier_loop.SCHEMA["gains"]),
}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **pick({**RUN, **mobile.FIELDS, **barrier_loop.FIELDS, **social.FIELDS}, SCHEMA),
    "nominal": Field(None, "the nominal law the filter guards: 'kanayama' ([77]), 'blf' ((5.12)-(5.17)) or 'social' "
                           "(Kanayama's law on the (4.17) reference)", choice(*NOMINALS)),
    "desired.kind": Field(None, "for nominal = 'social': xi_d of (4.17) is the sine path of reference ('sine') or "
                                "follows humans.0 ('human')", choice("sine", "human")),
    "filter.enabled": Field(None, "run the CBF safety filter (false: the nominal law alone)", flag),
    "filter.lookahead": Field("m", "look-ahead distance of the point the barrier is placed on"),
    "filter.gamma": Field("1/s", "class-K rate gamma of the barrier condition h' >= -gamma h"),
    "filter.reverse": Field(None, "allow v < 0 (down to -v_max)", flag),
    "compare_blf": Field(None, "also run chapter 5's barrier-Lyapunov controller on the same task", flag),
}


def crowd(n: int = 10, seed: int = 4, speed: float = 0.05, radius: float = 0.45) -> list[dict]:
    """``n`` humans walking at ``speed`` [m/s] in seeded random directions, spread along the desired
    path x_r = 0.1 t, y_r = sin(x_r) over x in [1, 5.5] at up to 0.6 m from it."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(1.0, 5.5, n) + rng.uniform(-0.2, 0.2, n)
    ys = np.sin(xs) + rng.uniform(-0.6, 0.6, n)
    ang = rng.uniform(-np.pi, np.pi, n)
    return [{"center": [round(float(x), 3), round(float(y), 3)],
             "velocity": [round(float(speed * np.cos(a)), 4), round(float(speed * np.sin(a)), 4)],
             "Q": 1.0, "radius": radius, "enter_radius": None} for x, y, a in zip(xs, ys, ang, strict=True)]


@dataclass
class CbfRun:
    """A run of the loop.  ``zones``: the per-zone quantities' extremes (:class:`ricl.verify.parts.zones.ZoneExtremes`)
    by signal name, margin_robot, margin_reference, g and h_filter, kept instead of (steps, zones) signals so that a
    crowd's memory does not grow with zones x steps; the trace keeps their least values over the zones
    (``min_margin_robot``, ...)."""

    cfg: dict
    humans: list
    trace: Trace
    filt: UnicycleSafetyFilter | None
    blf: barrier_loop.Ch5Run | None
    wall_time_s: float
    zones: dict = field(default_factory=dict)


def _social_config(cfg: dict) -> dict:
    """The chapter-4 social force configuration of the same task: the sine path of ``reference`` or
    following humans.0."""
    return {"social": cfg["social"], "desired": {"kind": cfg["desired"]["kind"], "speed": cfg["reference"]["speed"]}}


def _blf_config(cfg: dict) -> dict:
    """The chapter-5 BLF scenario configuration of the same task."""
    return {**copy.deepcopy(barrier_loop.SCHEMA), **{k: copy.deepcopy(cfg[k]) for k in (
        "dt", "horizon", "seed", "initial_pose", "v_max", "omega_max", "humans", "gains", "reference")},
        "controller": "blf"}


def _loop_functions(cfg, humans):
    """Nominal law [t; s] -> z_nom and one RK4 step [s; t; z] -> s with the command held, both
    native (per-step calls from the Python loop), the signals Function for the trace, and the
    state names.  s = pose for Kanayama's law [77]; s = [pose, eta] for the chapter-5 BLF law
    (5.12)-(5.17), whose auxiliary state eta keeps its own dynamics whatever the filter does;
    s = [pose, xi_r, xi_r', theta_r] for Kanayama's law tracking the chapter-4 social force
    reference (4.17)-(4.20) of the desired path x = c t, y = sin(c t) (or of humans.0, ``desired.kind``).
    The pose comes first."""
    ref = cfg["reference"]
    t, z, par = ca.SX.sym("t"), ca.SX.sym("z", 2), ca.SX.sym("p", 1)
    p_r, z_r = mobile.configured_reference(cfg, t)
    if cfg["nominal"] == "kanayama":
        names = ["x", "y", "theta"]
        s = ca.SX.sym("s", 3)
        kn = cfg["kanayama"]
        z_nom = kinematic.kanayama(kanayama_error(p_r, s), z_r, (kn["k_x"], kn["k_y"], kn["k_theta"]))
        rhs = ca.mtimes(H_matrix(s[2]), z)
    elif cfg["nominal"] == "blf":
        names = ["x", "y", "theta", *mobile.ETA_STATES]
        s = ca.SX.sym("s", 6)
        ode5, sig5, _ = barrier_loop.loop_functions(_blf_config(cfg), humans)
        z_nom = sig5.call({"t": t, "s": s, "w": 0, "p": 0})["z_c"]
        rhs = ca.vertcat(ca.mtimes(H_matrix(s[2]), z), ode5(t, s, 0, 0)[3:6])
    else:   # "social"
        if cfg["desired"]["kind"] == "sine" and validate.number("reference.phase", ref["phase"]) != 0.0:
            raise InputError("reference.phase", "the social nominal uses the desired path of (4.46), phase 0")
        names = ["x", "y", "theta", "x_r", "y_r", "xd_r", "yd_r", "theta_r"]
        s = ca.SX.sym("s", 8)
        p_r, z_r, ref_dot, *_ = social.social_reference(_social_config(cfg), humans, t, s[3:8])
        kn = cfg["kanayama"]
        z_nom = kinematic.kanayama(kanayama_error(p_r, s[0:3]), z_r, (kn["k_x"], kn["k_y"], kn["k_theta"]))
        rhs = ca.vertcat(ca.mtimes(H_matrix(s[2]), z), ref_dot)
    nominal = NativeFunction(ca.Function(f"cbf_nominal_{cfg['nominal']}", [ca.vertcat(t, s)], [ca.densify(z_nom)]))
    ode = ca.Function("unicycle", [t, s, z, par], [rhs], ["t", "x", "u", "p"], ["xdot"])
    rk4 = rk4_step(ode, float(cfg["dt"]))
    step = NativeFunction(ca.Function(f"cbf_rk4_{cfg['nominal']}", [ca.vertcat(s, t, z)], [rk4(s, t, z, 0)]))
    sig = ca.Function("cbf_signals", [t, s, z, par], [p_r, kanayama_error(p_r, s[0:3])], ["t", "x", "u", "p"],
                      ["p_r", "e"])
    return nominal, step, sig, names


def run(cfg: dict) -> CbfRun:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    humans = mobile.humans_of(cfg)
    fc = cfg.filter
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    pose0 = np.asarray(cfg.initial_pose, float)
    nominal, step, sig, names = _loop_functions(cfg, humans)
    filt = None
    if fc["enabled"]:
        if not humans:
            raise InputError("humans", "the filter needs at least one zone (or set filter.enabled = false)")
        with config.within("filter", fc):
            filt = UnicycleSafetyFilter(humans, v_max=cfg["v_max"], omega_max=cfg["omega_max"],
                                        lookahead=fc["lookahead"], gamma=fc["gamma"], reverse=fc["reverse"])
    T = dt * np.arange(n + 1)
    X, U, Z = np.empty((n + 1, len(names))), np.empty((n, 2)), np.empty((n, 2))
    X[0] = np.concatenate([pose0, np.zeros(len(names) - 3)])
    if cfg["nominal"] == "social":  # the reference starts at the robot, with the desired velocity
        X[0, 3:] = social.initial_reference(_social_config(cfg), humans, pose0)
    record = None if filt is None else filter_checks.FilterRecord(n, filt.n_humans, rows=False)
    for k in range(n):
        Z[k] = nominal(np.concatenate(((T[k],), X[k])))
        if filt is None:
            U[k] = Z[k]
        else:
            r = filt.filter(X[k, :3], Z[k], T[k])
            record.add(r)
            U[k] = r.u
        X[k + 1] = step(np.concatenate((X[k], (T[k],), U[k])))
    tr = Trace(T, X, U, names)
    tr.signals.update(evaluate_signals(sig, tr))
    tr.signals["z_c"] = np.vstack([tr.u, tr.u[-1:]])
    tr.signals["z"] = tr.signals["z_c"]
    tr.signals["u_nom"] = Z
    zones = {}
    if filt is not None:
        zones["h_filter"] = record.finish(tr, filt.qp.constraints(X[-1, :3], T[-1], filt.parameters(T[-1]))[0])
    for key, xi, kind in (("margin_robot", tr.x[:, :2], "margin"), ("margin_reference", tr.signals["p_r"][:, :2],
                                                                     "margin"), ("g", tr.x[:, :2], "g")):
        zones[key] = _extremes(humans, xi, tr.t, kind)
        tr.signals[f"min_{key}"] = zones[key].step_min
    blf = None
    if cfg["compare_blf"]:
        blf = barrier_loop.run(_blf_config(cfg))
    return CbfRun(cfg, humans, tr, filt, blf, time.perf_counter() - t0, zones)


def _extremes(humans, xi: np.ndarray, t: np.ndarray, kind: str) -> ZoneExtremes:
    """The extremes of each zone's distance to its boundary [m] (Human.margin, ``kind`` "margin") or of its g of
    (5.9) (``kind`` "g") along a trace, evaluated a chunk of steps at a time."""
    out = Stream(len(humans))
    if not humans:
        out.add(np.zeros((t.size, 0)))
        return out.done()
    f = zone_function(humans, kind)
    mapped = {}
    for a in range(0, t.size, CHUNK):
        e = min(a + CHUNK, t.size)
        fn = mapped.setdefault(e - a, f.map(e - a))
        out.add(np.asarray(fn(xi[a:e].T, t[None, a:e])).reshape(len(humans), e - a).T)
    return out.done()


def gain_documents(cfg: dict) -> list[dict]:
    """The filter's document when it is enabled (the nominal law is Kanayama's, no condition)."""
    f = cfg["filter"]
    if not f["enabled"]:
        return []
    return [{"controller": "cbf-unicycle",
             "gains": {"humans": cfg["humans"], "v_max": cfg["v_max"], "omega_max": cfg["omega_max"],
                       "lookahead": f["lookahead"], "gamma": f["gamma"]},
             "state": {"initial_pose": cfg["initial_pose"]}}]
