"""Chapter 4, social part (4.2-4.4): the target social force model (4.17) generates the
reference xi_r from the desired trajectory xi_d and the proxemics field of the humans; the
robot tracks it with the controllers of ``ricl.verify.ch4``.

Reference model (4.17): m xi_r'' = f_i(xi_r, t) - (xi_r' - xi_d') / delta, with the field
evaluated at the reference xi_r (the model the robot is made to obey; the robot's own position
enters only through the tracking controller).  Pose (4.18)-(4.20): v_r = |xi_r'|,
omega_r = (x' y'' - y' x'') / (v_r^2 + v_min^2) (regularised as v_r -> 0), theta_r' = omega_r
integrated as a state, so theta_r is defined when the reference stops.  xi_r(0) is the robot's
initial position when ``initial_pose`` is given (else xi_d(0)), xi_r'(0) = xi_d'(0).
State s = [xi_r (2), xi_r' (2), theta_r, robot (12)].
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.proxemics import interaction_force
from ricl.ocp.simulate import Simulator, Trace, evaluate_signals
from ricl.verify import schema
from ricl.verify.claims import Check, Claim
from ricl.verify.scenarios import ch4, mobile
from ricl.verify.schema import Field, choice, nonnegative, optional, positive, vector

SCHEMA = {**ch4.SCHEMA,
          "initial_pose": None,
          "social": {"m": 0.5, "delta": 0.01, "alpha": 1.0, "v_min": 1e-3},
          "desired": {"kind": "sine", "speed": 0.1},
          "humans": [{"center": [3.0, float(np.sin(3.0))], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 1.2,
                      "enter_radius": None}],
          "alpha_values": [0.0, 0.5, 1.0, 2.0]}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **ch4.FIELDS, "humans": mobile.FIELDS["humans"],
    "initial_pose": Field(None, "the robot's initial pose [x m, y m, theta rad] (null: at xi_d(0), heading along it)",
                          optional(vector(3))),
    "social.m": Field("kg", "m of the target social force model (4.17)", positive),
    "social.delta": Field("s", "relaxation time delta of (4.17)", positive),
    "social.alpha": Field(None, "alpha of the proxemics fields, N m^3 in (4.14), N/m in (4.15) (0: no field)",
                          nonnegative),
    "social.v_min": Field("m/s", "regularises omega_r of (4.19) as the reference stops (ricl's)", positive),
    "desired.kind": Field(None, "xi_d: 'sine' ((4.46)) or 'human' (follow humans.0)",
                          choice("sine", "human", what=" ((4.46), or follow humans.0)")),
    "desired.speed": Field("m/s", "c of the desired sine path (4.46)", positive),
    "alpha_values": Field(None, "the alphas of the alpha sweep (4.4 case 1), as social.alpha"),
}


@dataclass
class SocialRun:
    cfg: dict
    humans: list
    trace: Trace
    wall_time_s: float


def desired(cfg, humans, t):
    d = cfg["desired"]
    if d["kind"] == "sine":
        c = float(d["speed"])
        return ca.vertcat(c * t, ca.sin(c * t))
    if not humans:
        raise InputError("desired.kind", "'human' needs at least one human to follow")
    return humans[0].position(t)


def social_reference(cfg, humans, t, ref_state):
    """The target social force model (4.17) and pose reference (4.18)-(4.20) on the reference state
    [xi_r (2), xi_r' (2), theta_r]: returns p_r, z_r, the state's derivative, xi_d, xi_d', f_i."""
    soc = cfg["social"]
    m, delta, alpha, vmin = (float(soc[k]) for k in ("m", "delta", "alpha", "v_min"))
    xr, xr_d, th_r = ref_state[0:2], ref_state[2:4], ref_state[4]
    xd = desired(cfg, humans, t)
    xd_d = ca.jacobian(xd, t)
    f_i = interaction_force(humans, xr, t, alpha)
    xr_dd = (f_i - (xr_d - xd_d) / delta) / m                                       # (4.17)
    v_r = ca.norm_2(xr_d)
    w_r = (xr_d[0] * xr_dd[1] - xr_d[1] * xr_dd[0]) / (v_r**2 + vmin**2)
    return ca.vertcat(xr, th_r), ca.vertcat(v_r, w_r), ca.vertcat(xr_d, xr_dd, w_r), xd, xd_d, f_i


def initial_reference(cfg, humans, pose=None) -> np.ndarray:
    """[xi_r(0), xi_r'(0), theta_r(0)]: at the robot's position when ``pose`` is given (else at
    xi_d(0)), moving with the desired velocity."""
    t = ca.SX.sym("t")
    xd = desired(cfg, humans, t)
    x0, v0 = (np.asarray(v).ravel() for v in ca.Function("xd0", [t], [xd, ca.jacobian(xd, t)])(0.0))
    if pose is not None:
        x0 = np.asarray(pose, float)[:2].copy()
    return np.concatenate([x0, v0, [np.arctan2(v0[1], v0[0])]])


def _functions(cfg, humans):
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 17)
    w, par = ca.SX.sym("w", 1), ca.SX.sym("par", 1)
    xr = s[0:2]
    ref_state = s[0:5]
    p_r, z_r, ref_dot, xd, xd_d, f_i = social_reference(cfg, humans, t, ref_state)
    rhs_robot, out, _ = ch4.robot_terms(cfg, t, s[5:17], p_r, z_r, ref_state, ref_dot)
    rhs = ca.vertcat(ref_dot, rhs_robot)
    robot_xy = s[5:7]
    out.update({"xi_d": xd, "f_i": f_i,
                "margin_reference": ca.vertcat(*[h.margin(xr, t) for h in humans]) if humans else ca.SX.zeros(0),
                "margin_robot": ca.vertcat(*[h.margin(robot_xy, t) for h in humans]) if humans else ca.SX.zeros(0),
                "human": ca.vertcat(*[h.position(t) for h in humans]) if humans else ca.SX.zeros(0)})
    names = ["t", "s", "w", "p"]
    sig = ca.Function("social_signals", [t, s, w, par], list(out.values()), names, list(out))
    return ca.Function("social_loop", [t, s, w, par], [rhs], names, ["sdot"]), sig


def run(cfg: dict) -> SocialRun:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    humans = mobile.humans_of(cfg)
    ode, sig = _functions(cfg, humans)
    dt = float(cfg.dt)
    n = validate.steps("horizon", cfg.horizon, dt)
    if cfg.initial_pose is None:
        ref0 = initial_reference(cfg, humans)
        pose = ref0[[0, 1, 4]]
    else:  # the reference starts where the robot does, moving with the desired velocity
        pose = np.asarray(cfg.initial_pose, float)
        ref0 = initial_reference(cfg, humans, pose)
    sim = Simulator(ode, dt, ["x_r", "y_r", "xd_r", "yd_r", "theta_r", "x", "y", "theta", "v", "omega",
                              "eta1", "eta2", "eta3", "psi1", "psi2", "psi3", "psi4"], jit=True)
    tr = sim.run(np.concatenate([ref0, pose, np.zeros(2), np.asarray(cfg.eta0, float), np.zeros(4)]),
                 n).require_finite(dt)
    if not np.all(np.isfinite(tr.x)):
        raise InputError("social", "the social force model diverged (a reference started inside a zone, or "
                         "dt is too coarse for m delta)")
    tr.signals.update(evaluate_signals(sig, tr))
    for key in ("margin_reference", "margin_robot"):
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    return SocialRun(cfg, humans, tr, time.perf_counter() - t0)


def summary(r: SocialRun) -> dict:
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
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s}


def trace(r: SocialRun) -> Trace:
    return r.trace


def _has_field(r: SocialRun) -> bool:
    """The keep-out claims apply where a field acts: humans and alpha > 0."""
    return bool(r.humans) and r.cfg["social"]["alpha"] != 0


def _starts_outside(r: SocialRun) -> str | None:
    m0 = r.trace.signals["margin_reference"][0]
    if np.any(m0 <= 0):
        return f"the reference starts inside a zone (margin {m0.min():.3g} m)"
    return None


def _keepout(key: str, who: str):
    def check(r: SocialRun) -> Check:
        m = r.trace.signals[key]
        k = np.unravel_index(int(np.argmin(m)), m.shape)
        worst = float(m[k])
        inside = m < 0
        rows = inside.any(axis=1)
        when = (f"; inside from t = {r.trace.t[np.argmax(rows)]:.3f} s for {rows.sum() * r.cfg['dt']:.3g} s"
                if rows.any() else "")
        return Check(worst, f"min over t of the {who}'s margin to human {k[1]}'s zone = {worst:.4f} m at t = "
                     f"{r.trace.t[k[0]]:.3f} s{when}", {"min_margin": worst, "t": float(r.trace.t[k[0]])})
    return check


def _enters(r: SocialRun) -> bool:
    """Following applies where the first human has a zone to enter (field (4.15))."""
    return bool(r.humans) and r.humans[0].enter_radius is not None


def _approach(r: SocialRun) -> Check:
    h = r.humans[0]
    d = r.trace.signals["margin_reference"][:, 0] + h.radius  # distance to the human (Q = I)
    final = float(d[-1])
    return Check(0.05 - abs(final - h.enter_radius), f"the reference ends {final:.4f} m from the human: the field "
                 f"(4.15) settles it on the boundary of the zone entered ({h.enter_radius} m), off by "
                 f"{final - h.enter_radius:.3g} m (tolerance 5 cm), never closer than {d.min():.4f} m",
                 {"final_distance": final, "min_distance": float(d.min())})


#: the robot's controllers are chapter 4's tracking ones
gain_documents = ch4.gain_documents


CLAIMS = [
    *mobile.gain_claims(4),
    mobile.auxiliary_claim(4),
    Claim("ch4.reference-keepout", "(4.14), (4.17)", "the social reference xi_r never enters the zone its field keeps "
          "it out of", "exact (margin >= 0)", _keepout("margin_reference", "reference"), _starts_outside,
          applies=_has_field),
    Claim("ch4.robot-keepout", "Theorems 2-3", "the robot never enters the zone (reported, not assumed)",
          "exact (margin >= 0)", _keepout("margin_robot", "robot"), _starts_outside, applies=_has_field),
    Claim("ch4.velocity-limits", "(4.24), (4.26)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
          "exact", mobile.velocity_limits, kind=mobile.unconstrained_baseline("thesis")),
    Claim("ch4.follow-approach", "(4.15), 4.4 case 2", "following, the reference settles on the boundary of the zone "
          "it enters", "5 cm", _approach, applies=_enters),
]


def __getattr__(name):
    if name == "FIGURES":
        from ricl.verify.figures.ch4 import SOCIAL_FIGURES

        return SOCIAL_FIGURES
    raise AttributeError(name)


def alpha_sweep(cfg: dict) -> list:
    """Runs of ``cfg`` for every alpha of ``alpha_values`` (for the trend claim)."""
    alphas = [validate.positive(f"alpha_values.{i}", a, allow_zero=True)
              for i, a in enumerate(validate.vector("alpha_values", cfg["alpha_values"]).tolist())]
    runs = []
    for a in alphas:
        c = copy.deepcopy(cfg)
        c["social"]["alpha"] = a
        runs.append(run(c))
    return runs
