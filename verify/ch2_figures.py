"""Figures of section 2.3 (Figs. 2.3-2.5, 2.7-2.12): one function per figure, each returns it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _position_cols(r):
    n = r.problem.n
    off = n if r.problem.mass else 0
    return slice(off, off + n)


def position(r):
    """Desired and actual position: ADP run (explore, then learned) vs LQR (Figs. 2.3, 2.7, 2.10)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    cols = _position_cols(r)
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    x = np.vstack([r.explore.x[:, cols], r.learned.x[1:, cols]])
    xd = np.vstack([r.explore.signals["x_d"].reshape(-1, r.problem.n),
                    r.learned.signals["x_d"][1:].reshape(-1, r.problem.n)])
    for i in range(r.problem.n):
        sfx = f"[{i}]" if r.problem.n > 1 else ""
        ax.plot(t, xd[:, i], "k:", label=f"x_d{sfx}")
        ax.plot(r.optimal.t, r.optimal.x[:, cols][:, i], "--", label=f"LQR x{sfx}")
        ax.plot(t, x[:, i], label=f"ADP x{sfx}")
    ax.axvline(r.explore_time, color="0.7", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position [m]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def force(r):
    """Interaction force f of (2.20): ADP run vs LQR (Figs. 2.4, 2.8, 2.11)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    n = r.problem.n
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    f = np.vstack([r.explore.signals["f"].reshape(-1, n), r.learned.signals["f"][1:].reshape(-1, n)])
    fo = r.optimal.signals["f"].reshape(-1, n)
    for i in range(n):
        sfx = f"[{i}]" if n > 1 else ""
        ax.plot(r.optimal.t, fo[:, i], "--", label=f"LQR f{sfx}")
        ax.plot(t, f[:, i], label=f"ADP f{sfx}")
    ax.axvline(r.explore_time, color="0.7", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("f [N]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def gain_error(r):
    """||K_k - K*|| per iteration, log scale (Figs. 2.5, 2.9, 2.12)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    e = np.array(r.gain_errors()) * np.linalg.norm(r.lqr.K)
    ax.semilogy(np.arange(e.size), np.maximum(e, 1e-16), "o-")
    ax.set_xlabel("iteration k")
    ax.set_ylabel("||K_k - K*||")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


FIGURES = {"position": position, "force": force, "gain_error": gain_error}
