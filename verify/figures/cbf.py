"""Figures of the safety-filter scenarios: paths with the zones, margins, commands, solve times."""

from __future__ import annotations

import numpy as np

from ricl.verify.figures.ch5 import paths as zone_paths
from ricl.verify.figures.plotting import axes, caption, finish, limits, plt


@caption("Reference and robot paths with the zones (walking humans at stamped times)",
         "The filtered robot should never enter a zone; compare zones and robot at the same time stamp.")
def paths(r):
    """Reference, robot (and the BLF robot of cbf-vs-blf) with the zones where the humans are: a walking
    crowd as its walks and time-stamped snapshots (:func:`ricl.verify.figures.ch5.paths`)."""
    fig = zone_paths(r, f"{r.cfg['nominal']} + CBF filter" if r.filt is not None else f"{r.cfg['nominal']}, unfiltered")
    ax = fig.axes[0]
    if r.blf is not None:
        ax.plot(r.blf.trace.x[:, 0], r.blf.trace.x[:, 1], label="robot (blf, chapter 5)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return fig


@caption("Distance to the nearest zone and the filter's barrier",
         "Both should stay at or above zero (black line) at every step.")
def margins(r):
    """Distance of the robot to the nearest zone boundary (negative inside), and the filter's
    look-ahead barrier h."""
    fig, ax = axes()
    tr = r.trace
    ax.plot(tr.t, tr.signals["min_margin_robot"], label="robot margin (filter)")
    if "min_h_filter" in tr.signals:
        ax.plot(tr.t, tr.signals["min_h_filter"], ":", label="look-ahead barrier h")
    if r.blf is not None:
        ax.plot(r.blf.trace.t, r.blf.trace.signals["margin_robot"].min(axis=1), label="robot margin (blf)")
    ax.axhline(0.0, color="k", lw=0.8)
    return finish(fig, ax, "t [s]", "min over humans [m]")


@caption("Filtered and nominal commands against the velocity box",
         "The filtered command should stay inside the green limits and equal the nominal one when that is safe.")
def commands(r):
    """Filtered and nominal commands against the box (and the BLF commands of cbf-vs-blf)."""
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.0))
    tr = r.trace
    for ax, i, name, k in ((a1, 0, "v [m/s]", r.cfg["v_max"]), (a2, 1, "omega [rad/s]", r.cfg["omega_max"])):
        ax.plot(tr.t[:-1], np.clip(tr.signals["u_nom"][:, i], -2 * k, 2 * k), color="0.7", lw=0.8,
                label="nominal (clipped to 2x the limit for display)")
        ax.plot(tr.t, tr.signals["z_c"][:, i], label="filtered")
        if r.blf is not None:
            ax.plot(r.blf.trace.t, r.blf.trace.signals["z_c"][:, i], "--", label="blf")
        limits(ax, ((k, "-", f"box +-{k:g}"),))
        ax.set_ylabel(name)
    a1.legend(fontsize=7)
    return finish(fig, a2, "t [s]", legend=False)


@caption("Wall time of every filter call, by solver outcome",
         "Inactive calls are the fast floor; any 'infeasible' or 'failed' step is listed in the legend.")
def solve_times(r):
    """Wall time of every filter call, by outcome."""
    fig, ax = axes()
    s = r.trace.signals
    t = r.trace.t[:-1]
    from ricl.controllers.safety_filter import STATUS

    for code, name in enumerate(STATUS):
        sel = s["filter_status"] == code
        if sel.any():
            ax.semilogy(t[sel], s["filter_time_us"][sel], ".", ms=1, label=f"{name} ({int(sel.sum())} steps)")
    return finish(fig, ax, "t [s]", "filter call [us]")


FIGURES = {"paths": paths, "margins": margins, "commands": commands, "solve_times": solve_times}


@caption("End effector, reference and workspace limits",
         "The filtered end effector should stay on the allowed side of the red limits the reference crosses.")
def arm_path(r):
    """End effector, reference and the workspace limits (cbf-arm)."""
    fig, ax = axes((5.0, 5.0))
    s = r.trace.signals
    ax.plot(s["x_r"][:, 0], s["x_r"][:, 1], "k--", label="reference x_r")
    ax.plot(s["x"][:, 0], s["x"][:, 1], label="end effector (filtered)")
    lo, hi = np.minimum(s["x_r"].min(axis=0), s["x"].min(axis=0)), np.maximum(s["x_r"].max(axis=0), s["x"].max(axis=0))
    span = np.linspace(lo - 0.05, hi + 0.05, 2)
    for k, w in enumerate(r.cfg["workspace"]):
        n, d = np.asarray(w["normal"], float), float(w["offset"])
        n = n / np.linalg.norm(n)
        if abs(n[0]) >= abs(n[1]):
            ys = span[:, 1]
            ax.plot((d - n[1] * ys) / n[0], ys, color="tab:red", label="workspace limit n'x = d" if k == 0 else None)
        else:
            xs = span[:, 0]
            ax.plot(xs, (d - n[0] * xs) / n[1], color="tab:red", label="workspace limit n'x = d" if k == 0 else None)
    return finish(fig, ax, "x1 [m]", "x2 [m]", equal=True)


@caption("Nominal and filtered joint torques", "The filter should change the torques only near the limit.")
def arm_torques(r):
    """Nominal and filtered joint torques."""
    fig, ax = axes()
    s, t = r.trace.signals, r.trace.t
    for i in range(2):
        ax.plot(t[:-1], s["tau_nom"][:, i], color="0.6", lw=0.8, label=f"tau_{i + 1} nominal")
        ax.plot(t, s["tau"][:, i], label=f"tau_{i + 1} filtered")
    return finish(fig, ax, "t [s]", "joint torque [N m]")


@caption("Distance to the workspace limits and the second-order barrier psi",
         "Both should stay at or above zero (black line).")
def arm_margin(r):
    """Distance to the workspace limits and the filter's barrier psi = h' + alpha1 h."""
    fig, ax = axes()
    s, t = r.trace.signals, r.trace.t
    ax.plot(t, s["h_workspace"].min(axis=1), label="min_j (d_j - n_j' x) [m]")
    if "h_filter" in s:
        ax.plot(t, s["h_filter"].min(axis=1), ":", label="psi = h' + alpha1 h [m/s]")
    ax.axhline(0.0, color="k", lw=0.8)
    return finish(fig, ax, "t [s]", "h [m], psi [m/s]")


ARM_FIGURES = {"path": arm_path, "torques": arm_torques, "margin": arm_margin, "solve_times": solve_times}
