"""The boundary (issue 21): bad input exits 2 with one line naming the user's key; an interrupted sweep
keeps every finished sample; a report or a trace never overwrites a file ricl did not write; no
number passes silently."""

from __future__ import annotations

import json
import os
import re
import sys

import numpy as np
import pytest

from ricl.verify import sweep
from ricl.verify.cli import main

PROGRESS = re.compile(r"^\d+/\d+ samples(, .*)?$|^\d+ of at most \d+ evaluations|^\[\d+/\d+\] ")


def _refused(argv, key, capsys) -> str:
    """Exit 2 and one message line naming ``key`` (besides progress lines), no traceback."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = [x for x in err.strip().splitlines() if not PROGRESS.match(x)]
    assert len(lines) == 1 and lines[0].startswith(f"ricl: error: {key}"), err
    return lines[0]


BIG = "9" * 400


@pytest.mark.parametrize("name, setting, key", [
    ("ch4-tracking", f"horizon={BIG}", "horizon"),                     # a 400-digit integer
    ("ch4-tracking", "horizon=1e308", "horizon"),                      # steps overflow
    ("ch4-tracking", "dt=5e-324", "dt"),
    ("ch4-tracking", "horizon=1e11", "horizon"),                       # past the step limit
    ("ch3-ke110", "task.duration=1e308", "task.duration"),
    ("ch4-tracking", "gains.L1=1e308", "gains.L1"),                    # LinAlgError before
    ("cbf-keepout", "humans.0.radius=1e308", "humans.0.radius"),       # radius**2 overflowed
    ("cbf-keepout", "humans=[{}]", "humans.0.center"),                 # KeyError before
    ("ch4-tracking", "gains=5", "gains"),
    ("ch4-tracking", f"seed={BIG}", "seed"),
    ("ch5-kobuki", "seed=1e300", "seed"),
    ("cbf-keepout", "seed=-1", "seed"),
    ("ch4-tracking", "seed=1.5", "seed"),
    ("ch4-tracking", "initial_pose.-1=0.5", "initial_pose.-1"),      # no counting from the end
    ("cbf-arm", "workspace.0.normal=[1e308, 0.0]", "workspace.0.normal"),
    ("cbf-arm", "workspace.0.normal=[0.0, 0.0]", "workspace.0.normal"),
    ("ch5-sim", "neural.nodes=100000000", "neural.nodes"),            # a network that never builds
    ("ch3-ke110", "trials=100000", "trials"),
    ("ch3-trends", "stiffness_values=[" + ", ".join(["1.0"] * 30) + "]", "stiffness_values"),
    ("mj-ch4-lumibot", "robot.l=1", "robot.l"),                        # the MuJoCo base's wheels, set by robot
    ("mj-ch4-lumibot", "robot.m0=0.01", "robot.m0"),
    ("mj-ch4-lumibot", "desired.speed=71", "desired"),                  # its social reference beyond z_r's range
    ("mj-ch4-lumibot", "humans.0.radius=3", "desired, social, humans"),  # the zone pushes the reference beyond it
    ("mj-ch5-kobuki", "reference.speed=80", "reference"),
    ("mj-ch3-experiment", "wall.position=-1e12", "wall"),               # the tip starts 1e12 m into the plate
    ("ch3-ke110", "q0.0=2.0", "task.end, q0"),                          # the task, relative to the start, unreachable
    ("mj-ch5-kobuki", "kobuki.timestep=1000000.0", "kobuki.timestep"),  # no MuJoCo step fits in a period
    ("mj-ch4-lumibot", "lumibot.timestep=1.5", "lumibot.timestep"),
    ("mj-ch3-experiment", "mujoco.timestep=0.01", "mujoco.timestep"),
    ("cbf-keepout", "filter.lookahead=1000000", "filter.lookahead"),     # the default W = diag(1, 1e12) singular
    ("mj-ch4-lumibot", "lumibot.wheel_mass=1e-15", "lumibot, robot"),    # MuJoCo refuses a wheel's inertia
    ("mj-ch5-kobuki", "kobuki.wheel_mass=1e-15", "kobuki"),
    ("mj-ch4-lumibot", "lumibot.chassis_radius=1e-15", "robot.l, lumibot.chassis_radius"),   # wheels outside it
    ("mj-ch4-lumibot", "lumibot.wheel_mass=1e12", "robot.m0, lumibot.wheel_mass"),   # wheels heavier than the base
    ("mj-ch5-kobuki", "kobuki.wheel_mass=1e3", "kobuki.mass, kobuki.wheel_mass"),
])
def test_extreme_scenario_values_are_refused_by_key(name, setting, key, capsys):
    _refused(["simulate", name, "--set", setting], key, capsys)


@pytest.mark.parametrize("name, setting", [("mj-ch4-lumibot", "robot.friction_omega=1411"),   # MuJoCo's base spins up
                                           ("mj-ch4-lumibot", "robot.friction_omega=1e9")])
def test_a_plant_that_leaves_the_controllers_range_is_a_diverged_run(name, setting, capsys):
    """A measurement the controller refuses after the first period is the plant's run diverging (exit 1, when),
    not a refusal of an input the user never set (found by the simulate property at 5000 examples)."""
    pytest.importorskip("mujoco")
    assert main(["simulate", name, "--set", "horizon=0.2", "--set", setting, "--json"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("ricl: numerical failure: the closed loop diverged: at t = ") and err.count("\n") == 1, err


@pytest.mark.parametrize("name, length", [("cbf-arm", []), ("cbf-arm-7dof", ["--set", "horizon=0.2"])])
def test_a_filtered_arm_whose_state_turns_non_finite_is_a_diverged_run(name, length, capsys):
    """A torque limit of 1e12 N m lets the filter's torques blow the RK4 step up: the run diverged (exit 1, when),
    not the filter refusing the state q it was handed (found by the simulate property at 10,000 examples)."""
    assert main(["simulate", name, *length, "--set", "filter.enabled=true",
                 "--set", "filter.tau_max=1e12", "--json"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("ricl: numerical failure: the closed loop diverged: its state is not finite at t = "), err
    assert err.count("\n") == 1, err


def test_a_key_set_twice_is_refused(capsys):
    _refused(["simulate", "ch4-tracking", "--set", "v_max=0.3", "--set", "v_max=0.2"], "--set", capsys)


@pytest.fixture
def mds(tmp_path):
    from test_cli import MDS

    p = tmp_path / "mds.toml"
    p.write_text(MDS)
    return p


@pytest.mark.parametrize("setting, key", [("adp.explore_time=1e308", "adp.explore_time"),
                                          ("adp.explore_time=2e5", "adp.explore_time"),   # 2e8 steps
                                          ("reference.z0=1e200", "reference.z0"),
                                          ("adp.window=1e-300", "adp.window"),
                                          ("adp.K0=[[1e308, 0, 0]]", "adp.K0"),
                                          ("adp.dt=1e308", "adp.dt"),
                                          # an automatic dt of 2.5e-8 s: 4e7 samples, 6.9 GiB of trace
                                          ("environment.M=1e-6", "adp.explore_time")])
def test_extreme_adp_values_are_refused_by_key(mds, setting, key, capsys):
    _refused(["adp", str(mds), "--set", setting], key, capsys)


@pytest.mark.parametrize("setting, key", [("gains.W_star_bound=1e308", "gains.W_star_bound"),
                                          ("gains.W_star_bound=-1", "gains.W_star_bound")])
def test_extreme_gain_values_are_refused_by_key(setting, key, capsys):
    _refused(["check", "examples/gains/ch5-neural-dynamic.toml", "--set", setting], key, capsys)


def test_files_that_are_not_toml_text_are_refused(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'controller = "blf"\n[gains]\nL1 = 1\xff\n')
    assert "not UTF-8" in _refused(["check", str(bad)], "FILE", capsys)
    assert "is a folder" in _refused(["check", str(tmp_path)], "FILE", capsys)


@pytest.mark.parametrize("content", ["hello\n", "[1,2]\n", "\n{}\n", 'hello', '{"sweep": {}}\n{"claims": {}}\n'])
def test_sweep_out_refuses_a_file_that_is_not_a_sweep_file(content, tmp_path, capsys):
    f = tmp_path / "s.jsonl"
    f.write_text(content)
    _refused(["sweep", "ch4-tracking", "--set", "horizon=0.05", "--vary", "initial_pose.0=uniform(0,1)",
              "--samples", "1", "--out", str(f)], "--out", capsys)
    assert f.read_text() == content                                       # untouched


@pytest.mark.parametrize("argv, key", [
    (["--vary", "initial_pose.0=uniform(-1e308,1e308)"], "--vary initial_pose.0"),
    (["--vary", "initial_pose.0=grid(0,1,Infinity)"], "--vary initial_pose.0"),
    (["--vary", "initial_pose.0=normal(0,NaN)"], "--vary initial_pose.0"),
    (["--vary", "initial_pose.0=uniform(0,1)", "--vary", "initial_pose.0=uniform(0,2)"], "--vary initial_pose.0"),
    (["--falsify", "ch4.theorem3"], "--vary"),
    (["--vary", "initial_pose.0=uniform(0,1)", "--samples", "1000000000"], "--samples"),
    (["--vary", "initial_pose.0=uniform(0,1)", "--scheduler", "nonsense"], "--scheduler"),
    (["--vary", "gains.L1=choice(-1)"], "--vary"),                      # no sample evaluated
])
def test_bad_sweep_requests_are_refused(argv, key, capsys):
    samples = [] if "--samples" in argv else ["--samples", "2"]
    _refused(["sweep", "ch4-tracking", "--set", "horizon=0.05", *samples, *argv], key, capsys)


def test_a_sample_record_is_kept_the_moment_it_finishes(tmp_path, monkeypatch, capsys):
    """An interruption after three samples keeps their three records; the resumed sweep runs the rest."""
    evaluate = sweep.evaluate
    calls = {"n": 0}

    def interrupted(spec, params):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return evaluate(spec, params)
    monkeypatch.setattr(sweep, "evaluate", interrupted)
    f = tmp_path / "s.jsonl"
    argv = ["sweep", "ch4-tracking", "--set", "horizon=0.05", "--vary", "initial_pose.0=uniform(0,1)",
            "--samples", "6", "--out", str(f)]
    assert main(argv) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("ricl: interrupted")
    assert [json.loads(x).get("index") for x in f.read_text().splitlines()[1:]] == [0, 1, 2]
    monkeypatch.setattr(sweep, "evaluate", evaluate)
    main([*argv, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["resumed"] == 3 and out["samples"] == 6


def test_a_record_cut_mid_line_is_dropped_and_run_again(tmp_path, capsys):
    f = tmp_path / "s.jsonl"
    argv = ["sweep", "ch4-tracking", "--set", "horizon=0.05", "--vary", "initial_pose.0=uniform(0,1)",
            "--samples", "2", "--out", str(f), "--json"]
    main(argv)
    full = json.loads(capsys.readouterr().out)
    lines = f.read_text().splitlines(keepends=True)
    f.write_text("".join(lines[:2]) + lines[2][:25])                      # the second record cut mid-line
    main(argv)
    again = json.loads(capsys.readouterr().out)
    assert again["resumed"] == 1 and again["claims"] == full["claims"]
    assert all(json.loads(x) for x in f.read_text().splitlines())        # every line whole


_CORRUPT = {
    "a claim not [verdict, margin]": lambda r: {**r, "claims": {**r["claims"], "x": 5}},
    "a claim cut short": lambda r: {**r, "claims": {**r["claims"], "x": ["holds"]}},
    "an unknown verdict": lambda r: {**r, "claims": {**r["claims"], "x": ["maybe", 1.0]}},
    "a margin in words": lambda r: {**r, "claims": {**r["claims"], "x": ["holds", "big"]}},
    "params not a table": lambda r: {**r, "params": 5},
    "no params": lambda r: {k: v for k, v in r.items() if k != "params"},
    "params edited": lambda r: {**r, "params": {k: 0.123 for k in r["params"]}},
    "an error that is not text": lambda r: {**r, "error": 5},
    "a negative index": lambda r: {**r, "index": -1},
    "a verdict edited": lambda r: {**r, "claims": {k: ["violated" if v[0] == "holds" else "holds", v[1]]
                                                   for k, v in r["claims"].items()}},
    "no digest": lambda r: {k: v for k, v in r.items() if k != "digest"},
}


_SWEEP = ["sweep", "ch4-tracking", "--set", "horizon=0.05", "--vary", "initial_pose.0=uniform(0,1)", "--samples", "2"]


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory) -> str:
    """The file of a finished two-sample sweep."""
    f = tmp_path_factory.mktemp("sweep") / "s.jsonl"
    assert main([*_SWEEP, "--out", str(f), "--json"]) in (0, 1)
    return f.read_text()


@pytest.mark.parametrize("how", sorted(_CORRUPT))
def test_a_corrupted_sample_record_is_refused_on_resume(how, finished_sweep, tmp_path, capsys):
    """A record edited or damaged between runs is refused by its line, with the file as it was: resuming from it
    would aggregate numbers this sweep never computed (each raised a traceback before)."""
    f = tmp_path / "s.jsonl"
    argv = [*_SWEEP, "--out", str(f)]
    lines = finished_sweep.splitlines()
    lines[1] = json.dumps(_CORRUPT[how](json.loads(lines[1])))
    f.write_text("\n".join(lines) + "\n")
    before = f.read_text()
    assert "line 2" in _refused(argv, "--out", capsys)
    assert f.read_text() == before


@pytest.mark.skipif(sys.platform == "win32", reason="flock")
def test_a_sweep_file_another_sweep_is_writing_is_refused(finished_sweep, tmp_path, capsys):
    """Two sweeps on one file would interleave their records: the second is refused while the first holds the
    lock, and the file is left as it was."""
    import fcntl

    f = tmp_path / "s.jsonl"
    f.write_text(finished_sweep)
    with f.open("a") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        assert "another ricl sweep" in _refused([*_SWEEP, "--out", str(f)], "--out", capsys)
    assert f.read_text() == finished_sweep


def test_a_report_never_overwrites_what_ricl_did_not_write(tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "index.md").write_text("my notes")
    _refused(["report", "--only", "ch4-tracking", "--out", str(user)], "--out", capsys)
    assert (user / "index.md").read_text() == "my notes"
    _refused(["report", "--only", "ch4-tracking", "--out", ""], "--out", capsys)
    rep = tmp_path / "rep"
    assert main(["report", "--only", "ch4-tracking", "--out", str(rep)]) == 0
    capsys.readouterr()
    (rep / "ch4-tracking" / "notes.txt").write_text("mine too")
    _refused(["report", "--only", "ch4-tracking", "--out", str(rep)], "--out", capsys)
    assert (rep / "ch4-tracking" / "notes.txt").read_text() == "mine too"


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    """A finished report of one scenario, copied for each test that edits it."""
    rep = tmp_path_factory.mktemp("report") / "rep"
    assert main(["report", "--only", "ch4-tracking", "--out", str(rep), "--workers", "1"]) == 0
    return rep


def _not_regular(rep, how):
    import os

    if how == "an empty folder":
        (rep / "mine").mkdir()
    elif how == "a tree of folders":
        (rep / "mine" / "a" / "b").mkdir(parents=True)
    elif how == "a link to a folder":
        (rep.parent / "elsewhere").mkdir()
        (rep / "mine").symlink_to(rep.parent / "elsewhere", target_is_directory=True)
    else:
        os.mkfifo(rep / "mine")


@pytest.mark.parametrize("how", ["an empty folder", "a tree of folders", "a link to a folder", "a pipe"])
def test_a_report_folder_with_an_entry_ricl_did_not_write_is_refused(how, small_report, tmp_path, capsys):
    """An entry that is not a file ricl listed (deleted without asking before) is refused at the start, left as it
    was."""
    import os
    import shutil

    rep = tmp_path / "rep"
    shutil.copytree(small_report, rep)
    _not_regular(rep, how)
    assert "mine" in _refused(["report", "--only", "ch4-tracking", "--out", str(rep)], "--out", capsys)
    assert os.path.lexists(rep / "mine")


def test_a_file_put_into_the_report_folder_while_it_runs_is_kept(small_report, tmp_path, monkeypatch, capsys):
    """The folder is checked at the start and replaced at the end: what the user puts there meanwhile moves into
    the new report, or, where the new report has that name, stays in <out>.kept-1, and the run says so."""
    import shutil

    from ricl.verify import report

    rep = tmp_path / "rep"
    shutil.copytree(small_report, rep)
    write = report._write

    def meanwhile(*args, **kwargs):
        (rep / "notes.txt").write_text("mine")                       # a new name
        (rep / "index.md").unlink()
        (rep / "index.md").write_text("my index")                   # a name the new report writes too
        return write(*args, **kwargs)
    monkeypatch.setattr(report, "_write", meanwhile)
    assert main(["report", "--only", "ch4-tracking", "--out", str(rep), "--workers", "1", "--json"]) == 0
    kept = json.loads(capsys.readouterr().out)["kept"]
    assert (rep / "notes.txt").read_text() == "mine"
    assert (tmp_path / "rep.kept-1" / "index.md").read_text() == "my index"
    assert (rep / "index.md").read_text() != "my index" and len(kept) == 2
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".rep.")]   # no hidden leftovers


def test_an_interrupted_report_leaves_the_earlier_one_whole(tmp_path, monkeypatch, capsys):
    from ricl.verify import report

    rep = tmp_path / "rep"
    assert main(["report", "--only", "ch4-tracking", "--out", str(rep)]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in rep.iterdir()}

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(report, "_scenario", interrupted)
    assert main(["report", "--only", "ch4-tracking", "--out", str(rep)]) == 130
    assert {p.name: p.stat().st_mtime_ns for p in rep.iterdir()} == before
    assert "report was not written" in capsys.readouterr().err


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="process start times from Linux's /proc")
def test_an_abandoned_partial_report_is_named_and_kept_and_a_live_one_is_not_judged(tmp_path):
    """A report killed before it could clean up leaves its .partial folder; the next report to the same folder names
    it (its writer's pid no longer runs the process that wrote it) and keeps it, as it keeps a folder another report
    is writing now or one without ricl's record.  The installed report holds no writer record."""
    import subprocess

    from ricl.verify import report

    rep = tmp_path / "rep"
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.2)"])
    dead = report._process_identity(child.pid)
    child.wait()
    folders = {}
    pid, start = report._process_identity(os.getpid()).split()
    for name, record in (("dead", dead), ("live", f"{pid} {start}"), ("reused", f"{pid} {int(start) - 1}"),
                         ("none", None)):
        folders[name] = tmp_path / f".rep.{name}.partial"
        folders[name].mkdir()
        if record is not None:
            (folders[name] / report.WRITER).write_text(record)
    assert report.abandoned(rep) == [folders["dead"], folders["reused"]]   # a pid now running another process
    with pytest.warns(RuntimeWarning) as said:
        assert main(["report", "--only", "ch2-mds", "--out", str(rep)]) == 0
    assert [str(w.message).split(" holds ")[0] for w in said] == [str(folders["dead"]), str(folders["reused"])]
    assert all(f.is_dir() for f in folders.values())
    assert not list(rep.rglob(report.WRITER))


def test_simulate_out_replaces_a_file_only_when_told(tmp_path, capsys):
    f = tmp_path / "trace.npz"
    f.write_bytes(b"precious")
    _refused(["simulate", "ch4-tracking", "--set", "horizon=0.05", "--out", str(f)], "--out", capsys)
    assert f.read_bytes() == b"precious"
    assert main(["simulate", "ch4-tracking", "--set", "horizon=0.05", "--out", str(f), "--force"]) == 0
    assert np.load(f)["t"].size == 51
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.npz", "trace.npz.columns.json"]   # no temporary
    # file left: the trace and the description of its columns


def test_json_tells_non_finite_numbers_from_not_applicable():
    from ricl.verify.jsonout import plain

    assert plain({"a": float("nan"), "b": np.inf, "c": -np.inf, "d": None}) == \
        {"a": "nan", "b": "inf", "c": "-inf", "d": None}


def test_the_reproduce_line_is_shell_quoted():
    import shlex

    spec = sweep.SweepSpec("ch4-tracking", {}, 1, sets=["initial_pose.0=\"0'; echo INJECTED; echo '\""])
    line = spec.command({})
    assert shlex.split(line)[-1] == spec.sets[0]


def test_a_run_that_starts_on_its_reference_does_not_judge_the_bound(capsys):
    """V1(0) = 0: the exponential bound asks V1 to stay exactly 0; the claim says so (precondition)."""
    from ricl.verify import scenarios

    sc = scenarios.get("ch5-kobuki")
    r = sc.run(sc.resolve(["horizon=0.5", "humans=[]", "initial_pose=[0.0, 0.0, 0.7853981633974483]"]))
    v = {x.id: x for x in sc.claims(r)}["ch5.theorem4-bound"]
    assert v.verdict == "precondition-failed" and "V1(0) = 0" in v.detail


def test_direction_survives_extreme_entries():
    from ricl.ocp import validate

    # closed forms; scaling and one sqrt cost a few ulps (2.2e-16 each), 1e-15 admits round-off only
    np.testing.assert_allclose(validate.direction("n", [1e300, 1e300], 2), [2**-0.5, 2**-0.5], rtol=1e-15)
    np.testing.assert_allclose(validate.direction("n", [3e-300, -4e-300], 2), [0.6, -0.8], rtol=1e-15)


def test_c_level_prints_do_not_reach_json_stdout():
    """What a C library writes to descriptor 1 during a --json command (OSQP's polishing note) goes to
    stderr; stdout holds the JSON alone."""
    import subprocess
    import sys

    script = ("import os, sys\nfrom ricl.verify import cli\nscen = cli.cmd_scenarios\n"
              "def noisy(args):\n    os.write(1, b'Polishing not needed\\n')\n    return scen(args)\n"
              "cli.cmd_scenarios = noisy\nsys.exit(cli.main(['scenarios', '--json']))\n")
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert isinstance(json.loads(p.stdout), list)
    assert "Polishing not needed" in p.stderr


@pytest.mark.parametrize("text, field", [
    ('controller = "robust-dynamic"\ngains = 5\n', "gains"),
    ('controller = "robust-dynamic"\ngains = ""\n', "gains"),
    ('controller = "blf-kinematic"\nstate = [1, 2]\n', "state"),
    ("x = " + "1" * 5000 + "\n", "FILE"),
    ("x = " + "[" * 2000 + "]" * 2000 + "\n", "FILE"),
])
def test_a_check_file_that_no_parser_should_see_is_refused_by_name(tmp_path, capsys, text, field):
    """A table that is a value, an integer of more than 4300 digits, nesting beyond the parser's depth: exit 2,
    one line naming the field, no traceback."""
    from ricl.verify.cli import main

    path = tmp_path / "f.toml"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"ricl: error: {field}:" in err and "Traceback" not in err


@pytest.mark.parametrize("value", ["1" * 5000, "[" * 2000 + "]" * 2000])
def test_a_set_value_no_parser_should_see_is_refused_by_its_key(capsys, value):
    from ricl.verify.cli import main

    assert main(["simulate", "ch2-mds", "--set", f"horizon={value}"]) == 2
    assert "ricl: error: horizon:" in capsys.readouterr().err


def test_an_endless_input_file_is_refused_before_it_is_read_whole(tmp_path, capsys):
    from ricl.verify import config
    from ricl.verify.cli import main

    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:
        fh.truncate(config.MAX_FILE + 10)
    assert main(["check", str(big)]) == 2
    assert "larger than 16 MB" in capsys.readouterr().err


@pytest.mark.parametrize("bad, words", [
    (np.array([0.1, 0.2, 0.3 + 1j]), "complex"),
    (np.ma.masked_array([0.1, 0.2, 0.3], [0, 1, 0]), "masked"),
    (np.array(["a", "b", "c"]), "text"),
    ([True, 0.2, 0.3], "boolean"),
    (np.array([True, False, True]), "boolean"),
    ([0.1, None, 0.3], "got None"),                      # NumPy reads None as NaN ("contains NaN" before)
    (["0.1", "0.2", "0.3"], "text"),                     # float() reads "0.1" (taken before)
])
def test_no_silent_cast_of_complex_masked_text_or_boolean_values(bad, words):
    """What a float conversion takes silently (the imaginary part dropped, the mask ignored, True read as 1.0) is
    refused by name: in a step, in a factory parameter and in the LQR ground truth."""
    import ricl
    from ricl import InputError

    c = ricl.make("saturated-kinematic")
    with pytest.raises(InputError, match=words) as e:
        c.step(0.0, bad, [0.0, 0.0, 0.2], [0.1, 0.0], 1e-3)
    assert e.value.field == "pose"
    with pytest.raises(InputError, match="boolean"):
        ricl.make("robust-dynamic", K=True)
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    with pytest.raises(InputError, match="complex") as e:
        ricl.lqr(A + 1j * np.eye(2), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
    assert e.value.field == "A"


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_report_workers_end_with_their_parent(sig, tmp_path):
    """ricl report --workers 2 killed (SIGKILL or SIGTERM): its workers end too, within seconds, so nothing goes on
    into the abandoned folder and nobody holds the parent's stdout open (they lived on for 15 minutes before)."""
    import signal
    import subprocess
    import time

    psutil = pytest.importorskip("psutil")
    p = subprocess.Popen([sys.executable, "-m", "ricl", "report", "--only", "ch4-tracking,ch5-kobuki,ch4-follow",
                          "--workers", "2", "--out", str(tmp_path / "rep")], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL)
    parent = psutil.Process(p.pid)
    deadline = time.monotonic() + 60
    while len(parent.children()) < 2 and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.1)
    workers = parent.children(recursive=True)
    assert len(workers) >= 2, "the pool's workers did not start"
    time.sleep(0.5)   # inside their scenarios
    p.send_signal(getattr(signal, sig))
    p.communicate(timeout=15)                    # the pipe reaches its end: no process holds it any more
    gone, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, [w.pid for w in alive]


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX process groups")
def test_ctrl_c_of_a_dask_sweep_is_one_line(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group: the sweep's Dask workers ignore it and ricl alone answers,
    exit 130 with one line and the finished samples kept (each worker printed a traceback before)."""
    import os
    import signal
    import subprocess
    import time

    pytest.importorskip("distributed")
    out = tmp_path / "s.jsonl"
    p = subprocess.Popen([sys.executable, "-m", "ricl", "sweep", "ch4-tracking", "--samples", "40", "--vary",
                          "initial_pose.0=uniform(-0.7,-0.3)", "--set", "horizon=5", "--workers", "2", "--out",
                          str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, text=True,
                         # a terminal's process answers Ctrl-C: a test run started in the background (nohup, `&` in a
                         # script) ignores SIGINT, and the sweep would inherit that and run on (seen in CI)
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and p.poll() is None and (not out.exists()
                                                                    or out.read_text().count("\n") < 3):
            time.sleep(0.2)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:   # a sweep that outlives the test (a failure) is killed, its pipes closed: nothing leaks into later tests
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
    lines = [x for x in err.strip().splitlines() if not PROGRESS.match(x)]
    assert p.returncode == 130 and lines == ["ricl: interrupted; what had finished is kept"], err[-2000:]


def test_sizes_past_their_limit_are_refused_first_naming_the_limit(tmp_path, capsys):
    """A B of 5,000 columns, 5,000 humans and a 50-joint arm were attempted for minutes: each is refused at once,
    the limit in the message, the field named with its table."""
    big_b = tmp_path / "b.json"
    big_b.write_text(json.dumps({"system": {"A": [[-1.0]], "B": [[1.0] * 5000]}, "weights": {"Q": 1.0, "R": 1.0}}))
    assert "at most 50 inputs" in _refused(["lqr", str(big_b)], "system.B", capsys)
    crowd = tmp_path / "crowd.json"
    crowd.write_text(json.dumps({"controller": "blf-kinematic",
                                 "gains": {"humans": [{"center": [float(i), 5.0]} for i in range(5000)]}}))
    assert "at most 2000 humans" in _refused(["check", str(crowd)], "gains.humans", capsys)
    links = "".join(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                    'ixy="0" ixz="0" iyz="0"/></inertial></link>' for i in range(51))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/></joint>' for i in range(50))
    urdf = tmp_path / "long.urdf"
    urdf.write_text(f'<robot name="long">{links}{joints}</robot>')
    assert "at most 25" in _refused(["verify", "ch3-7dof", "--set", f"arm.urdf={urdf}", "--set", "trials=0"],
                                    "arm", capsys)


def test_a_full_disk_is_said_with_the_path(tmp_path, monkeypatch, capsys):
    """An OSError that carries no file name (a write on a full disk) names the output folder, exit 2, one line."""
    import errno

    from ricl.verify import report

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(report, "write", full)
    out = tmp_path / "rep"
    assert main(["report", "--only", "ch4-tracking", "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == f"ricl: error: --out: {out}: No space left on device"


def test_a_zero_lqr_gain_gives_the_absolute_gain_error(capsys):
    """A zero state weight makes the LQR gain K* = 0: the relative error ||K - K*|| / ||K*|| has nothing to scale by,
    and the run reports the absolute error, finite, in valid JSON (found by the simulate property at 5000 examples:
    ch2-ds with weights.Q2 = -0.0 divided by zero and printed inf)."""
    assert main(["simulate", "ch2-ds", "--set", "adp.explore_time=1.0", "--set", "horizon=1.5", "--set",
                 "weights.Q2=-0.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["K_lqr"] == [[0.0, 0.0]] and 0 <= out["error"] < 1e-12


@pytest.mark.parametrize("name, params, key", [("robust-dynamic", {"b": 5e-324}, "b"),   # 1 / b overflowed
                                               ("cbf-unicycle", {"n_humans": np.int64(2**62)}, "n_humans")])
def test_make_refuses_a_denormal_gain_and_an_absurd_zone_count_by_name(name, params, key):
    """Found by the API property at 10,000 examples: b = 5e-324 made 1 / b overflow (a RuntimeWarning), and
    n_humans = 2**62 reached CasADi's symbol constructor (a NotImplementedError)."""
    from ricl import controllers
    from ricl.ocp.errors import InputError

    with pytest.raises(InputError) as exc:
        controllers.make(name, **params)
    assert exc.value.field == key


def test_a_large_b_is_taken_without_an_overflow_warning():
    """The check on b's inverse does no arithmetic on b (b = 1e20 overflowed b * max in a first version)."""
    import warnings

    from ricl import controllers

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        controllers.make("robust-dynamic", b=1e20)


def test_a_report_whose_folder_cannot_be_made_is_refused_by_out(tmp_path, capsys):
    """--out under a regular file: refused by --out and the folder it could not write in, not by a temporary
    path the user never gave."""
    (tmp_path / "file").write_text("mine")
    line = _refused(["report", "--out", str(tmp_path / "file" / "rep"), "--only", "ch2-mds"], "--out", capsys)
    assert ".partial" not in line and str(tmp_path / "file") in line
    assert (tmp_path / "file").read_text() == "mine"


@pytest.mark.parametrize("value", [1e308, np.float64(-1e101), float("nan"), float("inf")])
def test_a_float_beyond_the_magnitude_limit_is_refused_by_number(value):
    """validate.number's fast path for floats keeps the limit (a neural-dynamic ``high`` of 1e308 reached the RBF
    centres and was refused by their name; found by the API property at 10,000 examples)."""
    import ricl
    from ricl.ocp import validate

    with pytest.raises(ricl.InputError) as e:
        validate.number("high", value)
    assert e.value.field == "high"
    with pytest.raises(ricl.InputError) as e:
        ricl.make("neural-dynamic", high=value)
    assert e.value.field == "high"


def test_an_endless_or_nested_certificate_is_unreadable_not_a_crash(tmp_path, capsys):
    """``ricl certify --recheck`` reads at most MAX_CERTIFICATE bytes (/dev/zero would fill the memory), and names
    nesting and a too-long integer as what they are: exit 2, one line."""
    from ricl.verify.certify import recheck

    big = tmp_path / "big.json"
    with open(big, "wb") as fh:
        fh.truncate(recheck.MAX_CERTIFICATE + 1)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000)
    long = tmp_path / "long.json"
    long.write_text('{"format": 1' + "0" * 5000 + "}")
    for path, words in ((big, "larger than 256 MB"), (deep, "nested too deeply"), (long, "holds a number")):
        assert main(["certify", "--recheck", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and "Traceback" not in err, err


def test_an_out_file_in_a_folder_that_cannot_hold_it_is_named_by_out(tmp_path, capsys):
    """The temporary file beside --out is ricl's, not the user's: a folder where it cannot be created is reported
    by --out; an empty path is refused, not taken as no path."""
    plain = tmp_path / "file"
    plain.write_text("")
    assert "is not a folder" in _refused(["simulate", "ch4-tracking", "--set", "horizon=1", "--out", f"{plain}/t.csv"],
                                         "--out", capsys)
    if sys.platform.startswith("linux"):   # a folder that is writable by its mode (root) and holds no new files
        line = _refused(["simulate", "ch4-tracking", "--set", "horizon=1", "--out", "/proc/t.csv"], "--out", capsys)
        assert "cannot write a file in /proc" in line
    _refused(["simulate", "ch4-tracking", "--set", "horizon=1", "--out", ""], "--out", capsys)
    _refused(["certify", "--recheck", ""], "--recheck", capsys)


@pytest.mark.parametrize("controller, setting, field", [
    ("kanayama", "k_x = [1, 2]", "gains.k_x"),
    ("neural-dynamic", "nodes = 2.5", "gains.nodes"),
    ("neural-dynamic", "nodes = 1000000000", "gains.nodes"),
])
def test_gains_that_pass_the_conditions_are_gains_the_factory_takes(controller, setting, field, tmp_path, capsys):
    """A check that passes builds the controller: what ``ricl.make`` refuses (a vector for a scalar gain, a
    fractional or absurd node count) is refused by ``ricl check`` by the same field, not reported as passing."""
    path = tmp_path / "g.toml"
    path.write_text(f'controller = "{controller}"\n[gains]\n{setting}\n')
    _refused(["check", str(path)], field, capsys)


def test_a_byte_order_mark_is_read_and_a_json_key_given_twice_is_refused(tmp_path, capsys):
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b'\xef\xbb\xbfcontroller = "kanayama"\n[gains]\nk_x = 10.0\n')
    assert main(["check", str(bom)]) == 0
    capsys.readouterr()
    twice = tmp_path / "twice.json"
    twice.write_text('{"controller": "kanayama", "gains": {"k_x": 10.0, "k_x": -1.0}}')
    assert "'k_x' is given twice" in _refused(["check", str(twice)], "FILE", capsys)
    assert "'a' is given twice" in _refused(["simulate", "ch2-mds", "--set", 'horizon={"a": 1, "a": 2}'], "horizon",
                                            capsys)


@pytest.mark.parametrize("A, B, field, words", [
    ([["0", "1"], ["0", "0"]], [[0.0], [1.0]], "A", "text, not numbers"),
    (np.zeros((0, 0)), np.zeros((0, 1)), "A", "0 states"),
    (np.zeros((2, 2)), np.zeros((2, 0)), "B", "0 inputs"),
    (np.zeros((2001, 2001)), np.ones((2001, 1)), "A", "2001 states"),
])
def test_lqr_refuses_text_empty_and_oversized_problems_by_name(A, B, field, words):
    import ricl
    from ricl.ocp.errors import InputError

    n = np.shape(A)[0]
    with pytest.raises(InputError) as exc:
        ricl.lqr(A, B, np.eye(n), np.eye(max(np.shape(B)[1], 1)))
    assert exc.value.field == field and words in exc.value.message


def test_a_repeated_unstable_mode_is_one_rank_test_and_one_entry_of_the_refusal():
    """A = I with one input: 300 copies of the mode 1, none stabilisable.  Tested once (a rank test per copy took
    minutes at 3000 states), listed once with its count."""
    import ricl
    from ricl.ocp.errors import InputError

    with pytest.raises(InputError) as exc:
        ricl.lqr(np.eye(300), np.ones((300, 1)), np.eye(300), [[1.0]])
    assert exc.value.field == "A, B" and "[1 (300 times)]" in exc.value.message


def test_numpy_numbers_are_parameters_as_a_files_numbers_are():
    """A Python caller's np.float32, np.int64 and real arrays are read as numbers; boolean, complex and text
    arrays are still refused."""
    import ricl
    from ricl.ocp.errors import InputError

    sc = ricl.scenario("ch4-tracking")
    a = sc.run({"horizon": np.int64(1), "initial_pose": np.array([0.1, 0.0, 0.0], np.float32)})
    b = sc.run({"horizon": 1, "initial_pose": [float(np.float32(0.1)), 0.0, 0.0]})
    assert np.array_equal(a.trace.x, b.trace.x)
    for bad in (np.array([True, False, True]), np.array([0.1, 0, 0]) + 0j, np.array(["0.1", "0", "0"])):
        with pytest.raises(InputError, match="initial_pose"):
            sc.run({"horizon": 1, "initial_pose": bad})


@pytest.mark.parametrize("folder", ["file", "missing-parent/under-a-file"])
def test_a_cache_folder_that_cannot_be_used_is_said_once_in_one_line(folder, tmp_path):
    """RICL_CACHE_DIR naming a file (or a folder under one): the run goes on in CasADi's virtual machine and says
    so once, as one line, whether the simulator, a controller or the report's workers would have compiled."""
    import subprocess

    (tmp_path / "file").write_text("")
    (tmp_path / "missing-parent").write_text("")
    env = {**__import__("os").environ, "RICL_CACHE_DIR": str(tmp_path / folder)}
    for argv in (["simulate", "ch4-tracking", "--set", "horizon=0.5"],
                 ["report", "--only", "ch2-mds", "--out", str(tmp_path / "rep")]):
        r = subprocess.run([sys.executable, "-m", "ricl.verify.cli", *argv], capture_output=True, text=True,
                           env=env, timeout=300)
        said = [x for x in r.stderr.splitlines() if "cannot use RICL_CACHE_DIR" in x]
        assert r.returncode == 0 and len(said) == 1 and said[0].startswith("ricl: cannot use"), r.stderr
        assert "Traceback" not in r.stderr and "RuntimeWarning" not in r.stderr, r.stderr


@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [["scenarios"], ["examples", "ch3-adaptive-impedance.toml"],
                                  ["check", "examples/gains/ch5-neural-dynamic.toml", "--json"]])
def test_a_full_disk_behind_stdout_is_one_line_naming_stdout(argv):
    """stdout on a full device: exit 2 with "stdout: No space left on device", and nothing more when Python
    flushes at exit (the --json path's own copy of stdout printed "Exception ignored" and exited 120)."""
    import subprocess

    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "ricl.verify.cli", *argv], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip() == "ricl: error: stdout: No space left on device", r.stderr


@pytest.mark.parametrize("vary, words", [("horizon=choice(0.1,0.2)", "is also given by --set"),
                                         ("=uniform(0,1)", "no key before '='")])
def test_a_key_both_set_and_varied_or_missing_is_named_as_what_it_is(vary, words, capsys):
    """Was "--set: horizon is set twice ('horizon=0.05', then 'horizon=0.1')" and "--vary : --set: malformed key"."""
    line = _refused(["sweep", "ch4-tracking", "--set", "horizon=0.05", "--samples", "2", "--vary", vary], "--vary",
                    capsys)
    assert words in line and "--set:" not in line, line


@pytest.mark.parametrize("text, words", [("[" * 3000, "nested too deeply"), ("1" * 5000, "cannot read"),
                                         ('{"index": 0, "index": 1}', "given twice")])
def test_a_record_line_no_parser_should_see_is_refused_by_its_line(text, words, finished_sweep, tmp_path, capsys):
    """A resumed sweep file whose line 2 is nested 3000 deep, a 5000-digit integer or a key twice: refused by the
    line (a RecursionError and a ValueError traceback before); the same values in --vary's choice(...) too."""
    f = tmp_path / "s.jsonl"
    lines = finished_sweep.splitlines()
    lines[1] = text
    f.write_text("\n".join(lines) + "\n")
    line = _refused([*_SWEEP, "--out", str(f)], "--out", capsys)
    assert "line 2" in line and words in line, line
    if not text.startswith("{"):
        line = _refused([*_SWEEP[:4], "--samples", "2", "--vary", f"initial_pose.0=choice({text})"],
                        "--vary initial_pose.0", capsys)
        assert words in line, line
