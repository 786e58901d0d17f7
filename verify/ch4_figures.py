"""Figures of the tracking experiment of 4.4 (Figs. 4.7-4.10); one function per figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def trajectory(r):
    """Desired and actual trajectories (Fig. 4.7)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    pr = r.trace.signals["p_r"]
    ax.plot(pr[:, 0], pr[:, 1], "k--", label="desired")
    ax.plot(r.trace.x[:, 0], r.trace.x[:, 1], label="robot")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def tracking_error(r):
    """Kanayama errors e_x, e_y, e_theta (Fig. 4.8)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, name in enumerate(("e_x [m]", "e_y [m]", "e_theta [rad]")):
        ax.plot(r.trace.t, r.trace.signals["e"][:, i], label=name)
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def velocities(r):
    """Control and actual velocities with their limits (Fig. 4.9)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    t, zc, z = r.trace.t, r.trace.signals["z_c"], r.trace.signals["z"]
    ax.plot(t, zc[:, 0], label="v_c")
    ax.plot(t, z[:, 0], ":", label="v")
    ax.plot(t, zc[:, 1], label="omega_c")
    ax.plot(t, z[:, 1], ":", label="omega")
    for k, ls in ((r.cfg["v_max"], "-"), (r.cfg["omega_max"], "--")):
        ax.axhline(k, color="tab:green", ls=ls, lw=0.8)
        ax.axhline(-k, color="tab:green", ls=ls, lw=0.8)
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def parameters(r):
    """Adaptive parameters psi_hat_j (Fig. 4.10)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for j in range(4):
        ax.plot(r.trace.t, r.trace.x[:, 8 + j], label=f"psi_hat_{j + 1}")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


FIGURES = {"trajectory": trajectory, "tracking_error": tracking_error, "velocities": velocities,
           "parameters": parameters}
