"""Figures of the MuJoCo experiment scenarios: the same controller on ricl's model and on MuJoCo (no thesis
figure: the thesis's experiments ran on V-REP and a Kobuki), and the gap between the two plants."""

from __future__ import annotations

import numpy as np

from ricl.verify.figures.ch5 import zones
from ricl.verify.figures.plotting import axes, finish, plt


def model_vs_mujoco(r):
    """Reference, the robot on ricl's model (perfect inner loop) and on MuJoCo, with the zones."""
    fig, ax = axes((6.4, 4.0))
    ax.plot(r.trace.signals["p_r"][:, 0], r.trace.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(r.model.x[:, 0], r.model.x[:, 1], label="ricl's model (z = z_c)")
    ax.plot(r.trace.x[:, 0], r.trace.x[:, 1], ":", lw=2, label="MuJoCo base")
    zones(ax, r.humans)
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


def plant_gap(r):
    """Top: the distance between the two runs' positions.  Bottom: the MuJoCo inner loop's velocity errors
    v - v_c and omega - omega_c (zero on ricl's model)."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True)
    t = r.trace.t
    a1.plot(t, np.linalg.norm(r.trace.x[:, :2] - r.model.x[:, :2], axis=1), label="|xi_MuJoCo - xi_model|")
    a1.set_ylabel("[m]")
    a1.legend(fontsize=7)
    e = r.trace.signals["z"][1:] - r.trace.u               # the velocity at the end of each period - its command
    a2.plot(t[1:], e[:, 0], label="v - v_c [m/s]")
    a2.plot(t[1:], e[:, 1], label="omega - omega_c [rad/s]")
    return finish(fig, a2, "t [s]")


PLANT_FIGURES = {"model_vs_mujoco": model_vs_mujoco, "plant_gap": plant_gap}
