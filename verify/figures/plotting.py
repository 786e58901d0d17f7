"""Shared figure helpers (matplotlib): one place for the boilerplate.  The backend is the caller's: a notebook
keeps its own (``%matplotlib inline``); the ``ricl`` command selects Agg (:func:`ricl.verify.cli.main`)."""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt


@dataclass(frozen=True)
class Caption:
    """What a figure function draws: ``title`` (a few words), ``look`` (one sentence: what to look for) and
    ``thesis`` (the thesis figures of its kind, e.g. "Figs. 2.3, 2.7, 2.10"; None: a figure of ricl's own).
    A scenario that reproduces one thesis figure names it (:attr:`ricl.verify.scenarios.Scenario.thesis_figures`)."""

    title: str
    look: str
    thesis: str | None = None


def caption(title: str, look: str, thesis: str | None = None):
    """Decorator: attach a :class:`Caption` to a figure function (``fn.caption``)."""
    def mark(fn):
        fn.caption = Caption(title, look, thesis)
        return fn
    return mark


def titled(fig, title: str):
    """``fig`` with ``title`` above its axes, laid out (:func:`layout`) so that nothing overlaps: the last step of
    every figure (:meth:`ricl.verify.scenarios.Scenario.draw`)."""
    fig.suptitle(title, fontsize=9)
    return layout(fig)


def layout(fig):
    """``fig`` laid out (matplotlib's tight layout), once: :func:`titled` calls it, after the figure is complete.
    The layout measures the figure's text and legends (their ``loc="best"`` search included) with the drawing
    itself disabled, so its long lines are reduced (:func:`reduce_lines`) for that pass and then given back every
    sample: the figure keeps all its data (a caller may zoom in), and :func:`save` reduces at the final
    geometry.  The engine is run, not attached to the figure (``Figure.tight_layout`` leaves a placeholder
    engine, for which ``savefig`` measures the whole figure again before drawing it)."""
    from matplotlib.layout_engine import TightLayoutEngine

    whole = reduce_lines(fig, fig.dpi)
    try:
        TightLayoutEngine().execute(fig)
    finally:
        for line, x, y, every in whole:
            line.set_data(x, y)
            line.set_markevery(every)
    return fig


def axes(size=(6.4, 3.6)):
    """A new figure with one axes."""
    return plt.subplots(figsize=size)


def finish(fig, ax, xlabel: str, ylabel: str | None = None, *, legend: bool | str = True, equal: bool = False,
           title: str | None = None):
    """Labels, optional equal aspect / legend / title; returns the figure (laid out by :func:`titled`)."""
    ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if equal:
        ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    if legend == "outside":   # beside the axes: a path figure's legend would hide part of the path
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    elif legend:
        ax.legend(fontsize=7)
    return fig


def limits(ax, limits_and_styles):
    """Horizontal +-k lines for limits: ``(k, linestyle)`` or ``(k, linestyle, legend label)``; the first line
    of each pair carries the label."""
    for k, ls, *label in limits_and_styles:
        ax.axhline(k, color="tab:green", ls=ls, lw=0.8, label=label[0] if label else None)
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


#: resolution of saved figures: twice the pixels of matplotlib's default screen figure
DPI = 200


def save(fig, path, dpi: int = DPI) -> None:
    """Write ``fig`` to ``path`` (its suffix: png, svg, pdf) through a temporary file renamed over it, so that
    a reader never sees half a file; the figure is closed.  A PNG is drawn at ``dpi`` with its long lines
    reduced to the samples that draw its pixels (:func:`reduce_lines`) and stored with a 256-colour palette
    (line plots use few colours; this keeps a figure at twice the resolution no heavier than one at the
    default)."""
    from pathlib import Path

    from ricl.ocp.files import staged

    path = Path(path)
    try:
        with staged(path) as tmp:
            if path.suffix.lower() == ".png":
                reduce_lines(fig, dpi)
                _palette_png(fig, tmp, dpi)
            else:
                fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)


def column_extremes(column, y):
    """Indices, ascending, of the first, last, lowest and highest sample of each run of equal ``column``
    (non-decreasing): the samples whose polyline covers, in every column, the same span of ``y`` and enters
    and leaves it at the same points as the polyline through all samples (min-max "M4" aggregation).

    Parameters
    ----------
    column : (n,) ndarray
        Each sample's column, non-decreasing (e.g. its pixel column, an integer-valued float).
    y : (n,) ndarray
        Each sample's value, finite.
    """
    import numpy as np

    column, y = np.asarray(column), np.asarray(y)
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    ends = np.r_[starts[1:], column.size] - 1
    group = np.repeat(np.arange(starts.size), ends - starts + 1)
    by_value = np.lexsort((y, group))           # each run's indices, lowest y first
    return np.unique(np.concatenate([starts, ends, by_value[starts], by_value[ends]]))


#: a line is reduced when it has more than this many samples per half-pixel column of its axes at the saved
#: resolution (at most 4 remain per half column)
PER_COLUMN = 4


def _marked(line, n: int):
    """The indices of the samples that carry ``line``'s markers: none without markers; None where they are
    not given by index (every sample, or ``markevery`` as a fraction of the axes)."""
    import numpy as np

    if line.get_marker() in (None, "None", "", " "):
        return np.zeros(0, int)
    every = line.get_markevery()
    if isinstance(every, (int, np.integer)) and not isinstance(every, bool):
        return np.arange(0, n, every)
    if isinstance(every, tuple) and all(isinstance(k, (int, np.integer)) for k in every):
        return np.arange(every[0], n, every[1])
    return None


def reduce_lines(fig, dpi: float) -> list:
    """Replace the data of each long line of ``fig`` with x non-decreasing (a time series; finite, default
    draw style) by :func:`column_extremes` over half-pixel columns at ``dpi``, with the samples that carry
    markers (``markevery`` by index) kept and still marked, so that its drawing, and the legend's
    ``loc="best"`` search (which counts every vertex), walks a few thousand vertices, not every sample.  Each
    axes' limits are fixed from the full data first.  Other lines are kept.  Returns, for each reduced line,
    (line, x, y, markevery) as they were."""
    import numpy as np

    scale = 2.0 * dpi / fig.dpi                 # half-pixel columns at ``dpi``
    whole = []
    for ax in fig.axes:
        ax.get_xlim(), ax.get_ylim()            # autoscaled now, from all samples
        for line in ax.get_lines():
            xy = line.get_xydata()
            marked = _marked(line, xy.shape[0])
            if (marked is None or line.get_drawstyle() != "default" or xy.shape[0] <= PER_COLUMN * scale
                    * ax.bbox.width or not np.isfinite(xy).all() or np.any(np.diff(xy[:, 0]) < 0)):
                continue
            column = np.floor(line.get_transform().transform(xy)[:, 0] * scale)
            keep = np.union1d(column_extremes(column, xy[:, 1]), marked)
            whole.append((line, line.get_xdata(orig=True), line.get_ydata(orig=True), line.get_markevery()))
            line.set_data(xy[keep, 0], xy[keep, 1])
            if marked.size:
                line.set_markevery(np.searchsorted(keep, marked).tolist())
    return whole


def _palette_png(fig, path, dpi: float) -> None:
    """``fig`` drawn at ``dpi`` (matplotlib's raw RGBA output) and stored at ``path`` as a PNG with an adaptive
    256-colour palette (Pillow, matplotlib's own dependency), its compression searched (``optimize``: about
    9 % smaller files for the report's figures), its resolution recorded (pHYs) as ``dpi``."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=dpi)
    old = fig.dpi
    try:
        fig.dpi = dpi
        size = fig.canvas.get_width_height(physical=True)
    finally:
        fig.dpi = old
    raw = buf.getvalue()
    if len(raw) != 4 * size[0] * size[1]:
        raise RuntimeError(f"matplotlib drew {len(raw)} bytes of RGBA for a {size[0]} x {size[1]} canvas")
    image = Image.frombuffer("RGBA", size, raw, "raw", "RGBA", 0, 1).convert("RGB")
    image.quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE).save(
        path, format="PNG", optimize=True, dpi=(dpi, dpi))   # the pHYs chunk: a viewer's print size


def zone_snapshots(ax, t, centers, draw, robot=None, label: str | None = "zone kept out of", n: int = 3,
                   walks: bool = True):
    """Zones drawn where they are: ``centers`` (N, H, 2) the humans' positions at the times ``t`` (N,),
    ``draw(center, **style)`` a patch for one zone.  A static crowd is drawn once; a walking one as each
    human's path (dotted) with its zone at ``n`` times, darker later, each stamped "t = .. s", and the robot's
    position ``robot`` (N, 2) at the same times marked, so that a zone and the robot are compared at one time.
    ``label`` None: nothing of this call enters the legend (a second human of the same crowd); ``walks``
    False: the paths are not drawn (a second zone of the same humans)."""
    import numpy as np

    centers = np.asarray(centers, float).reshape(len(t), -1, 2)
    moving = np.ptp(centers, axis=0).max() > 1e-9 if len(t) > 1 else False
    ks = np.linspace(0, len(t) - 1, n).round().astype(int) if moving else [0]
    for j, k in enumerate(ks):
        alpha = 0.35 + 0.65 * j / max(len(ks) - 1, 1)
        for h in range(centers.shape[1]):
            first = label is not None and (j, h) == (len(ks) - 1, 0)
            ax.add_patch(draw(centers[k, h], alpha=alpha, label=label if first else None))
            if moving:
                ax.annotate(f"{t[k]:.0f} s", centers[k, h], fontsize=6, ha="center", va="center")
        if moving and robot is not None:
            ax.plot(*robot[k], "o", ms=4, color="k", alpha=alpha, zorder=4,
                    label="robot at the stamped times" if label is not None and j == len(ks) - 1 else None)
            ax.annotate(f"{t[k]:.0f} s", robot[k], fontsize=6, xytext=(3, 3), textcoords="offset points")
    if moving and walks:
        for h in range(centers.shape[1]):
            ax.plot(centers[:, h, 0], centers[:, h, 1], ":", color="0.4", lw=0.8,
                    label="humans' walks (zones stamped with the time)" if label is not None and h == 0 else None)
