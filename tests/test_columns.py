"""``ricl simulate NAME --out FILE`` explains its columns (FILE.columns.json, ``--columns``), thins its rows
(``--every N``) and writes numbers at 9 significant digits."""

import json

import numpy as np
import pytest

from ricl.verify import columns, scenarios
from ricl.verify.cli import main

SHORT = {"ch2-mds": ["horizon=3"], "ch2-mds-arm": ["horizon=2.5"], "ch3-ke10": ["trials=2", "compare=[]",
         "ground_truth.grid=3"], "cbf-arm": ["task.duration=0.1"], "ch4-tracking": ["horizon=0.1"],
         "ch4-keepout-a1": ["horizon=0.1"], "ch5-kobuki": ["horizon=0.1"], "cbf-crowd": ["horizon=0.1"],
         "ch5-sim": ["horizon=0.2"], "ch3-7dof": ["trials=0", "horizon=0.05"]}


@pytest.mark.parametrize("name", sorted(SHORT))
def test_every_column_is_described(name):
    sc = scenarios.get(name)
    trace = sc.trace(sc.run(sc.resolve(SHORT[name])))
    undocumented = [c["name"] for c in columns.columns(trace.columns(), sc.module) if c["unit"] == "?"]
    assert not undocumented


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
