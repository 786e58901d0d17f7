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


def _adaptive_vs_lqr(r, adaptive, lqr, reference, name: str, ylabel: str):
    """Plot an (N, n) signal of the ADP run (explore then learned) against the LQR loop."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    n = r.problem.n
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    for i in range(n):
        sfx = f"[{i}]" if n > 1 else ""
        if reference is not None:
            ax.plot(t, reference[:, i], "k:", label=f"x_d{sfx}")
        ax.plot(r.optimal.t, lqr[:, i], "--", label=f"LQR {name}{sfx}")
        ax.plot(t, adaptive[:, i], label=f"ADP {name}{sfx}")
    ax.axvline(r.explore_time, color="0.7", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _joined(r, key):
    n = r.problem.n
    return np.vstack([r.explore.signals[key].reshape(-1, n), r.learned.signals[key][1:].reshape(-1, n)])


def position(r):
    """Desired and actual position: ADP run (explore, then learned) vs LQR (Figs. 2.3, 2.7, 2.10)."""
    cols = _position_cols(r)
    x = np.vstack([r.explore.x[:, cols], r.learned.x[1:, cols]])
    return _adaptive_vs_lqr(r, x, r.optimal.x[:, cols], _joined(r, "x_d"), "x", "position [m]")


def force(r):
    """Interaction force f of (2.20): ADP run vs LQR (Figs. 2.4, 2.8, 2.11)."""
    fo = r.optimal.signals["f"].reshape(-1, r.problem.n)
    return _adaptive_vs_lqr(r, _joined(r, "f"), fo, None, "f", "f [N]")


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
