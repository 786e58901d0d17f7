"""Figures of the tracking experiment of 4.4 (Figs. 4.7-4.10); one function per figure."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ricl.verify.figures.plotting import axes, caption, finish, limits, region_slice, zone_snapshots


@caption("Desired and actual trajectories", "The robot's path should converge onto the desired one.", "Fig. 4.7")
def trajectory(r):
    """Desired and actual trajectories (Fig. 4.7)."""
    fig, ax = axes((6.4, 4.0))
    pr = r.trace.signals["p_r"]
    ax.plot(pr[:, 0], pr[:, 1], "k--", label="desired")
    ax.plot(r.trace.x[:, 0], r.trace.x[:, 1], label="robot")
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


@caption("Tracking errors e_x, e_y, e_theta in the robot's frame",
         "The errors should converge to zero (Theorem 2).", "Figs. 4.8, 5.2")
def tracking_error(r):
    """Kanayama errors e_x, e_y, e_theta (Fig. 4.8)."""
    fig, ax = axes()
    for i, name in enumerate(("e_x [m]", "e_y [m]", "e_theta [rad]")):
        ax.plot(r.trace.t, r.trace.signals["e"][:, i], label=name)
    return finish(fig, ax, "t [s]", "e [m], e_theta [rad]")


@caption("Command and actual velocities against their limits",
         "The commands v_c, omega_c should never cross the green limits; the actual velocities should follow them.",
         "Figs. 4.9, 5.7, 5.9")
def velocities(r, bounds=None, which: str = "command"):
    """Control and actual velocities, v above and omega below, with their limits ``bounds`` = (v, omega)
    (default the command limits; ``which`` names them in the legend) (Fig. 4.9; Fig. 5.4 with the
    actual-velocity limits k_a)."""
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 4.6), sharex=True)
    t, zc, z = r.trace.t, r.trace.signals["z_c"], r.trace.signals["z"]
    bounds = bounds if bounds is not None else (r.cfg["v_max"], r.cfg["omega_max"])
    for ax, i, name, unit, k in ((a1, 0, "v", "m/s", bounds[0]), (a2, 1, "omega", "rad/s", bounds[1])):
        ax.plot(t, zc[:, i], label=f"command {name}_c")
        ax.plot(t, z[:, i], ":", label=f"actual {name}")
        limits(ax, ((k, "--", f"{which} limit +-{k:g} {unit}"),))
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(fontsize=7, loc="upper right")
    return finish(fig, a2, "t [s]", legend=False)


@caption("Adaptive parameters psi_hat of the dynamic controller",
         "The estimates should stay bounded (Theorem 3), not necessarily converge to the true values.", "Fig. 4.10")
def parameters(r):
    """Adaptive parameters psi_hat_j (Fig. 4.10)."""
    fig, ax = axes()
    for j in range(4):
        ax.plot(r.trace.t, r.trace.x[:, 8 + j], label=f"psi_hat_{j + 1}")
    return finish(fig, ax, "t [s]", "psi_hat_j (4.39) [SI units of its regressor column]")


@caption("Theorem 2's inequality (4.33) over the e_x-e_y slice of its region",
         "Red marks where V1' > -rho V1: the proof's inequality fails there, next to e = 0.")
def theorem2_region(r, n: int = 161):
    """The sign of (4.33) over the slice e_x-e_y of Theorem 2's region (e_theta = 0, eta = 0, the
    reference's v_r and omega_r at t = 0; Theorem 2 assumes a perfect inner loop, z = z_c): where
    V1' > -rho V1 the proof's inequality fails.  The run's (e_x, e_y) is drawn on it, with the run's own
    inner loop (the dynamic one on ch4-tracking) and its own e_theta and eta off the slice."""
    import casadi as ca

    from ricl.ocp.unicycle import sine_reference
    from ricl.verify import region
    from ricl.verify.parts import mobile

    cfg = r.cfg
    fig, ax = axes((6.0, 5.0))
    if cfg["controller"] != "saturated" or cfg["nominal"] != "least-squares" or not r.rho["holds"]:
        ax.text(0.5, 0.5, "Theorem 2 is about the least-squares law (4.30) with rho > 0:\nno region to draw here",
                ha="center", va="center", transform=ax.transAxes)
        return finish(fig, ax, "e_x [m]", "e_y [m]", legend=False)
    kg = mobile.kinematic_gains(cfg)
    h, z, _ = region.theorem2_inequality(kg, r.rho["rho"], cfg["saturation"] == "unit-slope", 1e-12)
    t = ca.SX.sym("t")
    ref = sine_reference(t, float(cfg["reference"]["speed"]), float(cfg["reference"]["phase"]))[1]
    zr = np.asarray(ca.Function("z_r", [t], [ref])(0.0)).ravel()
    ew = np.asarray(cfg["region"]["e"], float)
    region_slice(ax, h, z, [0, 0, 0, 0, 0, 0, zr[0], zr[1]], 0, 1, np.linspace(-ew[0], ew[0], n),
                 np.linspace(-ew[1], ew[1], n), "V1' > -rho V1 (e_theta = 0, eta = 0)")
    e = r.trace.signals["e"]
    ax.plot(e[:, 0], e[:, 1], label="run (e_x, e_y)")
    return finish(fig, ax, "e_x [m]", "e_y [m]", equal=True)


FIGURES = {"trajectory": trajectory, "tracking_error": tracking_error, "velocities": velocities,
           "parameters": parameters, "theorem2_region": theorem2_region}


def social_zones(ax, r, robot=None):
    """Each human's zone kept out of (blue dashed) and, where the robot may enter, the outer zone (green dashed),
    where the humans are (walking ones as time-stamped snapshots)."""
    tr = r.trace
    hum = np.asarray(tr.signals["human"]).reshape(tr.t.size, -1, 2)
    for i, h in enumerate(r.humans):
        zone_snapshots(ax, tr.t, hum[:, i:i + 1], lambda c, radius=h.radius, **s: plt.Circle(
            c, radius, fill=False, color="tab:blue", ls="--", **s), robot if i == 0 else None,
            f"zone kept out of ({h.radius:g} m)" if i == 0 else None)
        if h.enter_radius:
            zone_snapshots(ax, tr.t, hum[:, i:i + 1], lambda c, radius=h.enter_radius, **s: plt.Circle(
                c, radius, fill=False, color="tab:green", ls="--", **s), None,
                f"zone entered ({h.enter_radius:g} m)" if i == 0 else None, walks=False)


@caption("Desired path, social reference and robot around the humans' zones",
         "The robot should keep out of each blue zone; with alpha > 0 it deviates from the desired path.",
         "Figs. 4.11, 4.12")
def social_paths(r):
    """Desired path, social reference and robot around the humans' zones (Figs. 4.11-4.12)."""
    fig, ax = axes((6.4, 4.4))
    tr = r.trace
    ax.plot(tr.signals["xi_d"][:, 0], tr.signals["xi_d"][:, 1], "k:", label="desired xi_d")
    ax.plot(tr.x[:, 0], tr.x[:, 1], "--", label="social reference xi_r")
    ax.plot(tr.x[:, 5], tr.x[:, 6], label="robot")
    social_zones(ax, r, tr.x[:, 5:7])
    return finish(fig, ax, "x [m]", "y [m]", equal=True, legend="outside")


@caption("Margins of the reference and the robot to each zone", "A margin below zero means inside the zone.")
def social_margins(r):
    """Margins of reference and robot to each zone over time (negative: inside)."""
    fig, ax = axes()
    for key, ls in (("margin_reference", "--"), ("margin_robot", "-")):
        m = r.trace.signals[key]
        for i in range(m.shape[1]):
            ax.plot(r.trace.t, m[:, i], ls=ls, label=f"{key.split('_')[1]} / human {i}")
    ax.axhline(0, color="k", lw=0.8)
    return finish(fig, ax, "t [s]", "margin [m]")


@caption("The robot's path under the thesis's law and under ricl's alternatives",
         "Compare which law keeps out of the zone and how far each strays from the social reference.")
def social_laws(r):
    """The robot's path under the thesis's law (4.30) and under each of ricl's laws run beside it
    (``compare``), around the zones at t = 0: which law to deploy."""
    fig, ax = axes((6.4, 4.4))
    tr = r.trace
    ax.plot(tr.x[:, 0], tr.x[:, 1], "k--", lw=0.8, label="social reference xi_r")
    ax.plot(tr.x[:, 5], tr.x[:, 6], label="thesis: least-squares (4.30)")
    for name, x in r.alternatives.items():
        xy = x.trace.x[:, 5:7] if name == "kanayama-saturated" else x.trace.x[:, 0:2]
        ax.plot(xy[:, 0], xy[:, 1], label=f"ricl: {name}")
    social_zones(ax, r)
    return finish(fig, ax, "x [m]", "y [m]", equal=True, legend="outside")


SOCIAL_FIGURES = {"paths": social_paths, "margins": social_margins, "velocities": velocities, "laws": social_laws}


@caption("The robot's path for every alpha of the proxemics field",
         "The path should deviate more from the desired one as alpha grows (alpha = 0 follows it).", "Fig. 4.11")
def alpha_paths(r):
    """Social references for every alpha of a sweep around the human (Fig. 4.11); the desired path is drawn
    last, thin, so that the alpha = 0 path (on it) shows beneath."""
    fig, ax = axes((6.4, 4.4))
    first = r.runs[0]
    for k, x in enumerate(r.runs):
        ax.plot(x.trace.x[:, 5], x.trace.x[:, 6], lw=3.0 if k == 0 else 1.5,
                label=f"robot, alpha = {x.cfg['social']['alpha']:g}")
    ax.plot(first.trace.signals["xi_d"][:, 0], first.trace.signals["xi_d"][:, 1], "k--", lw=0.8, zorder=5,
            label="desired xi_d")
    social_zones(ax, first)
    return finish(fig, ax, "x [m]", "y [m]", equal=True, legend="outside")


#: the alpha sweep of 4.4 (ch4-keepout-alpha)
ALPHA_FIGURES = {"paths": alpha_paths}
