"""``ricl simulate NAME --out FILE`` explains its columns (FILE.columns.json, ``--columns``), thins its rows
(``--every N``) and writes numbers at 9 significant digits."""

import json

import numpy as np
import pytest

from ricl.verify import columns, scenarios
from ricl.verify.cli import main

#: settings that keep every scenario's run short (the family's, else a 0.2 s horizon)
BRIEF = {"ch2": ["horizon=1.5", "adp.explore_time=1.0"], "ch2-mds-2d": [],
         "ch2-mds-noise": [], "ch2-mds-noise-window": [], "ch5-sim": ["horizon=0.2", "neural.nodes=20"],
         "ch3": ["compare=[]", "trials=2", "ground_truth.grid=2", "task.duration=0.5"],
         "ch3-trends": ["ground_truth.grid=2", "stiffness_values=[0.0, 10.0]", "Q_values=[1.0]", "R_values=[1.0]",
                        "task.duration=0.5"],
         "ch3-7dof": ["trials=0", "horizon=0.05"], "cbf-arm-7dof": ["horizon=0.05"],
         "mj-ch3-experiment": ["trials=2", "compare=[]", "task.duration=0.5"], "cbf-arm": ["task.duration=0.5"]}


def _brief(name: str) -> list[str]:
    return BRIEF.get(name, BRIEF.get(name.split("-")[0], ["horizon=0.2"]))


@pytest.mark.parametrize("name", list(scenarios.SCENARIOS))
def test_no_two_columns_of_a_trace_share_a_name(name):
    """A signal whose flattened columns carry a state's name would overwrite it in the file (eta0..eta2 of the
    controller's signal against the states eta1..eta3 did): ``Trace.columns`` refuses, and every column of
    every scenario's trace is described."""
    sc = scenarios.get(name)
    trace = sc.trace(sc.run(sc.resolve(_brief(name))))
    names = list(trace.columns())
    assert len(names) == len(set(names))
    assert not [c["name"] for c in columns.columns(names, sc.module) if c["unit"] == "?"]


def test_a_signal_that_would_overwrite_a_state_is_refused():
    from ricl.ocp.simulate import Trace

    tr = Trace(np.arange(3.0), np.zeros((3, 2)), np.zeros((2, 1)), ["eta1", "eta2"])
    tr.signals["eta"] = np.ones((3, 3))
    with pytest.raises(ValueError, match="'eta1'"):
        tr.columns()


def test_an_unknown_column_says_so():
    assert columns.columns(["no_such_signal"], "ch4") == [
        {"name": "no_such_signal", "description": "(no description)", "unit": "?"}]
    assert columns.describe("p_r2", "ch4")[1] == "rad" and columns.describe("x", "ch2")[1] == "m"


def test_every_thins_rows_keeps_the_last_and_writes_the_columns_file(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "ch4-tracking", "--set", "horizon=0.2", "--out", str(out), "--every", "30",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    rows = out.read_text().splitlines()
    header, data = rows[0].split(","), np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape[0] == 8 and data[-1, 0] == pytest.approx(0.2) and data[1, 0] == pytest.approx(0.03)
    assert max(len(v) for line in rows[1:] for v in line.split(",")) <= len("-1.23456789e-05")
    described = json.loads((tmp_path / "run.csv.columns.json").read_text())
    assert [c["name"] for c in described] == header and summary["columns_file"].endswith(".columns.json")
    # neither file is replaced without --force
    assert main(["simulate", "ch4-tracking", "--set", "horizon=0.2", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err


def test_columns_prints_each_column_with_its_unit(capsys):
    assert main(["simulate", "ch5-kobuki", "--set", "horizon=0.1", "--columns", "--json"]) == 0
    cols = {c["name"]: c for c in json.loads(capsys.readouterr().out)["columns"]}
    assert cols["t"]["unit"] == "s" and cols["g0"]["unit"] == "m^2" and "(5.9)" in cols["g0"]["description"]


@pytest.mark.parametrize("every", ["0", "-2"])
def test_a_bad_every_is_refused(every, capsys):
    assert main(["simulate", "ch5-kobuki", "--every", every]) == 2
    assert "--every" in capsys.readouterr().err


def test_the_auxiliary_state_and_its_signal_keep_their_own_columns(tmp_path, capsys):
    out = tmp_path / "k.csv"
    assert main(["simulate", "ch5-kobuki", "--set", "eta0=[0.3,0.2,0.1]", "--set", "horizon=0.1", "--out", str(out),
                 "--json"]) == 0
    capsys.readouterr()
    header = out.read_text().splitlines()[0].split(",")
    first = dict(zip(header, np.loadtxt(out, delimiter=",", skiprows=1)[0], strict=True))
    assert [first[k] for k in ("eta_x", "eta_y", "eta_theta")] == [0.3, 0.2, 0.1]
    assert [first[k] for k in ("eta0", "eta1", "eta2")] == [0.3, 0.2, 0.1]
