"""Figures of the Kobuki experiment of 5.6 in simulation (Figs. 5.6-5.9)."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from ricl.verify.figures.ch4 import tracking_error, velocities
from ricl.verify.figures.plotting import axes, caption, finish, region_slice, zone_snapshots


@caption("Reference and robot paths with the keep-out zones",
         "The robot's path should follow the reference and never enter a zone (cyan).", "Figs. 5.1, 5.6, 5.8")
def paths(r, label: str | None = None):
    """Reference and robot with the keep-out zones (Figs. 5.6, 5.8), walking humans as time-stamped snapshots."""
    fig, ax = axes((6.4, 4.0))
    tr = r.trace
    ax.plot(tr.signals["p_r"][:, 0], tr.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(tr.x[:, 0], tr.x[:, 1], label=f"robot ({label or r.cfg.get('controller', 'blf + neural')})")
    zones(ax, r.humans, tr.t, tr.x[:, 0:2], fill=True)
    return finish(fig, ax, "x [m]", "y [m]", equal=True, legend="outside")


def zones(ax, humans, t=None, robot=None, fill: bool = False):
    """The keep-out ellipses g = 0 of (5.9) of ``humans``, where they are at the times ``t`` (a walking human
    as time-stamped snapshots: :func:`ricl.verify.figures.plotting.zone_snapshots`), in the legend."""
    t = np.zeros(1) if t is None else np.asarray(t, float)
    for i, h in enumerate(humans):
        w, v = np.linalg.eigh(h.Q)
        ang = np.degrees(np.arctan2(v[1, 0], v[0, 0]))
        a, b = 2 * h.radius / np.sqrt(w[0]), 2 * h.radius / np.sqrt(w[1])

        def draw(c, alpha, label, a=a, b=b, ang=ang):
            style = dict(color="c", alpha=0.3 * alpha) if fill else dict(fill=False, color="c", alpha=alpha)
            return Ellipse(c, a, b, angle=ang, label=label, **style)

        centers = h.motion.position(t)
        zone_snapshots(ax, t, centers[:, None, :], draw, robot if i == 0 else None,
                       "keep-out zone g = 0 (5.9)" if i == 0 else None)


@caption("Theorem 4's inequality (5.20) over the robot's x-y slice of its region",
         "Red marks where V1' > -rho V1 at the run's initial errors: the proof's inequality fails there.")
def theorem4_region(r, n: int = 121):
    """The sign of (5.20) over the robot's x-y slice of Theorem 4's region, at the run's own Kanayama error,
    eta and heading at t = 0 and the reference's z_r(0) (the zones at rest): red where V1' > -rho V1 (or the
    robot or the reference lies in a zone); the run's path drawn on it."""
    import casadi as ca

    from ricl.verify import region
    from ricl.verify.parts import mobile

    cfg, tr = r.cfg, r.trace
    fig, ax = axes((6.4, 4.4))
    if cfg["controller"] != "blf" or not r.rho["rho"] > 0 or not all(h.motion.at_rest() for h in r.humans):
        ax.text(0.5, 0.5, "Theorem 4's region check needs the barrier-Lyapunov law with rho > 0\nand zones at rest",
                ha="center", va="center", transform=ax.transAxes)
        return finish(fig, ax, "x [m]", "y [m]", legend=False)
    kg = mobile.kinematic_gains(cfg)
    h, z, gs, _ = region.theorem4_inequality(kg, r.rho["rho"], r.humans, 1e-12)
    if gs is not None:   # outside the region (a zone): drawn as failing
        h = ca.if_else(ca.mmin(gs) > 0, h, 1.0)
    t = ca.SX.sym("t")
    zr = np.asarray(ca.Function("z_r", [t], [mobile.configured_reference(cfg, t)[1]])(0.0)).ravel()
    base = np.r_[tr.signals["e"][0], tr.signals["eta"][0], 0.0, 0.0, tr.x[0, 2], zr]
    reg = cfg["region"]
    region_slice(ax, h, z, base, 6, 7, np.linspace(*reg["x"], n), np.linspace(*reg["y"], n),
                 "V1' > -rho V1, or in a zone (e, eta, theta of t = 0)")
    zones(ax, r.humans)
    ax.plot(tr.x[:, 0], tr.x[:, 1], label="run")
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


KINEMATIC_FIGURES = {"paths": paths, "velocities": velocities, "theorem4_region": theorem4_region}


@caption("Norms of the RBF network weights", "The weights should stay bounded (Theorem 5).", "Fig. 5.3")
def weights(r):
    """Norms of the network weights (Fig. 5.3)."""
    fig, ax = axes()
    ax.plot(r.trace.t, r.trace.signals["norm_W_M"], label="|W_M|, the estimate of M_1 (5.39)")
    ax.plot(r.trace.t, r.trace.signals["norm_W_P"], label="|W_P|, the estimate of the rest of (5.39)")
    return finish(fig, ax, "t [s]", "Frobenius norm [-]")


@caption("Command and actual velocities against the actual-velocity limits k_a",
         "The actual v and omega should stay inside the green lines at every time (Theorem 5).", "Fig. 5.4")
def actual_velocities(r):
    """Command and actual velocities against the actual-velocity limits k_a (Fig. 5.4)."""
    return velocities(r, r.cfg["k_a"], "actual-velocity")


@caption("Reference and robot path with the keep-out ellipse",
         "The robot's path should follow the reference and never enter the zone.", "Fig. 5.1")
def dynamic_paths(r):
    """Reference and robot with the keep-out ellipse (Fig. 5.1)."""
    return paths(r)


@caption("Theorem 5's inequality (5.57) over the v-omega slice of its region",
         "Red marks where V3' > -rho2 V3 + varsigma2: the proof's inequality fails there.")
def theorem5_region(r, n: int = 101):
    """The sign of (5.57) over the v-omega slice of Theorem 5's region (inside the barrier |z_i| < k_a,i) at
    the initial pose, z_c = 0, z_c' = 0 and the weight error W_hat(0) - W* of the run (alpha_1 = 1): red where
    V3' > -rho2 V3 + varsigma2; the run's (v, omega) drawn on it."""
    from ricl.verify.parts.neural_region import theorem5_setup, theorem5_terms

    cfg, tr = r.cfg, r.trace
    st = theorem5_setup(cfg)
    h, z, _ = theorem5_terms(cfg, st["W_M"], st["W_P"], st["D"] * st["radius"])
    base = np.zeros(z.numel())
    base[0:3], base[9] = tr.x[0, 0:3], 1.0
    k = float(cfg["region"]["z"]) * np.asarray(cfg["k_a"], float)
    fig, ax = axes((6.0, 4.6))
    region_slice(ax, h, z, base, 3, 4, np.linspace(-k[0], k[0], n), np.linspace(-k[1], k[1], n),
                 "V3' > -rho2 V3 + varsigma2 (W~ = W~(0), z_c = 0)")
    ax.plot(tr.x[:, 3], tr.x[:, 4], label="run (v, omega)")
    return finish(fig, ax, "v [m/s]", "omega [rad/s]")


DYNAMIC_FIGURES = {"paths": dynamic_paths, "tracking": tracking_error, "weights": weights,
                   "velocities": actual_velocities, "theorem5_region": theorem5_region}
