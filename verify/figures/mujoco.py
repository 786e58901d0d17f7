"""Figures of the MuJoCo experiment scenarios: the same controller on ricl's model and on MuJoCo (no thesis
figure: the thesis's experiments ran on V-REP and a Kobuki), and the gap between the two plants."""

from __future__ import annotations

import numpy as np

from ricl.verify.figures.ch5 import zones
from ricl.verify.figures.plotting import axes, caption, finish, plt
from ricl.verify.parts.plant_gap import pose


@caption("The robot on ricl's model and on MuJoCo",
         "Where the two paths part, the plant (wheels, motors, contact) matters; the zones should hold on both.")
def model_vs_mujoco(r):
    """Reference, the robot on ricl's model and on MuJoCo, with the zones (the humans' at t = 0); None for a run
    on one plant."""
    if getattr(r, "model", None) is None:
        return None
    fig, ax = axes((6.4, 4.0))
    a, b = pose(r.trace), pose(r.model)
    ax.plot(r.trace.signals["p_r"][:, 0], r.trace.signals["p_r"][:, 1], "k--", label="reference")
    ax.plot(b[:, 0], b[:, 1], label="ricl's model")
    ax.plot(a[:, 0], a[:, 1], ":", lw=2, label="MuJoCo base")
    zones(ax, r.humans)
    return finish(fig, ax, "x [m]", "y [m]", equal=True)


@caption("The gap between the two plants and the inner loop's velocity errors",
         "The distance between the runs, and how well each inner loop tracks the commanded velocities.")
def plant_gap(r):
    """Top: the distance between the two runs' positions.  Bottom: the inner loop's velocity errors
    v - v_c and omega - omega_c on MuJoCo (solid) and on ricl's model (dotted); None for a run on one plant."""
    if getattr(r, "model", None) is None:
        return None
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True)
    t = r.trace.t
    a1.plot(t, np.linalg.norm(pose(r.trace)[:, :2] - pose(r.model)[:, :2], axis=1), label="|xi_MuJoCo - xi_model|")
    a1.set_ylabel("distance [m]")
    a1.legend(fontsize=7)
    for tr, style, name in ((r.trace, "-", "MuJoCo"), (r.model, ":", "model")):
        e = r.inner_loop_error(tr)
        a2.plot(t[-len(e):], e[:, 0], style, label=f"v - v_c [m/s] ({name})")
        a2.plot(t[-len(e):], e[:, 1], style, label=f"omega - omega_c [rad/s] ({name})")
    return finish(fig, a2, "t [s]", "v error [m/s], omega error [rad/s]")


PLANT_FIGURES = {"model_vs_mujoco": model_vs_mujoco, "plant_gap": plant_gap}


@caption("Tip position and surface force at the learned theta, on MuJoCo and on ricl's model",
         "The two plants should agree; the measured force carries the sensor's noise.", "Figs. 3.10(a), 3.11")
def arm_motion(r):
    """The tip's x_1 and the surface's force at the learned theta, on MuJoCo (measured, with the sensor's noise,
    and true) and on ricl's model."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True)
    a, b = r.final, r.model_final
    a1.plot(a["t"], a["x_r"][:, 0], "k--", label="reference x_r,1")
    a1.plot(b["t"], b["x"][:, 0], label="ricl's model")
    a1.plot(a["t"], a["x"][:, 0], ":", lw=2, label="MuJoCo")
    a1.axhline(r.cfg["wall"]["position"], color="0.5", lw=0.8, label="surface at rest")
    a1.set_ylabel("x_1 [m]")
    a1.legend(fontsize=7)
    a2.plot(a["t"], a["f"][:, 0], color="0.7", lw=0.5, label="MuJoCo, measured (noise)")
    a2.plot(a["t"], a["f_true"][:, 0], ":", lw=2, label="MuJoCo, true")
    a2.plot(b["t"], b["f_true"][:, 0], label="ricl's model")
    return finish(fig, a2, "t [s]", "f_1 [N]")


@caption("Algorithm 1's cost V per trial, on MuJoCo and on ricl's model",
         "Both should fall over the iterates and reach nearly the same V.", "Fig. 3.12")
def arm_learning(r):
    """Algorithm 1's cost V (3.9) per trial on MuJoCo and on ricl's model, iterates marked."""
    fig, ax = axes()
    for lr, name in ((r.learning, "MuJoCo"), (r.model_learning, "ricl's model")):
        line, = ax.plot(range(len(lr.V)), lr.V, ".", label=f"{name}: every trial")
        ax.plot(lr.accepted, [lr.V[i] for i in lr.accepted], "o-", color=line.get_color(), label=f"{name}: iterates")
    return finish(fig, ax, "trial", "V (3.9) [Q m^2 s + R N^2 s]")


ARM_FIGURES = {"arm_motion": arm_motion, "arm_learning": arm_learning}
