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
    w, h = (round(v * dpi) for v in fig.get_size_inches())
    return np.frombuffer(buf.getvalue(), np.uint8).reshape(h, w, 4).astype(int)


def _column_spans(line, dpi: float, xy=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pixel columns at ``dpi`` that ``line``'s samples (or ``xy``) fall in, and the lowest and highest
    display y [px] of the samples in each."""
    fig = line.figure
    line.axes.get_xlim(), line.axes.get_ylim()          # autoscaled now
    d = line.get_transform().transform(line.get_xydata() if xy is None else xy) * (dpi / fig.dpi)
    column = np.floor(d[:, 0])
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    return column[starts], np.minimum.reduceat(d[:, 1], starts), np.maximum.reduceat(d[:, 1], starts)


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


def _ink(fig, dpi=100) -> np.ndarray:
    """The pixels of the (tab:blue) line, at least half covered: red channel below half, blue above (black text
    and spines excluded)."""
    rgba = _rgba(fig, dpi)
    return (rgba[..., 0] < 128) & (rgba[..., 2] > 150)


SIGNALS = ["wave", "wiggle", "random walk"]


def _signal(name: str):
    t, y = _series()
    return t, {"wave": np.sin(3 * t), "wiggle": y,
               "random walk": np.cumsum(np.random.default_rng(0).normal(size=t.size))}[name]


@pytest.mark.parametrize("dpi", [100, 200])
@pytest.mark.parametrize("signal", SIGNALS)
def test_a_reduced_line_spans_in_every_pixel_column_what_all_its_samples_span(signal, dpi):
    t, y = _signal(signal)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    line, = ax.plot(t, y)
    full = _column_spans(line, dpi)
    plotting.reduce_lines(fig, dpi)
    assert line.get_xdata().size <= 2 * plotting.PER_COLUMN * ax.bbox.width * dpi / fig.dpi + 2
    for a, b in zip(full, _column_spans(line, dpi), strict=True):
        assert np.array_equal(a, b)
    plt.close(fig)


@pytest.mark.parametrize("signal", SIGNALS)
def test_a_reduced_line_inks_nearly_the_pixels_of_all_its_samples(signal):
    t, y = _signal(signal)
    figs = [plt.subplots(figsize=(6.4, 3.6))[0] for _ in range(2)]
    for fig in figs:
        fig.axes[0].plot(t, y)
    plotting.reduce_lines(figs[1], 100)
    assert figs[0].axes[0].get_ylim() == figs[1].axes[0].get_ylim()
    full, reduced = _ink(figs[0]), _ink(figs[1])
    # the same span in every column; the antialiased edges differ where many overlapping segments of the full
    # line add up their partial coverage at a column's border (measured: 2.2 %, 1.4 % and 7.2 % of the line's
    # pixels; the random walk's edge columns by up to 17 px)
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


def test_a_laid_out_figure_keeps_every_sample_and_is_reduced_at_its_final_geometry_when_saved(tmp_path, monkeypatch):
    t, y = _signal("random walk")
    fig, ax = plotting.axes()
    line, = ax.plot(t, y, marker="o", markevery=500)
    plotting.titled(plotting.finish(fig, ax, "t [s]", legend=False), "a title")   # laid out, its lines reduced for it
    assert line.get_xdata().size == t.size and line.get_markevery() == 500
    full = _column_spans(line, plotting.DPI)
    saved = []
    monkeypatch.setattr(plotting, "_palette_png", lambda f, path, dpi: saved.append(
        (line.get_xdata().size, line.get_markevery(), _column_spans(line, dpi))))
    plotting.save(fig, tmp_path / "fig.png")
    size, every, spans = saved[0]
    assert size < 0.1 * t.size and every == np.searchsorted(line.get_xdata(), t[::500]).tolist()
    for a, b in zip(full, spans, strict=True):
        assert np.array_equal(a, b)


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
