"""Figures of the Kobuki experiment of 5.6 in simulation (Figs. 5.6-5.9)."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from ricl.verify.figures.ch4 import tracking_error, velocities
from ricl.verify.figures.plotting import axes, finish


def paths(r, label: str | None = None):
    """Reference and robot with the keep-out zones (Figs. 5.6, 5.8)."""
    fig, ax = axes((6.4, 4.0))
    tr = r.trace
    ax.plot(tr.signals["p_r"][:, 0], tr.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(tr.x[:, 0], tr.x[:, 1], label=f"robot ({label or r.cfg.get('controller', 'blf + neural')})")
    for h in r.humans:
        w, v = np.linalg.eigh(h.Q)
        ang = np.degrees(np.arctan2(v[1, 0], v[0, 0]))
        ax.add_patch(Ellipse(h.center, 2 * h.radius / np.sqrt(w[0]), 2 * h.radius / np.sqrt(w[1]), angle=ang,
                             color="c", alpha=0.3))
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


KINEMATIC_FIGURES = {"paths": paths, "velocities": velocities}


def weights(r):
    """Norms of the network weights (Fig. 5.3)."""
    fig, ax = axes()
    ax.plot(r.trace.t, r.trace.signals["norm_W_M"], label="|W_M|")
    ax.plot(r.trace.t, r.trace.signals["norm_W_P"], label="|W_P|")
    return finish(fig, ax, "t [s]")


def actual_velocities(r):
    """Command and actual velocities against the actual-velocity limits k_a (Fig. 5.4)."""
    return velocities(r, r.cfg["k_a"])


def dynamic_paths(r):
    """Reference and robot with the keep-out ellipse (Fig. 5.1)."""
    return paths(r)


DYNAMIC_FIGURES = {"paths": dynamic_paths, "tracking": tracking_error, "weights": weights,
                   "velocities": actual_velocities}
