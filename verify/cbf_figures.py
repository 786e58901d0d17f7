"""Figures of the safety-filter scenarios: paths with the zones, margins, commands, solve times."""

from __future__ import annotations

import numpy as np

from .ch5_figures import paths as zone_paths
from .plotting import axes, finish, limits, plt


def paths(r):
    """Reference, robot (and the BLF robot of cbf-vs-blf) with the zones at t = 0 and the humans' walks."""
    fig = zone_paths(r)
    ax = fig.axes[0]
    t = r.trace.t
    for h in r.humans:
        if np.any(h.velocity):
            c = h.center[None, :] + t[[0, -1], None] * h.velocity[None, :]
            ax.plot(c[:, 0], c[:, 1], "c:", lw=0.8)
    if r.blf is not None:
        ax.plot(r.blf.trace.x[:, 0], r.blf.trace.x[:, 1], label="robot (blf, chapter 5)")
    ax.legend(fontsize=7)
    return fig


def margins(r):
    """Distance of the robot to the nearest zone boundary (negative inside), and the filter's
    look-ahead barrier h."""
    fig, ax = axes()
    tr = r.trace
    ax.plot(tr.t, tr.signals["margin_robot"].min(axis=1), label="robot margin (filter)")
    if "h_lookahead" in tr.signals:
        ax.plot(tr.t, tr.signals["h_lookahead"].min(axis=1), ":", label="look-ahead barrier h")
    if r.blf is not None:
        ax.plot(r.blf.trace.t, r.blf.trace.signals["margin_robot"].min(axis=1), label="robot margin (blf)")
    ax.axhline(0.0, color="k", lw=0.8)
    return finish(fig, ax, "t [s]", "min over humans [m]")


def commands(r):
    """Filtered and nominal commands against the box (and the BLF commands of cbf-vs-blf)."""
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.0))
    tr = r.trace
    for ax, i, name, k in ((a1, 0, "v [m/s]", r.cfg["v_max"]), (a2, 1, "omega [rad/s]", r.cfg["omega_max"])):
        ax.plot(tr.t[:-1], np.clip(tr.signals["z_nom"][:, i], -2 * k, 2 * k), color="0.7", lw=0.8,
                label="nominal (clipped to 2x the limit for display)")
        ax.plot(tr.t, tr.signals["z_c"][:, i], label="filtered")
        if r.blf is not None:
            ax.plot(r.blf.trace.t, r.blf.trace.signals["z_c"][:, i], "--", label="blf")
        limits(ax, ((k, "-"),))
        ax.set_ylabel(name)
    a1.legend(fontsize=7)
    return finish(fig, a2, "t [s]", legend=False)


def solve_times(r):
    """Wall time of every filter call, by outcome."""
    fig, ax = axes()
    s = r.trace.signals
    t = r.trace.t[:-1]
    for code, name in enumerate(("inactive", "solved", "relaxed", "failed")):
        sel = s["filter_status"] == code
        if sel.any():
            ax.semilogy(t[sel], s["filter_time_us"][sel], ".", ms=1, label=f"{name} ({int(sel.sum())} steps)")
    return finish(fig, ax, "t [s]", "filter call [us]")


FIGURES = {"paths": paths, "margins": margins, "commands": commands, "solve_times": solve_times}
