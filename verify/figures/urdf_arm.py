"""Figures of the URDF-arm scenarios (ch3-7dof, cbf-arm-7dof): the end effector's path in two projections
with the field's ball and the workspace box, Theorem 1's W, the joint torques."""

from __future__ import annotations

import numpy as np

from ricl.verify.figures.cbf import solve_times
from ricl.verify.figures.plotting import caption, finish, plt


@caption("Reference and end effector in two projections, with the field and the workspace box",
         "The end effector should follow the reference, bent by the field, and (filtered) stay inside the box.")
def path(r):
    """Reference x_r and end effector x in the x1-x2 and x2-x3 planes, with the field's ball (3.49) (its
    section through the centre) and, with the filter, the workspace box."""
    fig, axs = plt.subplots(1, 2, figsize=(9.0, 4.2))
    s = r.trace.signals
    c, r0 = np.asarray(r.cfg["field"]["center"], float), float(r.cfg["field"]["radius"])
    lo, hi = (np.asarray(r.cfg["workspace"][k], float) for k in ("lower", "upper"))
    phi = np.linspace(0, 2 * np.pi, 200)
    for ax, (i, j) in zip(axs, ((0, 1), (1, 2)), strict=True):
        ax.plot(s["x_r"][:, i], s["x_r"][:, j], "k--", label="reference x_r (3.45)")
        ax.plot(s["x"][:, i], s["x"][:, j], label="end effector x")
        ax.plot(c[i] + r0 * np.cos(phi), c[j] + r0 * np.sin(phi), color="tab:orange", lw=0.8,
                label="force field (3.49), section")
        if r.filt is not None:
            ax.plot([lo[i], hi[i], hi[i], lo[i], lo[i]], [lo[j], lo[j], hi[j], hi[j], lo[j]], color="tab:red",
                    lw=2.5, alpha=0.5, zorder=1, label="workspace box")
        finish(fig, ax, f"x{i + 1} [m]", f"x{j + 1} [m]", equal=True, legend=ax is axs[0])
    return fig


@caption("Theorem 1's W along the run (joint-space reading)",
         "W should not increase, and should equal W(0) - int s'K_q s (dashed) where the filter is off.")
def lyapunov(r):
    """W of Theorem 1's joint-space reading, its parameter part, and W(0) - int s'K_q s."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    s, t = r.trace.signals, r.trace.t
    ax.plot(t, s["W"], label="W = s'Ms/2 + Psi~'Gamma Psi~/2")
    ax.plot(t, s["psi_energy"], ":", label="Psi~'Gamma Psi~/2")
    if r.filt is None:
        ax.plot(t, s["W"][0] - r.trace.x[:, r.trace.state_names.index("int_sKs")], "k--", lw=0.8,
                label="W(0) - int s'K_q s")
    return finish(fig, ax, "t [s]", "W [J]")


@caption("Joint torques", "With the filter, faint lines are the nominal torques it changed.")
def torques(r):
    """Joint torques (nominal and, with the filter, returned)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    s, t = r.trace.signals, r.trace.t
    for i in range(r.arm.n):
        line, = ax.plot(t, s["tau"][:, i], lw=0.8, label=f"tau_{i + 1}")
        if r.filt is not None:
            ax.plot(t[:-1], s["u_nom"][:, i], color=line.get_color(), lw=0.5, alpha=0.4)
    return finish(fig, ax, "t [s]", "joint torque [N m]")


@caption("The learner's cost V per trial", "V should fall over the iterates (the field unknown to the learner).")
def learning(r):
    """The cost V (3.9) of every trial the learner ran, its iterates marked (the field unknown to it)."""
    if r.learning is None:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    lr = r.learning
    ax.plot(range(len(lr.V)), lr.V, ".", color="0.6", label="every trial")
    ax.plot(lr.accepted, [lr.V[i] for i in lr.accepted], "o-", label=f"iterates ({r.cfg['learner']})")
    return finish(fig, ax, "trial", "V (3.9) [m^2 s + N^2 s, weighted]")


def _filtered(fn):
    def drawn(r):
        return fn(r) if r.filt is not None else None

    drawn.caption = fn.caption
    return drawn


FIGURES = {"path": path, "lyapunov": lyapunov, "torques": torques, "learning": learning,
           "solve_times": _filtered(solve_times)}
