"""The ``ricl`` command: JSON fields, exit codes, one-line errors, lazy imports."""

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ricl.verify import ledger, scenarios
from ricl.verify.cli import main

MDS = """
[environment]
kind = "mass-damping-stiffness"
M = 1.0
C = 1.0
G = 1.0
[reference]
U = -0.5
V = 1.0
z0 = 0.2
[weights]
Q1 = 1.0
Q2 = 1.0
R = 1.0
"""


def ricl(*args, umask: int = -1):
    return subprocess.run([sys.executable, "-m", "ricl", *args], capture_output=True, text=True, umask=umask)


@pytest.fixture
def mds_file(tmp_path):
    p = tmp_path / "mds.toml"
    p.write_text(MDS)
    return p


def test_lqr_json_fields(mds_file, capsys):
    assert main(["lqr", str(mds_file), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"K", "P", "residual", "eigenvalues", "impedance"} <= set(out)
    assert set(out["impedance"]) >= {"damping", "stiffness", "feedforward"}
    assert out["impedance"]["stiffness"][0][0] == pytest.approx(np.sqrt(2) - 1, rel=1e-9)
    assert out["residual"] < 1e-12


def test_adp_json_fields_and_accuracy(mds_file, capsys):
    assert main(["adp", str(mds_file), "--json", "--set", "weights.Q1=3.0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"K", "K_lqr", "error", "converged", "warnings", "iterations"} <= set(out)
    assert out["error"] <= 1e-6 and out["converged"] and out["warnings"] == []
    assert set(out["iterations"][0]) >= {"k", "K", "P", "error"}


def test_lqr_json_file_input(tmp_path, capsys):
    p = tmp_path / "ds.json"
    p.write_text(json.dumps({"environment": {"kind": "damping-stiffness", "C": 2.0, "G": 0.5},
                             "weights": {"Q2": 1.0, "R": 1.0}}))
    assert main(["lqr", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["impedance"]["damping"] is None


def test_lqr_refuses_an_invalid_table_it_does_not_read(tmp_path, capsys):
    """A problem file is one problem: ricl lqr does not run the learner, but a broken [adp] table is refused by
    name, not ignored (exit 0 before)."""
    p = tmp_path / "p.toml"
    p.write_text('[adp]\nexplore_time = "abc"\n')
    assert main(["lqr", str(p)]) == 2
    assert capsys.readouterr().err.startswith("ricl: error: adp.explore_time")


@pytest.mark.parametrize("sets,field", [
    (["adp.K0=[[1.0, 1.0, -1.0]]", "environment.C=0.5", "environment.G=0.5"], "adp.K0"),
    (["adp.exploration_scale=0.0", "adp.noise_std=1e-3", "adp.explore_time=10.0", "adp.interval=0.5"], "adp"),
    (["weights.R=0.0"], "weights.R"),
    (["weights.Q2=-1.0"], "weights.Q2"),
    (["environment.C=[[1.0, 0.0]]"], "environment.C"),
    (["environment.C=[[1.0, 0.0], [0.0, 1.0]]", "environment.G=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"],
     "environment."),
    (["environment.M=nan"], "environment.M"),
    (["weights.Q3=1.0"], "weights.Q3"),
    (["reference.U=0.0"], "reference.U"),
    (["adp.interval=0.0333"], "adp.explore_time"),
    (["adp.dt=0.003"], "adp.interval"),
])
def test_bad_input_exits_2_with_one_line(mds_file, sets, field):
    args = ["adp", str(mds_file)]
    for s in sets:
        args += ["--set", s]
    r = ricl(*args)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0]


@pytest.mark.parametrize("name,setting,field", [
    ("ch3-ke110", "impedance.K=-1", "impedance.K"),
    ("ch3-ke110", "learner_radius=0", "learner_radius"),
    ("ch3-ke110", "task.end=[0.0, 0.0]", "learner_radius"),   # its default, 40 % of the task's span, would be 0
    # C_D^2 < 4 M_D G_D: no Lambda, Gamma; the three keys named
    ("ch3-ke110", "impedance.M_D=[[0.1, 0], [0, 0.2]]", "impedance.M_D, impedance.C_D, impedance.G_D"),
    ("ch3-ke110", "ground_truth.lower=[0.1]", "ground_truth.lower"),
    ("ch3-ke110", "ground_truth.lower=[0.7, 0.0]", "ground_truth.upper"),
    ("ch3-ke110", "parametrisation=minimum-jerk", "theta0"),   # a scalar theta: theta0 [0.2, 0.3] is named
    ("ch3-trends", "field.stiffness=5.0", "field.stiffness"),   # the sweep sets K_E itself
    ("ch3-experiment", "field.stiffness=5.0", "field"),         # a wall scenario: the field keys would be ignored
    ("ch3-ke110", "wall.stiffness=5.0", "wall"),
    ("ch3-trends", "R_values=[1.0, 0.0]", "R_values.1"),
    ("ch3-trends", "parametrisation=minimum-jerk", "parametrisation"),   # 3.4's setting: quadratic, in the field
    ("ch3-trends", "environment=wall", "environment"),
    ("ch4-tracking", "gains.K=-1", "gains.K"),
    ("ch4-tracking", "horizon=0.0001", "horizon"),   # shorter than one step dt
    ("ch5-sim", "horizon=0.05", "horizon"),          # shorter than one recording interval
    ("ch5-kobuki", "gains.L2=-1", "gains.L2"),
    ("ch5-sim", "neural.nodes=0", "neural.nodes"),
    ("cbf-keepout", "filter.gamma=-1", "filter.gamma"),
    ("cbf-arm", "filter.tau_max=0", "filter.tau_max"),
    ("ch2-mds", "horizon=[1, 2]", "horizon"),              # a list where a number belongs: no TypeError
    ("ch5-sim", "neural.low=nan", "neural.low"),           # not the RBF centres it would make
    ("cbf-arm", "workspace.0.offset=abc", "workspace.0.offset"),   # a key inside a list of tables
    ("ch4-follow", "kanayama.k_x=nan", "kanayama.k_x"),    # nan would run to the end unnoticed
    ("ch2-mds", "environment.C=-1", "adp.K0"),             # the default K0: said so, see below
    ("ch2-mds-2d", "environment.C=[1]", "environment.C"),  # 1x1 in a 2-D problem: C named, not G
    ("ch4-keepout-alpha", "alpha_values=[1, -1]", "alpha_values.1"),   # before any of the runs
    ("ch3-experiment", "wall.position=[1]", "wall.position"),
    ("ch3-ke110", "task.end=[0, 5]", "task.end, q0"),            # beyond the arm's reach: refused before a trial runs
    ("mj-ch3-experiment", "task.start=[-1117, 0]", "task.start, q0"),   # (it flung the arm past |qd| <= 100 rad/s)
    ("cbf-arm", "workspace.0.normal=[0, 0]", "workspace.0.normal"),
    ("ch4-tracking", "horizon=1e9", "horizon"),            # 1e12 steps: refused, not a MemoryError traceback
    ("ch2-mds", "horizon=1e9", "horizon"),
    ("ch3-ke110", "dt=1e-9", "task.duration"),             # 4e9 steps per trial
    ("ch3-ke110", "trials=300", "trials"),                 # the Bayesian comparison refits 300 runs: refused
    ("ch3-ke110", "ground_truth.grid=1000", "ground_truth.grid"),   # 1e6 runs before BFGS
    ("ch3-trends", "stiffness_values=[[1, 2], [3, 4]]", "stiffness_values"),   # a list, not a matrix
])
def test_scenario_bad_input_names_the_full_key(name, setting, field, capsys):
    """A nested key is named by its path (gains.L1, not L1), before anything runs."""
    assert main(["simulate", name, "--set", setting, "--json"]) == 2
    err = capsys.readouterr()
    assert err.out == "" and err.err.startswith(f"ricl: error: {field}: "), err.err


def test_unstabilising_default_K0_is_named_as_the_default(capsys):
    assert main(["simulate", "ch2-mds", "--set", "environment.C=-1", "--json"]) == 2
    assert "the default K0" in capsys.readouterr().err


def test_running_out_of_memory_is_one_line(monkeypatch, capsys):
    from ricl.verify import scenarios as sc

    def exhausted(self, cfg):
        raise MemoryError("Unable to allocate 7.28 TiB")

    monkeypatch.setattr(sc.Scenario, "run", exhausted)
    assert main(["simulate", "ch2-ds", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ricl: error: not enough memory (Unable to allocate 7.28 TiB)") and err.count("\n") == 1


def test_closed_stdout_is_not_a_traceback():
    p = subprocess.Popen([sys.executable, "-m", "ricl", "scenarios", "ch5-sim", "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    p.stdout.close()   # the reader goes away before the command writes (as `ricl ... | head -c 0`)
    with p.stderr:
        err = p.stderr.read()
    assert p.wait() == 1 and err == "", err


def test_unknown_table_in_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(MDS + "\n[extra]\nx = 1\n")
    r = ricl("lqr", str(p))
    assert r.returncode == 2 and "extra" in r.stderr and "Traceback" not in r.stderr


def test_missing_file_and_unknown_scenario():
    assert ricl("lqr", "/nonexistent.toml").returncode == 2
    r = ricl("verify", "nope")
    assert r.returncode == 2 and "ch2-mds" in r.stderr


@pytest.mark.parametrize("argv", [
    ["simulate", "ch2-ds", "--out", "{tmp}/missing/trace.npz"],   # no such folder: refused before the run
    ["simulate", "ch2-ds", "--out", "{tmp}/a-folder.npz"],        # a folder, not a file
    ["report", "--only", "ch2-ds", "--out", "{tmp}/a-file"],      # a file, not a folder
    ["report", "--only", "ch2-ds", "--sweep", "-1", "--out", "{tmp}/r"],
    ["sweep", "ch2-ds", "--out", "{tmp}/missing/samples.jsonl"],
    ["report", "--only", " , ", "--out", "{tmp}/r"],             # no names at all (was: an empty report)
])
def test_unusable_outputs_are_refused_before_anything_runs(argv, tmp_path, capsys):
    (tmp_path / "a-folder.npz").mkdir()
    (tmp_path / "a-file").write_text("keep me")
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ricl: error: --") and err.count("\n") == 1, err
    assert (tmp_path / "a-file").read_text() == "keep me" and not (tmp_path / "r").exists()


def test_lqr_does_not_import_control_or_matplotlib(mds_file):
    code = (f"import sys; from ricl.verify.cli import main; main(['lqr', {str(mds_file)!r}, '--json']); "
            "bad = [m for m in ('control', 'matplotlib') if m in sys.modules]; "
            "sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_scenarios_list_and_parameters(capsys):
    assert main(["scenarios", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    names = {r["name"] for r in rows}
    assert {"ch2-mds", "ch2-mds-q10", "ch2-ds"} <= names
    assert main(["scenarios", "ch2-mds", "--json"]) == 0
    params = json.loads(capsys.readouterr().out)
    assert params["environment"]["M"] == 0.01 and params["adp"]["interval"] == 0.1


@pytest.mark.parametrize("name", list(scenarios.SCENARIOS))
def test_every_scenario_lists_its_parameters(name, capsys):
    """Each preset passes the same input checks as a user's --set (its values conform to the schema)."""
    assert main(["scenarios", name, "--json"]) == 0
    assert isinstance(json.loads(capsys.readouterr().out), dict)


def test_verify_json(capsys):
    assert main(["verify", "ch2-ds-plausible", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ids = {c["id"] for c in out["claims"]}
    assert {"ch2.convergence", "ch2.monotone", "ch2.optimal-cost"} <= ids
    for c in out["claims"]:
        assert set(c) >= {"id", "equations", "verdict", "margin", "detail"}
        assert c["verdict"] in ("holds", "violated", "precondition-failed")


def test_verify_reports_violation_with_exit_1(capsys):
    # a horizon too short for the cost claim's 1 % tail is a precondition failure, not a pass;
    # a max_iter of 2 cannot reach 1e-6: convergence is violated and the exit code says so
    code = main(["verify", "ch2-mds-plausible", "--json", "--set", "adp.max_iter=2"])
    out = json.loads(capsys.readouterr().out)
    conv = next(c for c in out["claims"] if c["id"] == "ch2.convergence")
    assert conv["verdict"] == "violated" and conv["margin"] < 0
    assert code == 1


def test_simulate_writes_trace(tmp_path, capsys):
    out_file = tmp_path / "run.csv"
    assert main(["simulate", "ch2-ds-plausible", "--json", "--out", str(out_file)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["error"] < 1e-6 and "wall_time_s" in summary
    header = out_file.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "x0", "z0"] and "f" in header


def test_report_writes_markdown_png_json(tmp_path):
    r = ricl("report", "--only", "ch2-ds-plausible, ch2-ds-plausible", "--out", str(tmp_path / "rep"), umask=0o022)
    assert r.returncode == 0, r.stderr
    assert "[1/1] ch2-ds-plausible" in r.stderr and "[1/2]" not in r.stderr   # a name given twice runs once
    rep = tmp_path / "rep"
    index = (rep / "index.md").read_text()
    assert "ch2.convergence" in index and "Reproducibility" in index
    pngs = sorted(p.name for p in (rep / "ch2-ds-plausible").glob("*.png"))
    assert pngs == ["force.png", "gain_error.png", "position.png"]
    data = json.loads((rep / "report.json").read_text())
    assert data["totals"]["violated"] == 0 and len(data["scenarios"]) == 1
    # the ledger: each statement once, with a verdict and what it rests on; the headline counts statements
    ids = [s["id"] for s in data["statements"]]
    assert len(ids) == len(set(ids)) and "ch2.convergence" in ids
    assert all(s["verdict"] in ledger.VERDICTS and s["evidence"] in ledger.EVIDENCE for s in data["statements"])
    assert data["statement_counts"]["total"] == len(ids)
    assert f"each counted once: {len(ids)};" in index and "| `ch2.convergence` |" in index
    # the gain check of the scenario's gains, and one self-contained page with every figure inside
    assert data["scenarios"][0]["gain_checks"][0]["controller"] == "impedance-adaptation"
    assert "Gain check" in (rep / "ch2-ds-plausible" / "README.md").read_text()
    page = (rep / "index.html").read_text()
    assert page.count("src='data:image/png;base64,") == len(pngs) and "src='http" not in page
    assert [r["id"] for r in data["thesis_claims"]][:1] == ["ch2.riccati"]
    # what a reader gets is readable by others: the folder under umask 022 (the subprocess's), PNGs with their dpi
    assert rep.stat().st_mode & 0o777 == 0o755
    from PIL import Image

    with Image.open(rep / "ch2-ds-plausible" / "force.png") as png:
        assert png.info["dpi"] == pytest.approx((200, 200), abs=0.01)
    # the page shows the front page's per-kind totals, and the claims table a kind column
    from ricl.verify.report.front import headline
    from ricl.verify.report.html import _inline

    for line in headline(data):
        if line:
            assert line in index and _inline(line) in page
    assert "<th>kind</th>" in page and "| claim | kind |" in index


def test_simulate_ch3_summary_fields(capsys):
    args = ["simulate", "ch3-ke10", "--json", "--set", "trials=4", "--set", 'compare=["quadratic-model"]',
            "--set", "ground_truth.grid=3"]
    assert main(args) == 0
    s = json.loads(capsys.readouterr().out)
    assert {"theta", "V", "theta_star", "V_star", "gap", "learners", "runs"} <= set(s)
    # at most 4 iterates (Algorithm 1 stops early, with a note, when every sign trial fails)
    assert 2 <= len(s["V"]) <= 4 and s["runs"] <= 2 + 4 * 2
    assert len(s["V"]) == 4 or s["notes"]
    assert s["gap"] == pytest.approx((s["V"][-1] - s["V_star"]) / s["V_star"])
    assert s["learners"]["quadratic-model"]["runs"] == 15
    gaps = {k: v["gap"] for k, v in s["learners"].items()}
    assert set(gaps) == {"algorithm1", "quadratic-model"} and gaps[s["best_learner"]] == min(gaps.values())


def test_ch3_with_v_star_zero_reports_absolute_gaps(capsys):
    """Q = 0 and a field the path never meets: V = 0 for every theta, so no gap relative to V*."""
    args = ["verify", "ch3-ke10", "--json", "--set", "weights.Q=0", "--set", "field.center=[5.0, 5.0]",
            "--set", "trials=3", "--set", 'compare=["quadratic-model"]', "--set", "ground_truth.grid=3"]
    assert main(args) == 0
    claims = {c["id"]: c for c in json.loads(capsys.readouterr().out)["claims"]}
    for cid in ("ch3.gap", "ricl.gap-quadratic-model"):
        assert claims[cid]["verdict"] == "precondition-failed" and "V* = 0" in claims[cid]["detail"]
    assert main(["simulate", *args[1:]]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["V_star"] == 0 and s["gap"] == 0 and s["learners"]["quadratic-model"]["gap"] == 0


@pytest.mark.parametrize("sets, cause", [
    (["field.radius=0.5", "dt=1e-3"], "RK4 steps at dt = 0.001 s and after"),
    (["field.radius=0.5", "dt=2e-4"], "out of its workspace"),
    (["field.center=[0.1, 0.1]"], "completes, so set dt=0.0005")])
def test_ch3_field_that_pushes_the_arm_out_says_why(sets, cause, capsys):
    # a 0.5 m field around the start point pushes with 25 N from t = 0: every run fails, at 1 ms
    # within a few steps (RK4 unstable; at 0.5 ms too), at 0.2 ms at t ~ 0.11 s (the arm leaves its
    # workspace).  A field centred at [0.1, 0.1] (14 N at t = 0) fails at 1 ms only: at 0.5 ms the run is
    # finite and matches 0.25 ms, so the message names the step that works
    args = ["simulate", "ch3-ke110", "--set", "trials=4", "--set", "compare=[]", "--set", "ground_truth.grid=3",
            *[a for s in sets for a in ("--set", s)]]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "every closed-loop run failed" in err and "diverges" in err and cause in err


def test_ch3_scenario_names_learners(capsys):
    assert main(["scenarios", "ch3-ke110", "--json"]) == 0
    params = json.loads(capsys.readouterr().out)
    assert params["learner"] == "algorithm1"
    assert set(params["compare"]) == {"quadratic-model", "cobyqa", "bayesian", "identified-model"}
    assert params["field"] == {"center": [-0.1, 0.25], "radius": 0.27, "stiffness": 110.0}


def test_verify_ch3_trends_reduced(capsys):
    args = ["verify", "ch3-trends", "--json", "--set", "stiffness_values=[0.0, 10.0, 110.0]",
            "--set", "Q_values=[1.0]", "--set", "R_values=[1.0]", "--set", "ground_truth.grid=4"]
    code = main(args)
    out = json.loads(capsys.readouterr().out)
    ids = {c["id"]: c for c in out["claims"]}
    assert {"ch3.trend-stiffness", "ch3.trend-Q", "ch3.trend-R", "ch3.no-field", "ch3.no-field-timed"} <= set(ids)
    # with no field the paths coincide with the task, but the optimal reference leads it in time to overcome the
    # impedance lag (docs/deviations.md): the time-by-time reading is a finding, which fails no exit status
    assert ids["ch3.no-field"]["verdict"] == "holds" and ids["ch3.no-field-timed"]["verdict"] == "violated"
    assert ids["ch3.no-field-timed"]["kind"] == "finding" and code == 0


def test_report_is_the_same_with_one_and_two_workers(tmp_path):
    from ricl.verify import report

    names = ["ch2-ds-plausible", "ch5-kobuki-unconstrained", "ch2-mds-plausible"]
    one, two = (report.write(names, tmp_path / f"w{w}", workers=w) for w in (1, 2))
    assert [e["name"] for e in two["scenarios"]] == names            # listed order, not finishing order
    assert one["thesis_claims"] == two["thesis_claims"]
    claims = [[(c["id"], c["verdict"], c["margin"]) for c in e["claims"]] for e in one["scenarios"]]
    assert claims == [[(c["id"], c["verdict"], c["margin"]) for c in e["claims"]] for e in two["scenarios"]]
    assert one["totals"] == two["totals"]


@pytest.mark.parametrize("name, sets, claim, verdict", [
    ("ch2-mds", ["reference.V=0"], "ch2.optimal-cost", "holds"),   # J* = 0: an absolute difference, no division
    ("ch5-kobuki", ["gains.L3=1e9", "horizon=2"], "ch5.theorem4-bound", "precondition-failed"),   # rho <= 0
])
def test_degenerate_inputs_get_a_verdict_not_an_exception(name, sets, claim, verdict, capsys):
    argv = ["verify", name, "--json"] + [a for s in sets for a in ("--set", s)]
    assert main(argv) in (0, 1)
    out = json.loads(capsys.readouterr().out)
    assert next(c for c in out["claims"] if c["id"] == claim)["verdict"] == verdict


def test_scenarios_describe_gives_unit_and_description(capsys):
    assert main(["scenarios", "ch4-tracking", "--json", "--describe"]) == 0
    fields = json.loads(capsys.readouterr().out)
    assert fields["v_max"] == {"default": 0.35, "unit": "m/s", "description": fields["v_max"]["description"]}
    assert "(4.24)" in fields["v_max"]["description"]
    assert main(["scenarios", "ch4-tracking"]) == 0
    assert "[m/s]" in capsys.readouterr().out


@pytest.mark.parametrize("name, assignment, field", [
    ("ch4-tracking", "controller=foo", "controller"),
    ("ch4-tracking", "saturation=steep", "saturation"),
    ("ch4-follow", "desired.kind=bar", "desired.kind"),
    ("ch4-keepout-a1", "social.delta=0", "social.delta"),
    ("ch5-kobuki", "reference.speed=0", "reference.speed"),
    ("ch5-sim", "beta=1.5", "beta"),
    ("ch5-sim", "k_a=[0.1, -0.2]", "k_a"),
    ("cbf-keepout", "filter.enabled=1", "filter.enabled"),
    ("cbf-keepout", "nominal=pid", "nominal"),
    ("cbf-crowd", "humans.3.radius=-1", "humans.3.radius"),
])
def test_a_bad_parameter_is_refused_at_the_boundary(name, assignment, field, capsys, monkeypatch):
    """Every field's check runs when the parameters are resolved, before any model is built or run."""
    from ricl.verify import scenarios as sc

    def no_run(cfg):
        raise AssertionError("the run started with a bad parameter")

    monkeypatch.setattr(sc.get(name)._mod(), "run", no_run)
    assert main(["simulate", name, "--set", assignment]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ricl: error: {field}:") and err.count("\n") == 1, err


@pytest.mark.parametrize("controller, extra, code", [
    ("adaptive-impedance", "", 0),
    ("robust-dynamic", "", 1),
])
def test_check_region_sets_the_exit_status(tmp_path, controller, extra, code):
    """`ricl check --region`: the region condition is required, so a failing one exits 1; --json carries
    the worst state by name, and stdout holds nothing but the JSON (IPOPT prints nothing)."""
    f = tmp_path / "gains.toml"
    f.write_text(f'controller = "{controller}"\n[region]\nsamples = 256\nsearches = 1\n{extra}')
    r = ricl("check", str(f), "--region", "--json")
    assert r.returncode == code, r.stderr
    out = json.loads(r.stdout)
    assert out["region"]["state"] and any(c["id"].startswith("region-") for c in out["conditions"])


@pytest.mark.parametrize("path", sorted(str(p) for p in Path("examples/gains").glob("*.toml")))
def test_every_gain_file_with_region_gives_a_verdict_or_one_line(path, capsys):
    """`ricl check FILE --region` on every shipped gain file: exit 0 or 1 with a region row, or 2 with one line
    (a controller without a region check); never a traceback.  A gain file's humans give only some keys."""
    code = main(["check", path, "--region", "--set", "region.samples=256", "--set", "region.searches=1"])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and code in (0, 1, 2), err
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("ricl: error: "), err
    else:
        assert "region-" in out


def test_verify_text_aligns_its_columns(capsys):
    """ch5-kobuki's ids run to 23 characters: the equations and details still start in one column each."""
    sets = ["--set", "horizon=2"]
    main(["verify", "ch5-kobuki", *sets, "--json"])
    claims = json.loads(capsys.readouterr().out)["claims"]
    main(["verify", "ch5-kobuki", *sets])
    lines = capsys.readouterr().out.rstrip().splitlines()
    rows = [r for r in lines if not r.startswith(" ")]            # a long detail wraps onto indented lines
    assert len(rows) == len(claims) > 3
    assert len({r.index(f"  {c['equations']}  ") for r, c in zip(rows, claims, strict=True)}) == 1, rows
    starts = {r.index(f"  {c['detail'][:12]}") + 2 for r, c in zip(rows, claims, strict=True)}
    assert len(starts) == 1, rows
    start = starts.pop()
    assert all(len(w) - len(w.lstrip()) == start for w in lines if w.startswith(" "))   # continuations too


def test_check_text_wraps_details_under_their_column(capsys):
    """A long detail (the factorisation's) wraps under the detail column, never into the margin column."""
    main(["check", "examples/gains/broken-impedance.toml"])
    out = capsys.readouterr().out.rstrip().splitlines()
    assert out[-1].startswith("  not checked: Theorem 1's inequality")   # a trailer, not a wrapped detail
    lines = out[1:-1]
    starts = {r.index("margin ") for r in lines if r.lstrip().startswith(("pass", "FAIL"))}
    assert len(starts) == 1
    detail_at = max(r.index("margin ") + len(r[r.index("margin "):].split("  ")[0]) for r in lines
                    if "margin " in r)
    assert all(w[:detail_at].strip() == "" for w in lines if not w.lstrip().startswith(("pass", "FAIL")))


def test_property4_of_a_robot_without_coriolis_terms_reads_C_0_and_margin_plus_0():
    import math

    from ricl.ocp.unicycle import Unicycle
    from ricl.verify.properties import unicycle as props

    claim = {c.id: c for c in props.CLAIMS}["ch4.property4"]
    v = claim.evaluate(SimpleNamespace(properties=props.evaluate(Unicycle())))
    assert v.verdict == "holds" and "C = 0" in v.detail and math.copysign(1.0, v.margin) == 1.0


def test_aligned_columns_fit_their_widest_cell_and_wrap_the_last():
    from ricl.verify.cli import aligned

    rows = [["pass", "a", "(2.8), Algorithm step 1", "margin 0.5", "short"],
            ["FAIL", "longer-id", "(2.12)-(2.14), (2.20)", "margin -31", "word " * 30]]
    lines = aligned(rows, indent=2, width=80)
    first = [ln for ln in lines if ln.lstrip().startswith(("pass", "FAIL"))]
    assert len({ln.index("margin") for ln in first}) == 1          # no equation runs into the margin column
    detail = first[0].index("short")
    assert first[1].index("word") == detail and len(lines) > 2
    assert all(ln[:detail].strip() == "" for ln in lines[2:])


def test_workers_are_bounded_by_the_machine_and_by_the_work(capsys, monkeypatch, tmp_path):
    """--workers 30 on this machine runs at most one process per core (and a report no more than its scenarios),
    saying so; nothing is refused."""
    import os

    from ricl.verify import cli, report

    assert cli._machine_workers(30) == min(30, os.cpu_count() or 1)
    assert "--workers 30 on a machine with" in capsys.readouterr().err or (os.cpu_count() or 1) >= 30
    asked = {}

    def write(names, out, **kw):   # what the command would hand the report, then stop
        asked.update(kw, names=names)
        raise SystemExit(0)
    monkeypatch.setattr(report, "write", write)
    with pytest.raises(SystemExit):
        cli.main(["report", "--only", "ch2-mds", "--workers", "30", "--out", str(tmp_path / "r")])
    assert asked["workers"] == 1


def test_one_plant_file_serves_lqr_adp_and_check(tmp_path, capsys):
    """ricl check read [gains] K0 where ricl adp reads [adp] K0, and each refused the other's file: now one file of
    either form serves all three, the learner's parameters in one place (a key given in both is refused)."""
    plant = tmp_path / "plant.toml"
    plant.write_text('[environment]\nkind = "mass-damping-stiffness"\nM = 1.0\nC = 2.0\nG = 1.0\n[weights]\nQ2 = 1.0\n'
                     '[adp]\nexplore_time = 2.0\ninterval = 0.1\n[environment_range]\nC = [0.5, 2.0]\n')
    assert main(["lqr", str(plant)]) == 0
    assert main(["adp", str(plant), "--json"]) == 0
    capsys.readouterr()
    assert main(["check", str(plant), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller"] == "impedance-adaptation"
    assert {c["id"] for c in out["conditions"]} >= {"K0-stabilising", "K0-stabilising-range", "rank-intervals"}
    as_check = tmp_path / "check.toml"
    as_check.write_text('controller = "impedance-adaptation"\n[gains]\nexplore_time = 2.0\n[environment]\n'
                        'kind = "mass-damping-stiffness"\nM = 1.0\nC = 2.0\nG = 1.0\n')
    assert main(["lqr", str(as_check)]) == 0 and main(["check", str(as_check)]) == 0
    capsys.readouterr()
    both = tmp_path / "both.toml"
    both.write_text(as_check.read_text() + "[adp]\nexplore_time = 3.0\n")
    for cmd in ("lqr", "check"):
        assert main([cmd, str(both)]) == 2
        assert capsys.readouterr().err.startswith("ricl: error: gains.explore_time: given in [gains] and in [adp]")
