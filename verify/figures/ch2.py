"""Figures of section 2.3 (Figs. 2.3-2.5, 2.7-2.12): one function per figure, each returns it."""

from __future__ import annotations

import numpy as np

from ricl.verify.figures.plotting import axes, caption, finish


def _position_cols(r):
    n = r.problem.n
    off = n if r.problem.mass else 0
    return slice(off, off + n)


def _adaptive_vs_lqr(r, adaptive, lqr, reference, name: str, ylabel: str):
    """Plot an (N, n) signal of the ADP run (explore then learned) against the LQR loop."""
    fig, ax = axes()
    n = r.problem.n
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    for i in range(n):
        sfx = f"[{i}]" if n > 1 else ""
        if reference is not None:
            ax.plot(t, reference[:, i], "k:", label=f"x_d{sfx}")
        ax.plot(r.optimal.t, lqr[:, i], "--", label=f"LQR {name}{sfx}")
        ax.plot(t, adaptive[:, i], label=f"ADP {name}{sfx}")
    ax.axvline(r.explore_time, color="0.7", lw=0.8, label="end of exploration (learned gain from here)")
    return finish(fig, ax, "t [s]", ylabel)


def _joined(r, key):
    n = r.problem.n
    return np.vstack([r.explore.signals[key].reshape(-1, n), r.learned.signals[key][1:].reshape(-1, n)])


@caption("Desired and actual position: ADP against LQR",
         "After exploration (grey line) the ADP run's position should lie on the LQR loop's.", "Figs. 2.3, 2.7, 2.10")
def position(r):
    """Desired and actual position: ADP run (explore, then learned) vs LQR (Figs. 2.3, 2.7, 2.10)."""
    cols = _position_cols(r)
    x = np.vstack([r.explore.x[:, cols], r.learned.x[1:, cols]])
    return _adaptive_vs_lqr(r, x, r.optimal.x[:, cols], _joined(r, "x_d"), "x", "position [m]")


@caption("Interaction force: ADP against LQR",
         "After exploration (grey line) the ADP run's force should lie on the LQR loop's.", "Figs. 2.4, 2.8, 2.11")
def force(r):
    """Interaction force f of (2.20): ADP run vs LQR (Figs. 2.4, 2.8, 2.11)."""
    fo = r.optimal.signals["f"].reshape(-1, r.problem.n)
    return _adaptive_vs_lqr(r, _joined(r, "f"), fo, None, "f", "f [N]")


@caption("Error of the impedance gains per policy iteration",
         "||K_k - K*|| should fall at every iteration, to the floor the data allow.", "Figs. 2.5, 2.9, 2.12")
def gain_error(r):
    """||K_k - K*|| per iteration, log scale (Figs. 2.5, 2.9, 2.12)."""
    fig, ax = axes()
    e = np.array(r.gain_errors()) * np.linalg.norm(r.lqr.K)
    ax.semilogy(np.arange(e.size), np.maximum(e, 1e-16), "o-")
    ax.grid(True, which="both", alpha=0.3)
    return finish(fig, ax, "iteration k", "||K_k - K*|| [gain units: N s/m, N/m]", legend=False)


FIGURES = {"position": position, "force": force, "gain_error": gain_error}


@caption("The arm's position against the ideal inner loop",
         "The arm's x should follow the impedance model's virtual x_0 and the ideal loop's x.", "Fig. 2.3")
def arm_position(r):
    """Chapter-2 run with the arm inner loop: the arm's x, the virtual x_0 and the ideal loop's x."""
    fig, ax = axes()
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    x = np.concatenate([r.explore.signals["xi"][:, 1], r.learned.signals["xi"][1:, 1]])
    x0 = np.concatenate([r.explore.signals["x_0"], r.learned.signals["x_0"][1:]])
    ti = np.concatenate([r.ideal.explore.t, r.ideal.learned.t[1:]])
    xi = np.concatenate([r.ideal.explore.x[:, 1], r.ideal.learned.x[1:, 1]])
    ax.plot(ti, xi, "--", label="ideal inner loop x")
    ax.plot(t, x0, ":", label="virtual x_0 (impedance model)")
    ax.plot(t, x, label="arm x")
    ax.axvline(r.ideal.explore_time, color="0.7", lw=0.8, label="end of exploration")
    return finish(fig, ax, "t [s]", "position [m]")


@caption("Inner-loop joint tracking error", "Slotine-Li's joint error should shrink after the start.", "Fig. 2.6")
def arm_tracking(r):
    """Inner-loop joint tracking error |q - q_d| (Fig. 2.6)."""
    fig, ax = axes()
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    e = np.concatenate([r.explore.signals["joint_error"], r.learned.signals["joint_error"][1:]])
    ax.semilogy(t, np.maximum(e, 1e-12))
    return finish(fig, ax, "t [s]", "|q - q_d| [rad]", legend=False)


ARM_FIGURES = {"position": arm_position, "tracking": arm_tracking}
