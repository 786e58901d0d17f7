"""Figures from Python and from the command line: ricl.plot(result, name) returns a Figure on the caller's
backend, names are checked, and ``ricl simulate NAME --plot DIR`` writes each figure without overwriting."""

import json
from types import SimpleNamespace

import matplotlib.figure
import pytest

import ricl
from ricl.ocp.errors import InputError
from ricl.verify.cli import main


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
