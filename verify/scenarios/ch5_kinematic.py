"""Chapter 5, kinematic part (5.2-5.3, experiment of 5.6 in simulation): the barrier-Lyapunov
kinematic controller with ellipsoidal keep-out zones (5.9)-(5.17) and velocity limits (5.6)/(5.8),
with a perfect inner loop z = z_c (the Kobuki only takes velocity commands, 5.6); or Kanayama's
law [77] without any constraint, to show the violation of Figs. 5.8-5.9.  The loop, its runs (on the
model, on MuJoCo, or with a user's controller) and Theorem 4's region check are the family's part
(:mod:`ricl.verify.parts.barrier_loop`); this module says what is measured and claimed of them.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.controllers import kinematic
from ricl.ocp.simulate import Trace
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import mobile, plant_gap

# the family's part runs it; the scenario protocol reads FIELDS, SCHEMA, run and gain_documents here
from ricl.verify.parts.barrier_loop import (  # noqa: F401
    FIELDS,
    SCHEMA,
    Ch5MujocoRun,
    Ch5Run,
    certify_check,
    gain_documents,
    inner_loop_error,
    region_check,
    run,
)


def gap(r: Ch5MujocoRun) -> dict:
    """:func:`ricl.verify.parts.plant_gap.gap` of the two runs, and their largest V1."""
    return {**plant_gap.gap(r.trace, r.model, inner_loop_error(r.trace), inner_loop_error(r.model)),
            "max_V1_mujoco": float(r.trace.signals["V1"].max()), "max_V1_model": float(r.model.signals["V1"].max())}


def _mujoco_summary(r: Ch5MujocoRun) -> dict:
    s = mobile.mobile_summary(r.cfg, r.trace)
    z, k = r.trace.signals["z"], np.array([r.cfg["v_max"], r.cfg["omega_max"]])
    s.update({"max_abs_v": float(np.abs(z[:, 0]).max()), "max_abs_omega": float(np.abs(z[:, 1]).max()),
              "max_velocity_ratio": float(np.max(np.abs(z) / k))})      # the actual velocities, not the commands
    horizon = float(r.trace.t[-1])
    return {**s, "rho": r.rho["rho"], "gap": gap(r), "physics_s": r.physics_s, "controller_s": r.controller_s,
            "real_time_factor": horizon / r.wall_time_s, "dt": r.cfg["dt"], "seed": r.cfg["seed"],
            "wall_time_s": r.wall_time_s}


def summary(r: Ch5Run) -> dict:
    if isinstance(r, Ch5MujocoRun):
        return _mujoco_summary(r)
    return {**mobile.mobile_summary(r.cfg, r.trace), "rho": r.rho["rho"],
            "max_residual_5_17": float(r.trace.signals["residual_5_17"].max()),
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s}


def trace(r: Ch5Run) -> Trace:
    return r.trace


def _is_blf(r: Ch5Run) -> bool:
    """Theorem 4 is about the barrier-Lyapunov law (Kanayama's imposes no constraint)."""
    return r.cfg["controller"] == "blf"


def _assumption1(r: Ch5Run) -> str | None:
    gr = r.trace.signals["g_reference"]
    if gr.size and gr.min() <= 0:
        return f"Assumption 1 fails: the reference enters a zone (min g(xi_r) = {gr.min():.3g})"
    return None


def _barrier(r: Ch5Run) -> Check:
    g = r.trace.signals["g"]
    if not g.size:
        return Check(0.0, "no constraint", {})
    k = np.unravel_index(int(np.argmin(g)), g.shape)
    return Check(float(g[k]), f"min over t of g(xi(t)) = {g[k]:.4g} (human {k[1]}, t = {r.trace.t[k[0]]:.3f} s; robot "
                 f"margin {r.trace.signals['margin_robot'].min():.4f} m)", {"min_g": float(g[k])})


def _decays(r: Ch5Run) -> str | None:
    """Theorem 4's exponential bound needs the gain condition (5.20) to give a rate rho > 0."""
    return _assumption1(r) or mobile.off_reference(r) or mobile.positive_rate(r, "(5.20)")


def _bound(r: Ch5Run) -> Check:
    V1, t = r.trace.signals["V1"], r.trace.t
    rho = r.rho["rho"]
    _, excess = mobile.decay_excess(V1, t, rho)
    k = int(np.argmax(excess))
    return Check(-float(excess[k]), f"V1(t) <= V1(0) e^(-rho t), rho = {rho:.4g} ((5.20)): worst excess "
                 f"{excess[k]:.3g} V1(0) at t = {t[k]:.3f} s; max |residual of (5.17)| = "
                 f"{r.trace.signals['residual_5_17'].max():.3g}", {"worst_excess": float(excess[k])})


def _V1_without_eta(e, p, t, humans):
    """V1 of (5.11) with eta = 0 (the auxiliary system stays 0 from the thesis's eta(0) = 0)."""
    return kinematic.barrier_lyapunov_candidate(e, ca.MX.zeros(3), [h.g(p[0:2], t) for h in humans])


def _static(r: Ch5Run) -> str | None:
    why = mobile.positive_rate(r, "(5.20)")
    if why is None and not all(h.motion.at_rest() for h in r.humans):
        why = "the region check takes the zones at rest (t = 0); a human here moves"
    return why


def _has_humans(r: Ch5Run) -> bool:
    return bool(r.humans)


#: what ``ricl report --sweep`` varies by default
SWEEP_VARY = {"initial_pose.0": "uniform(-0.2, 0.2)", "initial_pose.2": "uniform(-0.5, 0.5)",
              "humans.0.center.1": "uniform(-0.6, 0.0)"}


CLAIMS = [
    *mobile.gain_claims(5),
    mobile.auxiliary_claim(5),
    Claim("ch5.theorem4-barrier", "(5.9), (5.23)-(5.26), Theorem 4", "the robot never reaches a zone: g(xi(t)) > 0",
          "exact", _barrier, _assumption1, applies=_is_blf, strict=True, law=True),
    Claim("ch5.theorem4-region", "(5.11)-(5.22), Theorem 4", "V1' <= -rho V1 at every state of the region "
          "outside the zones (not only along the run)", "1e-9 rho on (V1' + rho V1) / V1 (sampled region + local "
          "search)", lambda r: region_check(r.cfg), _static, applies=_is_blf, law=True,
          certify=lambda r, options, worst: [certify_check(r.cfg, options, worst)]),
    Claim("ch5.theorem4-bound", "(5.20), (5.22)", "V1(t) <= V1(0) exp(-rho t)", "exact", _bound, _decays,
          applies=_is_blf, law=True),
    Claim("ch5.theorem4-attainable", "(5.20), (5.22)", "some command within the limits meets V1(t) <= V1(0) "
          "exp(-rho t)", "least reachable V1 <= bound at t = 0.2, 0.5, 1 s",
          mobile.attainable(_V1_without_eta, "Theorem 4"), _decays, kind="finding",
          applies=_is_blf, law=True),
    Claim("ch5.velocity-limits", "(5.6), (5.8)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
          "exact", mobile.velocity_limits, kind=mobile.unconstrained_baseline("thesis")),
    Claim("ricl.robot-keepout", "(5.9)", "whatever the controller, the robot stays out of every zone (reported)",
          "exact (margin >= 0)", mobile.robot_keepout, kind=mobile.unconstrained_baseline("ricl"), applies=_has_humans),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch5:KINEMATIC_FIGURES", "mujoco:PLANT_FIGURES")
