"""Shared figure helpers (matplotlib): one place for the boilerplate.  The backend is the caller's: a notebook
keeps its own (``%matplotlib inline``); the ``ricl`` command selects Agg (:func:`ricl.verify.cli.main`)."""

from __future__ import annotations

import matplotlib.pyplot as plt


def axes(size=(6.4, 3.6)):
    """A new figure with one axes."""
    return plt.subplots(figsize=size)


def finish(fig, ax, xlabel: str, ylabel: str | None = None, *, legend: bool = True, equal: bool = False,
           title: str | None = None):
    """Labels, optional equal aspect / legend / title, tight layout; returns the figure."""
    ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if equal:
        ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def limits(ax, limits_and_styles):
    """Horizontal +-k lines for velocity limits."""
    for k, ls in limits_and_styles:
        ax.axhline(k, color="tab:green", ls=ls, lw=0.8)
        ax.axhline(-k, color="tab:green", ls=ls, lw=0.8)


def slice_values(h, z, base, i: int, j: int, xs, ys):
    """``h(z)`` (a CasADi expression) over the slice where z_i, z_j run over ``xs``, ``ys`` and the other
    coordinates are ``base``: (X, Y, H), H of shape (len(ys), len(xs)), non-finite values as +inf."""
    import casadi as ca
    import numpy as np

    X, Y = np.meshgrid(xs, ys)
    Z = np.repeat(np.asarray(base, float)[:, None], X.size, axis=1)
    Z[i], Z[j] = X.ravel(), Y.ravel()
    H = np.asarray(ca.Function("h", [z], [h]).map(X.size)(Z)).reshape(X.shape)
    return X, Y, np.where(np.isfinite(H), H, np.inf)


def region_slice(ax, h, z, base, i: int, j: int, xs, ys, label: str):
    """The sign of the region inequality ``h(z)`` (> 0: violated) over a slice (:func:`slice_values`): red
    where it fails, the zero level drawn, ``label`` naming the red region in the legend.  Returns H."""
    import numpy as np

    X, Y, H = slice_values(h, z, base, i, j, xs, ys)
    ax.contourf(X, Y, np.sign(H), levels=[-1.5, 0, 1.5], colors=["#d8ecd8", "#f4c7c3"])
    if np.any(H > 0) and np.any(H <= 0):
        ax.contour(X, Y, np.where(np.isfinite(H), H, 1e300), levels=[0], colors="k", linewidths=0.8)
    ax.plot([], [], "s", color="#f4c7c3", label=label)
    return H


def plot(result, name: str, scenario: str | None = None):
    """Figure ``name`` of a scenario's run ``result`` (``ricl.scenario(NAME).run(...)``) as a matplotlib Figure,
    drawn on the caller's backend (a notebook shows it inline).  ``scenario`` names the scenario when the result
    does not carry it."""
    from ricl.ocp.errors import InputError
    from ricl.verify import scenarios

    name_of = scenario or getattr(result, "scenario_name", None)
    if name_of is None:
        raise InputError("scenario", "name the scenario the result comes from, e.g. ricl.plot(result, 'paths', "
                                     "scenario='ch5-kobuki')")
    return scenarios.get(name_of).figure(result, name)


def save(fig, path, dpi: int = 110) -> None:
    """Write ``fig`` to ``path`` (its suffix: png, svg, pdf) through a temporary file renamed over it, so that
    a reader never sees half a file; the figure is closed."""
    import os
    import tempfile
    from pathlib import Path

    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
