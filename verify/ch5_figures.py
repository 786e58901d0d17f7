"""Figures of the Kobuki experiment of 5.6 in simulation (Figs. 5.6-5.9)."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from .ch4_figures import velocities
from .plotting import axes, finish


def paths(r):
    """Reference and robot with the keep-out zones (Figs. 5.6, 5.8)."""
    fig, ax = axes((6.4, 4.0))
    tr = r.trace
    ax.plot(tr.signals["p_r"][:, 0], tr.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(tr.x[:, 0], tr.x[:, 1], label=f"robot ({r.cfg['controller']})")
    for h in r.humans:
        w, v = np.linalg.eigh(h.Q)
        ang = np.degrees(np.arctan2(v[1, 0], v[0, 0]))
        ax.add_patch(Ellipse(h.center, 2 * h.radius / np.sqrt(w[0]), 2 * h.radius / np.sqrt(w[1]), angle=ang,
                             color="c", alpha=0.3))
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


KINEMATIC_FIGURES = {"paths": paths, "velocities": velocities}
