"""Figures from Python and from the command line: ricl.plot(result, name) returns a Figure on the caller's
backend, names are checked, and ``ricl simulate NAME --plot DIR`` writes each figure without overwriting.
A saved PNG holds what matplotlib draws, its long lines reduced to the samples that draw the same pixels."""

import io
import json
from types import SimpleNamespace

import matplotlib.figure
import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

import ricl
from ricl.ocp.errors import InputError
from ricl.verify.cli import main
from ricl.verify.figures import plotting


@pytest.fixture(scope="module")
def run():
    sc = ricl.scenario("ch2-ds")
    return sc.run(sc.resolve([]))


def test_plot_returns_a_figure_of_the_tagged_run(run):
    fig = ricl.plot(run, "position")
    assert isinstance(fig, matplotlib.figure.Figure) and fig.axes
    assert run.scenario_name == "ch2-ds"


def test_a_bad_figure_name_or_an_untagged_result_is_refused(run):
    with pytest.raises(InputError, match="figure: ch2-ds draws position"):
        ricl.plot(run, "nowhere")
    with pytest.raises(InputError, match="scenario"):
        ricl.plot(SimpleNamespace(), "position")


def test_simulate_plot_writes_the_figures_and_keeps_them_without_force(tmp_path, capsys):
    folder = tmp_path / "figs"
    assert main(["simulate", "ch2-ds", "--plot", str(folder), "--json"]) == 0
    drawn = json.loads(capsys.readouterr().out)["figures"]
    assert drawn and all((folder / f).stat().st_size > 1000 for f in drawn)
    before = {f: (folder / f).stat().st_mtime_ns for f in drawn}
    assert main(["simulate", "ch2-ds", "--plot", str(folder), "--json"]) == 2
    assert "--force" in capsys.readouterr().err
    assert {f: (folder / f).stat().st_mtime_ns for f in drawn} == before          # nothing touched
    assert main(["simulate", "ch2-ds", "--plot", str(folder), "--force", "--json"]) == 0
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]            # no temporary file left


# -- what a saved PNG holds: the reduced lines and the raw-RGBA route (plotting.save) --------------
def _rgba(fig, dpi=100) -> np.ndarray:
    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=dpi)
    w, h = fig.canvas.get_width_height(physical=True)
    return np.frombuffer(buf.getvalue(), np.uint8).reshape(h, w, 4).astype(int)


def _series(n=100_001):
    t = np.linspace(0.0, 10.0, n)
    return t, np.sin(3 * t) + 0.05 * np.sin(200 * t)     # a slow wave under a wiggle of a few pixels


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.floats(-1e6, 1e6)), min_size=1, max_size=60))
def test_column_extremes_keep_each_columns_ends_and_extremes(pairs):
    steps, y = zip(*pairs, strict=True)
    column, y = np.cumsum(steps).astype(float), np.array(y)
    keep = plotting.column_extremes(column, y)
    assert np.all(np.diff(keep) > 0)
    for c in np.unique(column):
        run = np.flatnonzero(column == c)
        kept = np.intersect1d(keep, run)
        assert {run[0], run[-1]} <= set(kept) and kept.size <= 4
        assert y[kept].min() == y[run].min() and y[kept].max() == y[run].max()


def _ink(fig) -> np.ndarray:
    """The pixels of the (blue) line: red channel below half."""
    return _rgba(fig)[..., 0] < 128


@pytest.mark.parametrize("signal", ["wave", "wiggle", "random walk"])
def test_a_reduced_line_draws_the_envelope_of_all_its_samples(signal):
    t, y = _series()
    y = {"wave": np.sin(3 * t), "wiggle": y,
         "random walk": np.cumsum(np.random.default_rng(0).normal(size=t.size))}[signal]
    figs = [plt.subplots(figsize=(6.4, 3.6))[0] for _ in range(2)]
    for fig in figs:
        fig.axes[0].plot(t, y)
    plotting.reduce_lines(figs[1], 100)
    assert figs[1].axes[0].lines[0].get_xdata().size < 0.05 * t.size
    assert figs[0].axes[0].get_ylim() == figs[1].axes[0].get_ylim()
    full, reduced = _ink(figs[0]), _ink(figs[1])
    rows = np.arange(full.shape[0])[:, None]
    # each column's highest and lowest inked row: the same
    top = [np.where(ink, rows, full.shape[0]).min(axis=0) for ink in (full, reduced)]
    bottom = [np.where(ink, rows, -1).max(axis=0) for ink in (full, reduced)]
    assert np.array_equal(*top) and np.array_equal(*bottom)
    # inside the envelope, the fewer and longer segments cross a few edge pixels' half-coverage differently
    # (measured: 1.1 %, 1.4 % and 5.9 % of the line's pixels)
    assert (full != reduced).sum() < 0.1 * full.sum()
    for fig in figs:
        plt.close(fig)


def test_a_reduced_line_keeps_its_markers_where_they_were():
    fig, ax = plt.subplots()
    t, y = _series()
    ax.plot(t, y, marker="o", markevery=400)
    ax.plot(t, y, marker="s", markevery=(7, 999))
    plotting.reduce_lines(fig, 200)
    for line, marked in zip(ax.lines, (np.arange(0, t.size, 400), np.arange(7, t.size, 999)), strict=True):
        kept = line.get_xydata()
        assert kept.shape[0] < 0.1 * t.size
        assert np.array_equal(kept[line.get_markevery()], np.c_[t, y][marked])
    plt.close(fig)


def test_a_figure_for_a_caller_keeps_every_sample_and_one_to_store_is_reduced_before_its_layout():
    t, y = _series()

    def draw():
        fig, ax = plotting.axes()
        ax.plot(t, y, label="y")
        return plotting.finish(fig, ax, "t [s]")

    for_caller = draw()
    with plotting.drawn_to_store():
        to_store = draw()
    assert for_caller.axes[0].lines[0].get_xdata().size == t.size
    assert to_store.axes[0].lines[0].get_xdata().size < 0.05 * t.size
    assert for_caller.axes[0].get_ylim() == to_store.axes[0].get_ylim()
    for fig in (for_caller, to_store):
        plt.close(fig)


def test_lines_with_markers_or_paths_that_turn_back_are_kept_whole():
    fig, ax = plt.subplots()
    t, y = _series()
    ax.plot(t, y, ".")                                   # markers: every sample is drawn
    ax.plot(np.cos(t), np.sin(t))                        # a path, x not monotonic
    ax.plot(t, np.where(t > 5, np.nan, y))               # a gap
    plotting.reduce_lines(fig, 200)
    assert [ln.get_xdata().size for ln in ax.lines] == [t.size] * 3
    plt.close(fig)


def test_the_png_holds_the_pixels_matplotlib_draws(tmp_path):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))          # 920 rows at 200 dpi: not a whole number of inches
    ax.plot([0, 1, 2], [1, 0, 2], label="a")
    ax.legend()
    fig.savefig(tmp_path / "ref.png", dpi=200)
    with Image.open(tmp_path / "ref.png") as im:
        ref = np.asarray(im.convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                                     dither=Image.Dither.NONE).convert("RGB"))
    plotting.save(fig, tmp_path / "fig.png")
    with Image.open(tmp_path / "fig.png") as im:
        assert im.mode == "P" and np.array_equal(np.asarray(im.convert("RGB")), ref)
