"""Chapter 4, social part (4.2-4.4): the target social force model (4.17) of
:mod:`ricl.verify.parts.social` generates the reference xi_r from the desired trajectory xi_d
and the proxemics field of the humans; the robot tracks it with the controllers of
``ricl.verify.scenarios.ch4``.  The loop, its runs and their summary are the family's part
(:mod:`ricl.verify.parts.social_loop`); this module says what is claimed of them.
"""

from __future__ import annotations

import numpy as np

from ricl.ocp.simulate import Trace
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import mobile

# the family's part runs it; the scenario protocol reads FIELDS, SCHEMA, run, summary and gain_documents here
from ricl.verify.parts.social_loop import FIELDS, SCHEMA, SocialRun, gain_documents, run, summary  # noqa: F401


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
        numbers = {"min_margin": worst, "t": float(r.trace.t[k[0]]), "inside_s": float(rows.sum() * r.cfg["dt"])}
        driven = f" (driven by {r.controller})" if r.controller else ""
        detail = (f"min over t of the {who}'s margin to human {k[1]}'s zone = {worst:.4f} m at t = "
                  f"{r.trace.t[k[0]]:.3f} s{driven}")
        if who == "robot":
            numbers.update(_tracked(r))
            if worst >= 0 and not numbers["credited"]:
                when += (f"; the robot was {numbers['lost_by']:.3g} m farther from its reference than the reference "
                         f"from the zone (t = {numbers['lost_at']:.3f} s): it stayed out, but not by tracking the "
                         "reference, so this hold is no evidence for Theorems 2-3")
        return Check(worst, detail + when, numbers)
    return check


def _tracked(r: SocialRun) -> dict:
    """Whether the robot's keep-out follows from tracking (Theorems 2-3): at every t the robot is closer to its
    reference xi_r than xi_r is to the nearest zone (|xi - xi_r| < min_k margin_k(xi_r), the zones' Q = I), so the
    reference's keep-out (4.17) carries over.  ``credited``, and where not, by how much and when it fails."""
    tr = r.trace
    err = np.linalg.norm(tr.x[:, 5:7] - tr.x[:, 0:2], axis=1)
    gap = err - tr.signals["margin_reference"].min(axis=1)
    k = int(np.argmax(gap))
    return {"credited": bool(gap[k] < 0), "lost_by": float(gap[k]), "lost_at": float(tr.t[k]),
            "max_tracking_error": float(err.max())}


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


#: what ``ricl report --sweep`` varies by default: the start (on the desired path, beside it, heading away,
#: ahead) and the command limits, where the thesis's law and ricl's part ways
SWEEP_VARY = {"initial_pose": "choice([0.0, 0.0, 0.785], [0.0, 1.0, 0.0], [0.0, -0.5, 1.5], [1.0, 0.0, 0.0])",
              "v_max": "uniform(0.2, 0.35)", "omega_max": "uniform(0.1, 0.3)"}




CLAIMS = [
    *mobile.gain_claims(4),
    mobile.auxiliary_claim(4),
    Claim("ch4.reference-keepout", "(4.14), (4.17)", "the social reference xi_r never enters the zone its field keeps "
          "it out of", "exact (margin >= 0)", _keepout("margin_reference", "reference"), _starts_outside,
          applies=_has_field, judges="social.alpha"),
    Claim("ch4.robot-keepout", "Theorems 2-3", "the robot never enters the zone (reported, not assumed)",
          "exact (margin >= 0)", _keepout("margin_robot", "robot"), _starts_outside, applies=_has_field,
          judges="social.alpha"),
    Claim("ch4.velocity-limits", "(4.24), (4.26)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
          "exact", mobile.velocity_limits, kind=mobile.unconstrained_baseline("thesis")),
    Claim("ricl.social-saturated-keepout", "(4.17), (4.26)-(4.27)", "Kanayama's law as z_0 inside the saturation, "
          "on the same social reference, keeps the robot out of every zone", "exact (margin >= 0)",
          lambda r: mobile.robot_keepout(r.alternatives["kanayama-saturated"]), kind="ricl",
          applies=lambda r: _has_field(r) and "kanayama-saturated" in r.alternatives),
    Claim("ricl.social-guard-keepout", "(4.17), CBF filter", "Kanayama's law on the same social reference, guarded "
          "by the CBF filter, keeps the robot out of every zone", "exact (margin >= 0)",
          lambda r: mobile.robot_keepout(r.alternatives["cbf-guard"]), kind="ricl",
          applies=lambda r: bool(r.humans) and "cbf-guard" in r.alternatives),
    Claim("ch4.follow-approach", "(4.15), 4.4 case 2", "following, the reference settles on the boundary of the zone "
          "it enters", "5 cm", _approach, applies=_enters),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch4:SOCIAL_FIGURES", "mujoco:PLANT_FIGURES")
