"""Figures of section 3.4 (Figs. 3.2-3.8): trajectories and forces of the first and last three
iterates, and cost/parameters per trial.  One function per figure, each returns it."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ricl.verify.figures.plotting import caption


def _styled(r):
    acc = r.primary.result.accepted
    first, last = acc[:3], acc[-3:]
    for k, i in enumerate(first):
        if i in r.traces:
            yield i, r.traces[i], dict(color="tab:blue", marker="s", markevery=400, lw=0.8 + 0.6 * k,
                                      label=f"iterate {acc.index(i)}")
    for k, i in enumerate(last):
        if i in r.traces and i not in first:
            yield i, r.traces[i], dict(color="tab:red", marker="o", markevery=400, lw=0.8 + 0.6 * k,
                                      label=f"iterate {acc.index(i)}")


def _field(ax, r):
    env = r.trial.setup.environment
    if hasattr(env, "center"):
        ax.add_patch(plt.Circle(env.center, env.radius, fill=False, ls="--", color="tab:green",
                                label="force field boundary (3.49)"))
        ax.plot(*env.center, "+", color="tab:green")


def _paths(r, signal: str, title: str):
    if r.trial.setup.parametrisation == "minimum-jerk":
        return _positions_in_time(r, signal, title)
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    _field(ax, r)
    for _, tr, style in _styled(r):
        x = tr.signals[signal]
        if np.all(np.isfinite(x)):
            ax.plot(x[:, 0], x[:, 1], **style)
    tt = r.optimum_trace.signals["x_t"]
    ax.plot(tt[:, 0], tt[:, 1], "k--", label="task x_t")
    xo = r.optimum_trace.signals[signal]
    ax.plot(xo[:, 0], xo[:, 1], color="tab:purple", lw=1.5, ls=":", label="at theta*")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return fig


def _positions_in_time(r, signal: str, title: str):
    """1-D task (3.5): the X coordinate against time (Figs. 3.10a/b), the wall as a line."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for _, tr, style in _styled(r):
        x = tr.signals[signal][:, 0]
        if np.all(np.isfinite(x)):
            ax.plot(tr.t, x, **{**style, "markevery": max(1, tr.t.size // 10)})
    ot = r.optimum_trace
    ax.plot(ot.t, ot.signals["x_t"][:, 0], "k--", label="task x_t")
    ax.plot(ot.t, ot.signals[signal][:, 0], color="tab:purple", ls=":", label="at theta*")
    env = r.trial.setup.environment
    if hasattr(env, "position"):
        ax.axhline(env.position, color="tab:green", ls="--", label="surface at rest")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m] (relative to the start)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return fig


_ITERATES = "blue squares: the first three iterates, red circles: the last three (thicker: later)"


@caption("Actual trajectories of the first and last three iterates",
         f"The iterates should close in on the path at theta* ({_ITERATES}).", "Figs. 3.2(a), 3.5(a)-3.8(a)")
def actual(r):
    """Actual trajectories of the first and last three iterates (Figs. 3.2a, 3.5a-3.8a)."""
    return _paths(r, "x", "actual trajectory")


@caption("Reference trajectories x_r(theta) of the first and last three iterates",
         f"The references should converge to the one at theta* ({_ITERATES}).", "Figs. 3.2(b), 3.5(b)-3.8(b)")
def reference(r):
    """Reference trajectories x_r(theta) (Figs. 3.2b, 3.5b-3.8b)."""
    return _paths(r, "x_r", "reference trajectory")


@caption("Interaction force of the first and last three iterates",
         f"The force should settle as the iterates converge ({_ITERATES}).", "Figs. 3.3, 3.11")
def force(r):
    """Interaction force |f| of the first and last three iterates (Fig. 3.3)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for _, tr, style in _styled(r):
        f = np.linalg.norm(tr.signals["f"], axis=1)
        if np.all(np.isfinite(f)):
            ax.plot(tr.t, f, **style)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|f| [N]")
    ax.legend(fontsize=7)
    return fig


@caption("Cost V and parameters theta per run",
         "Algorithm 1's V should fall toward V(theta*) (dashed) and theta toward theta* (dotted).", "Figs. 3.4, 3.12")
def cost(r):
    """V per trial for each learner against V(theta*), and theta per trial (Fig. 3.4)."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.4), sharex=True)
    for lr in [r.primary, *r.others]:
        V = np.array(lr.result.V, float)
        a1.semilogy(np.arange(1, V.size + 1), np.where(np.isfinite(V), V, np.nan), ".-", label=f"{lr.name} (every run)")
    a1.axhline(r.optimum.V, color="k", ls="--", label="V(theta*)")
    a1.set_ylabel("V (3.9) [Q m^2 s + R N^2 s]")
    a1.legend(fontsize=7)
    th = np.array(r.primary.result.thetas)
    for k in range(th.shape[1]):
        a2.plot(np.arange(1, th.shape[0] + 1), th[:, k], ".-", label=f"theta_{k} ({r.primary.name})")
        a2.axhline(r.optimum.theta[k], color="0.5", ls=":", label="theta* (NLP)" if k == 0 else None)
    a2.set_xlabel("run")
    a2.set_ylabel("theta [-]" if r.trial.setup.parametrisation == "minimum-jerk" else "theta [m]")
    a2.legend(fontsize=7)
    return fig


@caption("Theorem 1's W'/W over a joint-rate slice of its region",
         "Green: W decays (W' = -z'Kz <= 0); red would mark a point where Theorem 1's inequality fails.")
def theorem1_region(r, n: int = 81):
    """W'/W of Theorem 1 ((3.36), (3.42)) over the joint-rate slice q'_1-q'_2 of its region, at the start q0,
    x_l = 0, x_r = 0 and the trials' initial weight error Psi_hat(0) - Psi: negative everywhere where W decays
    (W' = -z'Kz), red where W' > 0; the first trial's (q'_1, q'_2) drawn on it (its q moves off the slice)."""
    from ricl.verify.figures.plotting import slice_values

    st, reg = r.trial.setup, r.cfg["region"]
    W_dot, z, W, _, _ = r.trial.theorem1_terms()
    base = np.zeros(13)
    base[0:2], base[6:11] = st.q0, r.trial.s0[6:11] - st.arm.psi
    q = np.linspace(-reg["qd"], reg["qd"], n)
    X, Y, H = slice_values(W_dot / (W + 1e-12), z, base, 2, 3, q, q)
    fig, ax = plt.subplots(figsize=(6.0, 4.8))
    cs = ax.contourf(X, Y, H, levels=20, cmap="Greens_r")
    fig.colorbar(cs, ax=ax, label="W' / W [1/s]")
    if np.any(H > 0):
        ax.contourf(X, Y, H, levels=[0, np.inf], colors=["#f4c7c3"])
    tr = r.traces[min(r.traces)]
    ax.plot(tr.x[:, 2], tr.x[:, 3], color="k", lw=1.0, label="first trial (q'_1, q'_2)")
    ax.set_xlabel("q'_1 [rad/s]")
    ax.set_ylabel("q'_2 [rad/s]")
    ax.legend(fontsize=7)
    return fig


FIGURES = {"actual": actual, "reference": reference, "force": force, "cost": cost,
           "theorem1_region": theorem1_region}


@caption("Equilibrium paths at theta* for every field and weight",
         "Stronger fields and larger R push the paths out of the field; larger Q pulls them onto the task.",
         "Figs. 3.2, 3.5-3.8")
def trend_paths(r):
    """Equilibrium reference (dashed) and actual (solid) paths at theta* for every variant."""
    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    f = r.cfg["field"]
    ax.add_patch(plt.Circle(f["center"], f["radius"], fill=False, ls="--", color="tab:green",
                            label="force field boundary (3.49)"))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(r.variants)))
    for v, c in zip(r.variants, colors, strict=True):
        ax.plot(*v.trace.signals["x"].T, color=c, label=v.label)
        ax.plot(*v.trace.signals["x_r"].T, color=c, ls="--")
    xt = r.variants[0].trace.signals["x_t"]
    ax.plot(*xt.T, "k:", label="task x_t")
    ax.plot([], [], color="0.4", label="solid: actual x")
    ax.plot([], [], color="0.4", ls="--", label="dashed: reference x_r")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7)
    return fig


TREND_FIGURES = {"paths": trend_paths}
