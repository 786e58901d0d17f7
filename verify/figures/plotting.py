"""Shared figure helpers (matplotlib, Agg backend): one place for the boilerplate."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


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
