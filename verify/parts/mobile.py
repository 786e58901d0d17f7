"""What the mobile-robot scenarios of chapters 4 and 5 and the safety filters share: the reference
path (4.46)/(5.6), the humans' zones, the velocity-limit and keep-out checks, the summary fields
(README, "JSON fields"), Theorem 4's preconditions, the kinematic gain claims (4.33)/(4.34), and the ``ricl check``
documents of the kinematic law.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from ricl.controllers import kinematic
from ricl.ocp import proxemics, validate
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.proxemics import Human, humans_from_tables
from ricl.ocp.simulate import Trace, rk4
from ricl.ocp.unicycle import H_matrix, kanayama_error, sine_reference
from ricl.verify import config
from ricl.verify.claims import Check, Claim
from ricl.verify.parts.zones import ZoneExtremes
from ricl.verify.schema import Field, nonnegative, number, pose, positive, vector

#: what the mobile-robot parameters mean (:mod:`ricl.verify.schema`)
#: the simulation's names of the auxiliary state eta (4.27)/(5.12), one per component of e = [e_x, e_y, e_theta]
#: (the controller's signal ``eta`` is the same vector, written as the columns eta0..eta2)
ETA_STATES = ["eta_x", "eta_y", "eta_theta"]

FIELDS = {
    "initial_pose": Field(None, "the robot's initial pose [x m, y m, theta rad]", pose()),
    "v_max": Field("m/s", "command limit k_1 on |v_c|, (4.24)/(5.6)", positive),
    "omega_max": Field("rad/s", "command limit k_2 on |omega_c|, (4.24)/(5.6)", positive),
    "reference.speed": Field("m/s", "c of the sine path x_r = c t, y_r = sin(c t + phase), (4.46)/(5.6)", positive),
    "reference.phase": Field("rad", "phase of the sine path (4.46)/(5.6)", number),
    "humans": Field(None, "the humans: tables {center [m], velocity [m/s], Q (shape of the zone, (5.9)), radius [m] "
                          "(the zone kept out of), enter_radius [m] (the zone entered, field (4.15)) or null}",
                    lambda key, value: humans_from_tables(value, key) and None),
    "controller": Field(None, "the kinematic law: the chapter's own, or 'kanayama' ([77], no limits)"),
    "eta0": Field("1", "initial state eta(0) of the auxiliary system (4.27)/(5.12) (0 in the thesis)", vector(3)),
    "gains.L1": Field("1/s", "L_1 of the auxiliary system (4.27)/(5.12) (a scalar is that multiple of I)"),
    "gains.L2": Field("1/s", "L_2 of (4.30)/(5.17), the decay of e"),
    "gains.L3": Field("1/s", "L_3 of (4.30)/(5.17), the coupling to eta"),
    "gains.chi": Field("1", "dead zone chi of the auxiliary system (4.27)/(5.12)"),
    "kanayama.k_x": Field("1/s", "k_x of Kanayama's law [77]", positive),
    "kanayama.k_y": Field("1/m^2", "k_y of Kanayama's law [77]", positive),
    "kanayama.k_theta": Field("1/m", "k_theta of Kanayama's law [77]", positive),
    "robot.m0": Field("kg", "the robot's mass m_0 (5.5)", positive),
    "robot.I0": Field("kg m^2", "the robot's yaw inertia I_0 (5.5)", positive),
    "robot.l": Field("m", "wheel separation l (5.5)", positive),
    "robot.r": Field("m", "wheel radius r (5.5)", positive),
    "robot.friction_v": Field("N s/m", "viscous friction on v (not in the thesis; 0 as in 5.5)", nonnegative),
    "robot.friction_omega": Field("N m s", "viscous friction on omega (not in the thesis; 0 as in 5.5)",
                                  nonnegative),
}


def kinematic_gains(cfg: dict) -> kinematic.SaturatedGains:
    """The saturated kinematic gains (4.24)-(4.30) of a mobile scenario's ``gains`` table and its limits ``v_max``,
    ``omega_max``; a bad entry of the table is named ``gains.<key>``."""
    with config.within("gains", cfg["gains"]):
        return kinematic.SaturatedGains.from_table(cfg["gains"], cfg["v_max"], cfg["omega_max"])


def user_controller(controller) -> str:
    """What a run driven by the user's kinematic ``controller`` says drove it; refuses an object without
    ``step(t, pose, p_r, z_r, dt) -> [v, omega]``."""
    if not callable(getattr(controller, "step", None)):
        raise InputError("controller", f"needs step(t, pose, p_r, z_r, dt) -> [v, omega]; got a "
                                       f"{type(controller).__name__} without step")
    return f"the user's controller {getattr(controller, 'name', None) or type(controller).__name__}"


def twice(controller) -> None:
    """Refuse a user's controller that cannot run a second time from its start (a MuJoCo scenario runs it on
    MuJoCo and then on ricl's model): it needs ``reset()``."""
    if not callable(getattr(controller, "reset", None)):
        raise InputError("controller", "runs on MuJoCo and then on ricl's model, so it needs reset() (back to its "
                                       f"initial state); a {type(controller).__name__} has none")


def configured_reference(cfg: dict, t):
    """(4.46)/(5.6) from the ``reference`` table {speed, phase} (checked by :data:`FIELDS`): p_r, z_r at
    (symbolic) time t."""
    ref = cfg["reference"]
    return sine_reference(t, float(ref["speed"]), float(ref["phase"]))


def kinematic_block(loop: Loop, kin, pose, p_r, z_r, residual: str, parameters=None) -> tuple:
    """The kinematic controller ``kin`` (a factory object) in ``loop``: its law on the robot's ``pose`` tracking
    ``p_r``, ``z_r``, its eta the block ``eta`` (:data:`ETA_STATES`).  A law without eta (Kanayama's) leaves the
    block where it starts, with V1 of (4.28) and the residual signal ``residual`` 0.  ``parameters``: the law's
    (:class:`ricl.ocp.loop.Law`).  Returns (z_c, the law's signals, eta)."""
    if kin.law.state.numel():
        z_c, out = loop.law("eta", kin.law, ETA_STATES, parameters=parameters, pose=pose, p_r=p_r, z_r=z_r)
        return z_c, out, loop.state_of("eta")
    eta = loop.state("eta", ETA_STATES, rate=ca.SX.zeros(3))
    z_c, _, out = kin.law(loop.t, ca.SX.zeros(0), pose=pose, p_r=p_r, z_r=z_r)
    return z_c, {**out, "V1": kinematic.lyapunov(out["e"], eta), residual: ca.SX(0)}, eta


def reference_ranges(cfg: dict, horizon: float, n: int = 4001) -> dict:
    """[low, high] of v_r, omega_r and their time derivatives a_v, a_omega along the configured reference
    over [0, horizon] (``n`` samples; the derivatives by differentiation of z_r in t)."""
    t = ca.SX.sym("t")
    z_r = configured_reference(cfg, t)[1]
    f = ca.Function("z_r", [t], [ca.vertcat(z_r, ca.jacobian(z_r, t))])
    Z = np.asarray(f.map(n)(np.linspace(0.0, horizon, n)))
    return {k: [float(Z[i].min()), float(Z[i].max())] for i, k in enumerate(("v_r", "omega_r", "a_v", "a_omega"))}


def gain_condition(factor: float, label: str):
    def check(r) -> Check:
        g = r.cfg["gains"]
        L = [validate.square(k, g[k], 3) for k in ("L1", "L2", "L3")]
        c = kinematic.rho_condition(*L, factor=factor)
        if not c["holds"]:
            return Check(c["rho"], f"{label}: no sigma > 0 makes both minima positive (best rho {c['rho']:.4g})", c)
        lo, hi = c["sigma_interval"]
        return Check(c["rho"], f"{label}: holds for sigma in ({lo:.4g}, {hi:.4g}); best sigma {c['sigma_best']:.4g} "
                     f"gives rho = {c['rho']:.4g}", c)
    return check


def velocity_limits(r) -> Check:
    """|v_c| <= k_1 and |omega_c| <= k_2 along the run (the commands of (4.24)/(4.26), (5.6)/(5.8))."""
    zc = r.trace.signals["z_c"]
    mv, mw = float(np.abs(zc[:, 0]).max()), float(np.abs(zc[:, 1]).max())
    kv, kw = r.cfg["v_max"], r.cfg["omega_max"]
    return Check(min(kv - mv, kw - mw), f"max |v_c| = {mv:.4f} m/s (limit {kv}), max |omega_c| = {mw:.4f} rad/s "
                 f"(limit {kw}) over {zc.shape[0]} steps", {"max_abs_v_c": mv, "max_abs_omega_c": mw})


def gain_claims(chapter: int) -> list[Claim]:
    """The kinematic gain conditions of ``chapter``: the printed form ((4.34) or (5.21)), a finding where
    it differs from what the proof needs, and the proof's ((4.33) or (5.20)), which Theorems 2 and 4 use.
    They apply where the chapter's own law runs on the gains (not on a Kanayama twin)."""
    printed, proof = ("(4.34)", "(4.33)") if chapter == 4 else ("(5.21)", "(5.20)")
    law = "saturated" if chapter == 4 else "blf"
    applies = lambda r: r.cfg["controller"] == law   # noqa: E731
    return [
        Claim(f"ch{chapter}.gains-{printed.strip('()')}", printed, f"the gains satisfy {printed} as printed for some "
              "sigma", "rho > 0", gain_condition(1.0, f"{printed} as printed"), kind="finding", applies=applies,
              law=True, strict=True),
        Claim(f"ch{chapter}.gains-{proof.strip('()')}", proof, f"the gains satisfy the conditions {proof} implies "
              "(factor 0.5)", "rho > 0", gain_condition(0.5, proof), applies=applies, strict=True, law=True),
    ]


def auxiliary_active(r) -> Check:
    """max |eta| along the run, with the saturation's effect max |z_c - z_0| that the auxiliary system of
    (4.27)/(5.12) exists to compensate."""
    eta, dz = r.trace.signals["eta"], r.trace.signals["z_c"] - r.trace.signals["z_0"]
    m_eta, m_dz = float(np.abs(eta).max()), float(np.abs(dz).max())
    chi, eta0 = float(r.cfg["gains"]["chi"]), [float(x) for x in r.cfg["eta0"]]
    return Check(m_eta, f"max |eta| = {m_eta:.3g} while the saturation changes the command by up to "
                 f"{m_dz:.3g}; eta(0) = {eta0}, chi = {chi:g}: eta' = 0 while ||eta|| < chi, so from "
                 "||eta(0)|| < chi the auxiliary system never switches on", {"max_abs_eta": m_eta, "max_abs_dz": m_dz})


def _saturation_acts(r) -> str | None:
    dz = r.trace.signals["z_c"] - r.trace.signals["z_0"]
    return None if np.abs(dz).max() > 0 else "the saturation never changes the command: nothing to compensate"


def auxiliary_claim(chapter: int) -> Claim:
    """The auxiliary system (4.27)/(5.12) is meant to compensate the saturation: with the thesis's eta(0) = 0
    and ||eta|| < chi it stays 0 (a finding about the text), where the chapter's law runs."""
    law, eq = ("saturated", "(4.27)") if chapter == 4 else ("blf", "(5.12)")
    return Claim(f"ch{chapter}.auxiliary-active", eq, f"the auxiliary system {eq} switches on where the saturation "
                 "acts", "max |eta| > 0", auxiliary_active, _saturation_acts, kind="finding",
                 applies=lambda r: r.cfg["controller"] == law, strict=True, law=True)


def unconstrained_baseline(kind: str):
    """The kind of a claim that is ``kind`` on the chapter's law, a baseline on Kanayama's unconstrained law [77],
    whose violation is the expected result, and ricl's target on a user's controller (the same limits)."""
    return lambda r: "ricl" if getattr(r, "controller", None) else (
        "baseline" if r.cfg.get("controller") == "kanayama" else kind)


def off_reference(r) -> str | None:
    """The exponential bounds need V1(0) > 0: from V1(0) = 0 they ask V1 to stay exactly 0, which round-off
    decides, not the law."""
    V0 = float(r.trace.signals["V1"][0])
    return None if V0 > 0 else f"V1(0) = {V0:g}: the run starts on its reference, so the bound only asks V1 = 0"


def positive_rate(r, proof: str) -> str | None:
    """Theorems 2 and 4 assume gains that meet ``proof`` ((4.33) or (5.20)) for some sigma, i.e. a rate rho > 0;
    ``r.rho`` is :func:`ricl.controllers.kinematic.rho_condition` of the run's gains."""
    rho = r.rho["rho"]
    return None if rho > 0 else (f"the gains meet {proof} for no sigma: the best rate is rho = {rho:.4g} <= 0, so "
                                 "the theorem asserts nothing")


def decay_excess(V1: np.ndarray, t: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """The exponential bound V1(0) e^(-rho t) of Theorems 2 and 4 ((4.33), (5.22)) along a run, and V1's
    excess over it relative to V1(0) > 0 (:func:`off_reference`), for t > 0: at t = 0 the bound holds
    with equality by construction (-inf there)."""
    bound = V1[0] * np.exp(-rho * t)
    excess = (V1 - bound) / V1[0]
    excess[0] = -np.inf
    return bound, excess


#: the times t* at which the least V1 any admissible command reaches is compared with the bound
ATTAINABLE_TIMES = (0.2, 0.5, 1.0)


_REACHABLE: dict = {}
#: the most NLPs of :func:`reachable_V1` kept built in a process
REACHABLE_CACHE = 16


def reachable_V1(cfg: dict, pose0, times, candidate, humans=(), intervals: int = 15) -> np.ndarray:
    """For each t* of ``times``: the least V1(t*) = candidate(e, p, t*, humans) (with eta = 0, where the
    thesis's auxiliary system stays) that any command with |v| <= v_max, |omega| <= omega_max, piecewise
    constant on ``intervals`` steps, reaches from ``pose0`` on the path (4.46)/(5.6): an NLP (IPOPT) over
    the RK4 kinematics (4.1), built once per path, limits, zones and candidate. A lower bound on what
    Theorems 2 and 4 ask of their laws."""
    ref = cfg["reference"]
    key = (float(ref["speed"]), float(ref["phase"]), float(cfg["v_max"]), float(cfg["omega_max"]), candidate,
           tuple((type(h.motion).__name__, tuple(h.motion.parameters()), h.Q.tobytes(), h.radius) for h in humans),
           intervals)
    if key not in _REACHABLE:
        t = ca.SX.sym("t")
        p_r = ca.Function("p_r", [t], [configured_reference(cfg, t)[0]])
        opti = ca.Opti()
        Z, ts, p0 = opti.variable(2, intervals), opti.parameter(), opti.parameter(3)
        p, h = p0, ts / intervals
        for k in range(intervals):
            p = rk4(lambda _, q, k=k: ca.mtimes(H_matrix(q[2]), Z[:, k]), 0, p, h)
        V1 = candidate(kanayama_error(p_r(ts), p), p, ts, humans)
        opti.minimize(V1)
        opti.subject_to(opti.bounded(-cfg["v_max"], Z[0, :], cfg["v_max"]))
        opti.subject_to(opti.bounded(-cfg["omega_max"], Z[1, :], cfg["omega_max"]))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        if len(_REACHABLE) >= REACHABLE_CACHE:   # a sweep over zones builds one per sample: keep the newest
            del _REACHABLE[next(iter(_REACHABLE))]
        _REACHABLE[key] = (opti, ts, p0, V1)
    opti, ts, p0, V1 = _REACHABLE[key]
    opti.set_value(p0, np.asarray(pose0, float))
    out = []
    for tk in times:
        opti.set_value(ts, tk)
        out.append(float(opti.solve().value(V1)))
    return np.array(out)


def attainable(candidate, proof: str):
    """The finding that decides whether a Theorem's bound V1(t) <= V1(0) e^(-rho t) can be met at all: the
    bound against the least V1 any admissible command reaches (:func:`reachable_V1`), at ATTAINABLE_TIMES.
    ``candidate(e, p, t, humans)`` is the Theorem's V1 with eta = 0 (a module-level function: it keys the
    NLP's cache)."""
    def check(r) -> Check:
        times = np.array(ATTAINABLE_TIMES)
        V0, rho = float(r.trace.signals["V1"][0]), r.rho["rho"]
        least = reachable_V1(r.cfg, r.trace.x[0, :3], times, candidate, getattr(r, "humans", ()))
        bound = V0 * np.exp(-rho * times)
        k = int(np.argmin(bound - least))
        return Check(float((bound[k] - least[k]) / max(V0, np.finfo(float).tiny)),
                     f"at t = {times[k]:g} s no command within the limits (piecewise constant on 15 steps) gets V1 "
                     f"below {least[k]:.3g}, and {proof}'s "
                     f"bound is {bound[k]:.3g} (V1(0) = {V0:.3g}, rho = {rho:.4g})"
                     + (": infeasible as stated" if least[k] > bound[k] else ""),
                     {"t": times.tolist(), "least_V1": least.tolist(), "bound": bound.tolist()})
    return check


def humans_of(cfg: dict) -> list[Human]:
    """The humans of a scenario's ``humans`` table list."""
    return humans_from_tables(cfg["humans"])


def check_preconditions(cfg: dict, humans, pose: np.ndarray, horizon: float, dt: float) -> None:
    """Theorem 4's preconditions, refused before any run: g(xi(0)) > 0 for every zone, and
    Assumption 1, (5.10), the reference outside every zone at every step of the horizon (moving zones
    included)."""
    for i, h in enumerate(humans):
        g0 = float(h.g(ca.DM(pose[:2]), 0.0))
        if g0 <= 0:
            raise InputError(f"initial_pose, humans.{i}", f"the robot starts inside human {i}'s zone (g(xi(0)) = "
                             f"{g0:.3g} <= 0): Theorem 4 needs g(xi(0)) > 0; move the start or the zone")
    if not humans:
        return
    times = dt * np.arange(int(round(horizon / dt)) + 1)
    G = _reference_barriers(cfg, humans, times.size)(times[None, :], proxemics.parametric(humans)[2])
    G = np.asarray(G).reshape(len(humans), -1)
    i, k = np.unravel_index(np.argmin(G), G.shape)
    if G[i, k] <= 0:
        raise InputError(f"humans.{i}", f"the reference enters this zone at t = {times[k]:.3f} s (g = {G[i, k]:.3g}): "
                         "Theorem 4 needs Assumption 1, the reference outside every zone; move or shrink the zone")


@functools.lru_cache(maxsize=64)
def _reference_barrier_map(reference: tuple[float, float], Qs: tuple, n: int) -> ca.Function:
    t = ca.SX.sym("t")
    p_r, _ = sine_reference(t, *reference)
    humans, par, _ = proxemics.parametric([Human.make((0.0, 0.0), Q=np.array(Q), radius=1.0) for Q in Qs])
    return ca.Function("g_reference", [t, par], [ca.vertcat(*[h.g(p_r[0:2], t) for h in humans])]).map(
        "g_reference_map", "serial", n, [1], [])


def _reference_barriers(cfg: dict, humans, n: int) -> ca.Function:
    """``(times (1, n), zone parameters) -> g of every zone along the reference (len(humans), n)``, built once per
    reference, zone shapes and n (the zones' positions are its parameter)."""
    ref = cfg["reference"]
    Qs = tuple(tuple(map(tuple, np.asarray(h.Q, float))) for h in humans)
    return _reference_barrier_map((float(ref["speed"]), float(ref["phase"])), Qs, n)


def zone_extremes(tr: Trace, key: str, zones: dict | None = None) -> ZoneExtremes:
    """The extremes of the per-zone signal ``key`` (margin_robot, margin_reference, g) of a run: those the run
    keeps (``zones``, a filter loop's), else those of the trace's (steps, zones) signal."""
    return zones[key] if zones and key in zones else ZoneExtremes.of(tr.signals[key])


def mobile_summary(cfg: dict, tr: Trace, zones: dict | None = None) -> dict:
    """The mobile-robot summary fields (README, "JSON fields") of a kinematic (perfect inner loop) run; ``zones``
    the run's kept extremes (:func:`zone_extremes`)."""
    err = np.linalg.norm(tr.signals["p_r"][:, :2] - tr.x[:, :2], axis=1)
    zc = tr.signals["z_c"]
    k = np.array([cfg["v_max"], cfg["omega_max"]])
    mr, mb, g = (zone_extremes(tr, key, zones) for key in ("margin_robot", "margin_reference", "g"))
    return {"min_zone_margin_robot": mr.min() if mr.zones else None,
            "min_zone_margin_reference": mb.min() if mb.zones else None,
            "min_zone_margin_robot_per_human": mr.zone_min.tolist(),
            "max_abs_v_c": float(np.abs(zc[:, 0]).max()), "max_abs_omega_c": float(np.abs(zc[:, 1]).max()),
            "max_abs_v": float(np.abs(zc[:, 0]).max()), "max_abs_omega": float(np.abs(zc[:, 1]).max()),
            "final_tracking_error": float(err[-1]), "rms_tracking_error": float(np.sqrt(np.mean(err**2))),
            "min_barrier_g": g.min() if g.zones else None, "max_velocity_ratio": float(np.max(np.abs(zc) / k))}


def robot_keepout(r) -> Check:
    """The robot's least margin to any zone along the run, whatever the controller (g of (5.9))."""
    m = zone_extremes(r.trace, "margin_robot", getattr(r, "zones", None))
    k = m.argmin()
    least = float(m.step_min[k[0]])
    rows = m.step_min < 0
    when = (f"; inside from t = {r.trace.t[np.argmax(rows)]:.3f} s for {rows.sum() * r.cfg['dt']:.3g} s, "
            f"{-least:.3f} m deep" if rows.any() else "")
    who = (getattr(r, "controller", None) or r.cfg.get("controller")
           or f"{r.cfg.get('nominal', 'kanayama')} + CBF filter")
    return Check(least, f"{who}: min robot margin to human {k[1]}'s zone = {least:.4f} m at "
                 f"t = {r.trace.t[k[0]]:.3f} s{when}", {"min_margin": least})


def kinematic_gain_document(cfg: dict, v_max: float, omega_max: float, blf: bool = False) -> dict:
    """The ``ricl check`` document of the scenario's kinematic law: (4.24)-(4.30) (or, with ``blf``,
    (5.12)-(5.17) with the zones and the initial pose), or Kanayama's [77] when ``controller`` names it."""
    if cfg["controller"] == "kanayama":
        return {"controller": "kanayama", "gains": dict(cfg["kanayama"])}
    g = {k: cfg["gains"][k] for k in ("L1", "L2", "L3", "chi")}
    if not blf:
        return {"controller": "saturated-kinematic", "gains": {**g, "v_max": v_max, "omega_max": omega_max}}
    return {"controller": "blf-kinematic", "gains": {**g, "v_max": v_max, "omega_max": omega_max,
                                                     "humans": cfg["humans"]},
            "state": {"initial_pose": cfg["initial_pose"]}}
