"""QP safety filter scenarios: a nominal kinematic controller (Kanayama [77]) for the unicycle
with a perfect inner loop (commands are the velocities, as on the Kobuki of 5.6), guarded by the
CBF filter of ``controllers.unicycle_cbf`` against keep-out zones and the command box; and, for
``cbf-vs-blf``, the chapter-5 barrier-Lyapunov controller on the same task, side by side.

The filter runs once per step (zero-order hold, dt), so its continuous-time guarantee
h' >= -gamma h holds between samples only up to O(dt) (see :func:`_invariance`).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers import kinematic
from controllers.unicycle_cbf import UnicycleSafetyFilter
from ocp import validate
from ocp.errors import InputError
from ocp.simulate import Simulator, Trace, evaluate_signals
from ocp.unicycle import H_matrix, kanayama_error

from . import ch4, ch5_kinematic
from .ch4_social import humans_of
from .claims import Check, Claim

STATUS = ("inactive", "solved", "relaxed", "failed")

SCHEMA = {
    "dt": 1e-3, "horizon": 60.0, "seed": 0, "initial_pose": [0.0, 0.0, float(np.pi / 4)],
    "v_max": 0.35, "omega_max": 0.3,
    "reference": {"speed": 0.1, "phase": 0.0},
    "humans": [{"center": [3.0, float(np.sin(3.0))], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 1.2,
                "enter_radius": None}],
    "kanayama": {"k_x": 10.0, "k_y": 64.0, "k_theta": 16.0},
    "filter": {"enabled": True, "lookahead": 0.1, "gamma": 1.0, "reverse": True},
    "compare_blf": False,
    "gains": dict(ch5_kinematic.SCHEMA["gains"]),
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
    cfg: dict
    humans: list
    trace: Trace
    filt: UnicycleSafetyFilter | None
    blf: ch5_kinematic.Ch5Run | None
    wall_time_s: float


def _loop_functions(cfg):
    ref, kn = cfg["reference"], cfg["kanayama"]
    t, pose, z = ca.SX.sym("t"), ca.SX.sym("pose", 3), ca.SX.sym("z", 2)
    p_r, z_r = ch4.reference(t, validate.positive("reference.speed", ref["speed"]), float(ref["phase"]))
    e = kanayama_error(p_r, pose)
    z_nom = kinematic.kanayama(e, z_r, (kn["k_x"], kn["k_y"], kn["k_theta"]))
    nominal = ca.Function("kanayama_nominal", [t, pose], [z_nom], ["t", "pose"], ["z_nom"])
    par = ca.SX.sym("p", 1)
    ode = ca.Function("unicycle", [t, pose, z, par], [ca.mtimes(H_matrix(pose[2]), z)], ["t", "x", "u", "p"], ["xdot"])
    sig = ca.Function("cbf_signals", [t, pose, z, par], [p_r, e], ["t", "x", "u", "p"], ["p_r", "e"])
    return nominal, ode, sig


def run(cfg: dict) -> CbfRun:
    t0 = time.perf_counter()
    humans = humans_of(cfg)
    fc = cfg["filter"]
    if not isinstance(fc["enabled"], bool):
        raise InputError("filter.enabled", f"must be true or false; got {fc['enabled']!r}")
    dt = validate.positive("dt", cfg["dt"])
    n = int(round(validate.positive("horizon", cfg["horizon"]) / dt))
    pose0 = validate.vector("initial_pose", cfg["initial_pose"], 3)
    nominal, ode, sig = _loop_functions(cfg)
    filt = None
    if fc["enabled"]:
        if not humans:
            raise InputError("humans", "the filter needs at least one zone (or set filter.enabled = false)")
        filt = UnicycleSafetyFilter(humans, v_max=cfg["v_max"], omega_max=cfg["omega_max"],
                                    lookahead=fc["lookahead"], gamma=fc["gamma"], reverse=fc["reverse"])
    log = {"z_nom": [], "status": [], "slack": [], "violation": [], "time_us": [], "h": []}

    def policy(t, pose):
        z_nom = nominal(t, pose).full().ravel()
        log["z_nom"].append(z_nom)
        if filt is None:
            return z_nom
        r = filt.filter(pose, z_nom, t)
        for key in ("status", "slack", "violation", "time_us", "h"):
            log[key].append(getattr(r, key))
        return r.u

    tr = Simulator(ode, dt, ["x", "y", "theta"]).run_loop(pose0, n, policy)
    tr.signals.update(evaluate_signals(sig, tr))
    tr.signals["z_c"] = np.vstack([tr.u, tr.u[-1:]])
    tr.signals["z"] = tr.signals["z_c"]
    tr.signals["z_nom"] = np.array(log["z_nom"])
    if filt is not None:
        tr.signals["filter_status"] = np.array([STATUS.index(s) for s in log["status"]])
        for key in ("slack", "violation", "time_us"):
            tr.signals[f"filter_{key}"] = np.array(log[key], float)
        tr.signals["h_lookahead"] = np.vstack(log["h"] + [filt.qp.constraints(tr.x[-1], tr.t[-1], filt.parameters(
            tr.t[-1]))[0]])
    tr.signals["margin_robot"] = _margins(humans, tr.x[:, :2], tr.t)
    tr.signals["margin_reference"] = _margins(humans, tr.signals["p_r"][:, :2], tr.t)
    tr.signals["g"] = _margins(humans, tr.x[:, :2], tr.t, g=True)
    blf = None
    if cfg["compare_blf"]:
        bcfg = {**copy.deepcopy(ch5_kinematic.SCHEMA), **{k: copy.deepcopy(cfg[k]) for k in
                ("dt", "horizon", "seed", "initial_pose", "v_max", "omega_max", "humans", "gains")},
                "reference": {"speed": cfg["reference"]["speed"], "phase": cfg["reference"]["phase"]},
                "controller": "blf"}
        blf = ch5_kinematic.run(bcfg)
    return CbfRun(cfg, humans, tr, filt, blf, time.perf_counter() - t0)


def _margins(humans, xi: np.ndarray, t: np.ndarray, g: bool = False) -> np.ndarray:
    """(N, humans) distance to each zone's boundary [m] (Human.margin), or g of (5.9)."""
    if not humans:
        return np.zeros((t.size, 0))
    out = np.empty((t.size, len(humans)))
    for i, h in enumerate(humans):
        d = xi - (h.center[None, :] + t[:, None] * h.velocity[None, :])
        q = np.einsum("ni,ij,nj->n", d, h.Q, d)
        out[:, i] = q - h.radius**2 if g or not np.allclose(h.Q, np.eye(2)) else np.sqrt(q) - h.radius
    return out


def smoothness(t: np.ndarray, z: np.ndarray) -> dict:
    """Command smoothness: RMS and max of the command rate |dz/dt| per component."""
    rate = np.diff(z, axis=0) / np.diff(t)[:, None]
    return {"rms_rate_v": float(np.sqrt(np.mean(rate[:, 0] ** 2))),
            "rms_rate_omega": float(np.sqrt(np.mean(rate[:, 1] ** 2))),
            "max_rate_v": float(np.abs(rate[:, 0]).max()), "max_rate_omega": float(np.abs(rate[:, 1]).max())}


def _side_summary(cfg, tr: Trace) -> dict:
    err = np.linalg.norm(tr.signals["p_r"][:, :2] - tr.x[:, :2], axis=1)
    zc = tr.signals["z_c"]
    mr, mb, g = tr.signals["margin_robot"], tr.signals["margin_reference"], tr.signals["g"]
    k = np.array([cfg["v_max"], cfg["omega_max"]])
    return {"min_zone_margin_robot": float(mr.min()) if mr.size else None,
            "min_zone_margin_reference": float(mb.min()) if mb.size else None,
            "min_zone_margin_robot_per_human": mr.min(axis=0).tolist() if mr.size else [],
            "max_abs_v_c": float(np.abs(zc[:, 0]).max()), "max_abs_omega_c": float(np.abs(zc[:, 1]).max()),
            "max_abs_v": float(np.abs(zc[:, 0]).max()), "max_abs_omega": float(np.abs(zc[:, 1]).max()),
            "final_tracking_error": float(err[-1]), "rms_tracking_error": float(np.sqrt(np.mean(err**2))),
            "min_barrier_g": float(g.min()) if g.size else None, "max_velocity_ratio": float(np.max(np.abs(zc) / k)),
            **smoothness(tr.t, zc)}


def summary(r: CbfRun) -> dict:
    tr = r.trace
    out = _side_summary(r.cfg, tr)
    if r.filt is not None:
        st = tr.signals["filter_status"]
        out.update({"filter_active_steps": int(np.sum(st != 0)),
                    "filter_relaxed_steps": int(np.sum(st == STATUS.index("relaxed"))),
                    "filter_failed_steps": int(np.sum(st == STATUS.index("failed"))),
                    "filter_infeasible_steps": int(np.sum(st >= STATUS.index("relaxed"))),
                    "max_slack": float(np.nanmax(tr.signals["filter_slack"], initial=0.0)),
                    "max_constraint_violation": float(np.max(tr.signals["filter_violation"], initial=0.0)),
                    "filter_median_us": float(np.median(tr.signals["filter_time_us"])),
                    "filter_median_active_us": float(np.median(tr.signals["filter_time_us"][st != 0]))
                    if np.any(st != 0) else None,
                    "min_barrier_h_lookahead": float(tr.signals["h_lookahead"].min())})
    if r.blf is not None:
        out["blf"] = _side_summary(r.cfg, r.blf.trace)
    out.update({"dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s})
    return out


def trace(r: CbfRun) -> Trace:
    return r.trace


# -- claims ------------------------------------------------------------------------------------
def _has_filter(r: CbfRun) -> str | None:
    return "no filter (filter.enabled = false)" if r.filt is None else None


def _filtered(r: CbfRun) -> str | None:
    if r.filt is None:
        return _has_filter(r)
    h0 = r.trace.signals["h_lookahead"][0]
    if np.any(h0 < 0):
        return (f"h(x(0)) = {h0.min():.4g} < 0 for human {int(np.argmin(h0))}: the robot's look-ahead point starts "
                "inside an (inflated) zone, so forward invariance is not asserted")
    return None


def _keepout(r: CbfRun) -> Check:
    return ch5_kinematic._robot_keepout(r)


def _invariance(r: CbfRun) -> Check:
    """h(x_k) >= -tol: between samples the held command lets h drop below the continuous-time
    bound by at most dt max|h''| / (2 gamma) (h_{k+1} >= (1 - gamma dt) h_k - dt^2 max|h''| / 2)."""
    h, dt, gam = r.trace.signals["h_lookahead"], r.cfg["dt"], r.cfg["filter"]["gamma"]
    hdd = np.abs(np.diff(h, 2, axis=0)).max() / dt**2 if h.shape[0] > 2 else 0.0
    tol = dt * hdd / (2 * gam)
    k = np.unravel_index(int(np.argmin(h)), h.shape)
    return Check(float(h[k] + tol), f"min_t h(x(t)) = {h[k]:.3g} m (human {k[1]}, t = {r.trace.t[k[0]]:.3f} s), "
                 f"ZOH tolerance dt max|h''|/(2 gamma) = {tol:.2g} m", {"min_h": float(h[k]), "tolerance": tol})


def _commands(r: CbfRun) -> Check:
    s = r.trace.signals
    bad = int(np.sum(s["filter_status"] >= STATUS.index("relaxed")))
    viol = float(s["filter_violation"].max(initial=0.0))
    zc = s["z_c"][:-1]
    box = float(max((np.abs(zc[:, 0]) - r.cfg["v_max"]).max(), (np.abs(zc[:, 1]) - r.cfg["omega_max"]).max(), 0.0))
    margin = 1e-6 - max(viol, box) if bad == 0 else -float(np.nanmax(s["filter_slack"]))
    return Check(margin, f"max violation of the CBF rows {viol:.2g}, of the box {box:.2g} (tolerance 1e-6); "
                 f"{bad} steps relaxed or failed (max slack {np.nanmax(s['filter_slack'], initial=0.0):.3g})",
                 {"max_violation": viol, "max_box_violation": box, "infeasible_steps": bad})


def _inactive(r: CbfRun) -> Check:
    """Recompute the constraints at every step (one mapped CasADi call) and compare u with u_nom
    wherever u_nom already satisfies them."""
    tr, f = r.trace, r.filt
    N = tr.u.shape[0]
    P = np.array([f.parameters(t) for t in tr.t[:N]])
    out = f.qp.rows_function.map(N)(np.hstack([tr.x[:N], tr.t[:N, None], P]).T).full().T
    k, m = f.qp.k, f.qp.m
    A = out[:, k:k + k * m].reshape(N, m, k).transpose(0, 2, 1)
    b = out[:, k + k * m:]
    zn = tr.signals["z_nom"]
    ok = np.all(np.einsum("nkm,nm->nk", A, zn) >= b, axis=1) & np.all(zn >= f.qp.u_min, axis=1) & \
        np.all(zn <= f.qp.u_max, axis=1)
    dev = float(np.abs(tr.u[ok] - zn[ok]).max(initial=0.0))
    return Check(1e-9 - dev, f"{int(ok.sum())} of {N} steps had a safe nominal command; max |u - u_nom| there = "
                 f"{dev:.2g} (tolerance 1e-9)", {"steps": int(ok.sum()), "max_deviation": dev})


def _limits(r: CbfRun) -> Check:
    return ch4._limits(r)


CLAIMS = [
    Claim("cbf.keepout", "ricl CBF filter", "the robot never enters a zone: min_t (|xi - c|_Q - R) >= 0", "exact",
          _keepout, _filtered),
    Claim("cbf.forward-invariance", "ricl CBF filter", "h(x(0)) >= 0 => h(x(t)) >= 0 for all t (look-ahead barrier)",
          "ZOH: dt max|h''|/(2 gamma)", _invariance, _filtered),
    Claim("cbf.commands", "ricl CBF filter", "every returned command satisfies the CBF rows and the box",
          "1e-6; relaxed or failed steps violate", _commands, _has_filter),
    Claim("cbf.inactive", "ricl CBF filter", "u = u_nom whenever u_nom already satisfies the constraints", "1e-9",
          _inactive, _has_filter),
    Claim("cbf.velocity-limits", "(4.46)", "|v_c| <= v_max and |omega_c| <= omega_max at every step", "exact",
          _limits, _has_filter),
]


def __getattr__(name):
    if name == "FIGURES":
        from .cbf_figures import FIGURES

        return FIGURES
    raise AttributeError(name)
