"""QP safety filter scenarios: a nominal kinematic controller (Kanayama [77]) for the unicycle
with a perfect inner loop (commands are the velocities, as on the Kobuki of 5.6), guarded by the
CBF filter of ``ricl.controllers.unicycle_cbf`` against keep-out zones and the command box; and, for
``cbf-vs-blf``, the chapter-5 barrier-Lyapunov controller on the same task, side by side.  The loop
and its run are the family's part (:mod:`ricl.verify.parts.filter_loop`).

The filter runs once per step (zero-order hold, dt), so its continuous-time guarantee
h' >= -gamma h holds between samples only up to O(dt) (see :func:`_invariance`).
"""

from __future__ import annotations

import numpy as np

from ricl.ocp.simulate import Trace
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import filter_checks, mobile

# the family's part runs it; the scenario protocol reads FIELDS, SCHEMA, run and gain_documents here
from ricl.verify.parts.filter_loop import FIELDS, SCHEMA, CbfRun, crowd, gain_documents, run  # noqa: F401


def smoothness(t: np.ndarray, z: np.ndarray) -> dict:
    """Command smoothness: RMS and max of the command rate |dz/dt| per component."""
    rate = np.diff(z, axis=0) / np.diff(t)[:, None]
    return {"rms_rate_v": float(np.sqrt(np.mean(rate[:, 0] ** 2))),
            "rms_rate_omega": float(np.sqrt(np.mean(rate[:, 1] ** 2))),
            "max_rate_v": float(np.abs(rate[:, 0]).max()), "max_rate_omega": float(np.abs(rate[:, 1]).max())}


def _side_summary(cfg, tr: Trace, zones: dict | None = None) -> dict:
    return {**mobile.mobile_summary(cfg, tr, zones), **smoothness(tr.t, tr.signals["z_c"])}


def summary(r: CbfRun) -> dict:
    out = _side_summary(r.cfg, r.trace, r.zones)
    if r.filt is not None:
        out.update(filter_checks.filter_summary(r.trace, r.zones["h_filter"]))
    if r.blf is not None:
        out["blf"] = _side_summary(r.cfg, r.blf.trace)
    out.update({"dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s})
    return out


def trace(r: CbfRun) -> Trace:
    return r.trace


# -- claims ------------------------------------------------------------------------------------
def _filtered(r: CbfRun) -> str | None:
    h0 = r.zones["h_filter"].first
    if np.any(h0 < 0):
        return (f"h(x(0)) = {h0.min():.4g} < 0 for human {int(np.argmin(h0))}: the robot's look-ahead point starts "
                "inside an (inflated) zone, so forward invariance is not asserted")
    return None


def _keepout(r: CbfRun) -> Check:
    return mobile.robot_keepout(r)


def step_curvature_bound(r: CbfRun) -> np.ndarray:
    """Per human, a bound on |h''| over any step of the run, from the model, not from the trace: with the command
    held (|v| <= v_max, |omega| <= omega_max) the look-ahead point moves at |xi_l'| <= s = sqrt(v_max^2 + l^2
    omega_max^2) and accelerates at |xi_l''| <= omega_max s, the zone's centre at its constant velocity c' (the
    motion protocol's one law today: c'' = 0, its rate read at the run's ends); for
    h = |d|_Q - R - l sqrt(lambda_max) with d = xi_l - c, |h''| <= lambda_max |d'|^2 / |d|_Q + sqrt(lambda_max)
    |xi_l''|, with |d|_Q at least its least value along the run."""
    l, vm, wm = r.cfg["filter"]["lookahead"], r.cfg["v_max"], r.cfg["omega_max"]
    s = float(np.hypot(vm, l * wm))
    h_min = r.zones["h_filter"].zone_min
    out = []
    for k, hum in enumerate(r.humans):
        lam = float(np.linalg.eigvalsh(np.asarray(hum.Q, float)).max())
        rho = max(hum.radius + l * np.sqrt(lam) + min(float(h_min[k]), 0.0), 1e-9)   # |d|_Q = h + R + l sqrt(lam)
        speed = s + max(float(np.linalg.norm(hum.motion.rate(t))) for t in (r.trace.t[0], r.trace.t[-1]))
        out.append(lam * speed**2 / rho + np.sqrt(lam) * wm * s)
    return np.asarray(out)


def _invariance(r: CbfRun) -> Check:
    """h(x_k) >= -tol: between samples the held command lets h drop below the continuous-time bound by at most
    dt B / (2 gamma) (h_{k+1} >= (1 - gamma dt) h_k - dt^2 B / 2), B >= |h''| over a step from the model
    (:func:`step_curvature_bound`), so that a kink in the trace (a relaxed step into a zone) cannot widen it."""
    h, dt, gam = r.zones["h_filter"], r.cfg["dt"], r.cfg["filter"]["gamma"]
    bound = step_curvature_bound(r)
    k = h.argmin()
    least = float(h.step_min[k[0]])
    tol = float(dt * bound[k[1]] / (2 * gam))
    return Check(least + tol, f"min_t h(x(t)) = {least:.3g} m (human {k[1]}, t = {r.trace.t[k[0]]:.3f} s), "
                 f"ZOH tolerance dt B/(2 gamma) = {tol:.2g} m with B = {bound[k[1]]:.3g} m/s^2 >= |h''| over a step "
                 "(the model's bound)", {"min_h": least, "tolerance": tol, "curvature_bound": float(bound[k[1]])})


#: what ``ricl report --sweep`` varies by default
SWEEP_VARY = {"initial_pose.2": "uniform(-0.5, 1.5)", "humans.0.center.0": "uniform(2.5, 3.5)"}


CLAIMS = [
    Claim("cbf.keepout", "ricl CBF filter", "the robot never enters a zone: min_t (|xi - c|_Q - R) >= 0", "exact",
          _keepout, _filtered, kind="ricl", judges="filter.enabled"),
    Claim("cbf.forward-invariance", "ricl CBF filter", "h(x(0)) >= 0 => h(x(t)) >= 0 for all t (look-ahead barrier)",
          "ZOH: dt B/(2 gamma), B >= |h''| over a step from the model", _invariance, _filtered, kind="ricl",
          judges="filter.enabled"),
    Claim("cbf.commands", "ricl CBF filter", "every returned command satisfies the CBF rows and the box",
          "1e-6; relaxed or failed steps violate", filter_checks.commands_check, kind="ricl", judges="filter.enabled"),
    Claim("cbf.solver", "ricl CBF filter", "OSQP solves the filter's QP at every active step", "no fallback",
          filter_checks.solver_check, filter_checks.solver_exercised, kind="ricl", judges="filter.enabled"),
    Claim("cbf.inactive", "ricl CBF filter", "u = u_nom whenever u_nom already satisfies the constraints", "1e-9",
          filter_checks.inactive_check, filter_checks.inactive_exercised, kind="ricl", judges="filter.enabled"),
    Claim("cbf.velocity-limits", "(4.46)", "|v_c| <= v_max and |omega_c| <= omega_max at every step", "exact",
          mobile.velocity_limits, kind="ricl", judges="filter.enabled"),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("cbf:FIGURES",)
