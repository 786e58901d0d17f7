"""Figures of the Kobuki experiment of 5.6 in simulation (Figs. 5.6-5.9)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def paths(r):
    """Reference and robot with the keep-out zones (Figs. 5.6, 5.8)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    tr = r.trace
    ax.plot(tr.signals["p_r"][:, 0], tr.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(tr.x[:, 0], tr.x[:, 1], label=f"robot ({r.cfg['controller']})")
    for h in r.humans:
        w, v = np.linalg.eigh(h.Q)
        ang = np.degrees(np.arctan2(v[1, 0], v[0, 0]))
        from matplotlib.patches import Ellipse

        ax.add_patch(Ellipse(h.center, 2 * h.radius / np.sqrt(w[0]), 2 * h.radius / np.sqrt(w[1]), angle=ang,
                             color="c", alpha=0.3))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def velocities(r):
    """Command velocities against the limits (Figs. 5.7, 5.9)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    zc = r.trace.signals["z_c"]
    ax.plot(r.trace.t, zc[:, 0], label="v")
    ax.plot(r.trace.t, zc[:, 1], label="omega")
    for k, ls in ((r.cfg["v_max"], "-"), (r.cfg["omega_max"], "--")):
        ax.axhline(k, color="tab:green", ls=ls, lw=0.8)
        ax.axhline(-k, color="tab:green", ls=ls, lw=0.8)
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


KINEMATIC_FIGURES = {"paths": paths, "velocities": velocities}
