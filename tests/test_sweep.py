"""Sweeps: distributions, deterministic samples, the serial and Dask paths giving one aggregate,
resuming after a kill, the reproducing command, and the falsification search."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from ricl.ocp.errors import InputError
from ricl.verify import sweep
from ricl.verify.cli import main

VARY = {"initial_pose.0": "uniform(-0.3, 0.3)", "humans.0.center.1": "uniform(-0.5, -0.1)"}


#: the region checks at 256 samples and one search: the sweeps' mechanics are the subject here, not the
#: region checks (tests/test_faults.py and docs/regions.md cover those at their defaults)
QUICK_REGION = ("region.samples=256", "region.searches=1")


def small(samples=6, seed=3):
    return sweep.SweepSpec("ch5-kobuki", dict(VARY), samples, seed, ["horizon=3", *QUICK_REGION])


@pytest.mark.parametrize("text, ok", [("uniform(0, 1)", True), ("normal(0, 0.1)", True), ("choice(0.3, [1, 2])", True),
                                      ("grid(0, 1, 3)", True), ("uniform(1, 0)", False), ("normal(0, -1)", False),
                                      ("grid(0, 1, 2.5)", False), ("beta(1, 2)", False), ("uniform(a, b)", False)])
def test_distributions_are_parsed_or_refused_by_key(text, ok):
    if ok:
        assert sweep.Dist.parse("k", text).kind == text.split("(")[0]
    else:
        with pytest.raises(InputError) as e:
            sweep.Dist.parse("k", text)
        assert e.value.field == "--vary k"


def test_samples_depend_only_on_seed_and_index():
    spec = sweep.SweepSpec("ch5-kobuki", {"a": "uniform(0, 1)", "g": "grid(0, 1, 3)", "h": "grid(5, 6, 2)"}, 12, 9)
    first = [spec.params(i) for i in range(12)]
    assert [spec.params(i) for i in reversed(range(12))][::-1] == first
    assert len({p["a"] for p in first}) == 12
    # grid keys enumerated jointly, mixed radix of the index: all 3 x 2 combinations in 6 samples
    assert {(p["g"], p["h"]) for p in first[:6]} == {(g, h) for g in (0.0, 0.5, 1.0) for h in (5.0, 6.0)}


def test_serial_and_a_two_worker_local_cluster_give_the_same_aggregate():
    serial = sweep.run(small())
    cluster = sweep.run(small(), workers=2)
    assert serial["path"] == "serial" and cluster["path"] == "dask" and cluster["workers"] == 2
    assert serial["claims"] == cluster["claims"] and serial["samples"] == 6
    assert serial["claims"]["ch5.theorem4-barrier"]["holds"] == 6


def test_local_workers_keep_glibcs_dynamic_mmap_threshold():
    """Dask's nanny would set MALLOC_TRIM_THRESHOLD_ in a local worker, which fixes glibc's mmap threshold and
    slowed every sample there; ricl's LocalCluster leaves it out and keeps the one-thread BLAS."""
    import dask
    import distributed  # noqa: F401

    assert "MALLOC_TRIM_THRESHOLD_" in dask.config.get("distributed.nanny.pre-spawn-environ")   # Dask's default
    env = sweep.worker_environ()
    assert "MALLOC_TRIM_THRESHOLD_" not in env and env.get("OPENBLAS_NUM_THREADS") in (1, "1")
    ex = sweep._Dask(1, None)
    try:
        got = ex.client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    finally:
        ex.close()
    assert list(got.values()) == [None]


def test_json_output_keeps_progress_on_stderr(capsys, monkeypatch):
    import functools

    from ricl.verify.progress import Progress

    monkeypatch.setattr(sweep, "Progress", functools.partial(Progress, every=0))   # a line per sample, however quick
    sets = [a for q in ("horizon=1", *QUICK_REGION) for a in ("--set", q)]
    main(["sweep", "ch5-kobuki", "--samples", "2", "--json", *sets, "--vary", "initial_pose.0=uniform(-0.3, 0.3)"])
    cap = capsys.readouterr()
    assert json.loads(cap.out)["samples"] == 2
    assert "1/2 samples, " in cap.err and "2/2 samples, " in cap.err and "\r" not in cap.err


def test_worst_case_command_reproduces_its_margin(capsys):
    agg = sweep.run(small(samples=3))
    w = agg["claims"]["ch5.theorem4-bound"]["worst"][0]
    args = [a.strip("'") for a in w["command"].split()[2:] if a != "--set"]
    main(["verify", "ch5-kobuki", "--json", *sum((["--set", a] for a in args[1:]), [])])
    out = json.loads(capsys.readouterr().out)
    got = next(c for c in out["claims"] if c["id"] == "ch5.theorem4-bound")
    assert got["margin"] == pytest.approx(w["margin"], rel=1e-12)


def test_resume_after_a_kill_loses_and_repeats_nothing(tmp_path):
    out = tmp_path / "sweep.jsonl"
    sets = [a for q in ("horizon=3", *QUICK_REGION) for a in ("--set", q)]
    varies = [a for k, v in VARY.items() for a in ("--vary", f"{k}={v}")]
    cmd = [sys.executable, "-m", "ricl", "sweep", "ch5-kobuki", "--samples", "16", "--seed", "3", *sets,
           "--out", str(out), "--json", *varies]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    t0 = time.time()
    while time.time() - t0 < 60 and (not out.exists() or len(out.read_text().splitlines()) < 5):
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    before = [json.loads(x)["index"] for x in out.read_text().splitlines()[1:] if x.strip().endswith("}")]
    assert 4 <= len(before) < 16
    spec = sweep.SweepSpec("ch5-kobuki", dict(VARY), 16, 3, ["horizon=3", *QUICK_REGION])
    resumed = sweep.run(spec, out=out)
    idx = [json.loads(x)["index"] for x in out.read_text().splitlines()[1:] if x.strip()]
    assert sorted(idx) == list(range(16))                      # every sample once
    assert resumed["resumed"] == len(set(before))
    assert resumed["claims"] == sweep.run(spec)["claims"]     # as if never interrupted


def test_an_existing_file_of_another_sweep_is_refused(tmp_path):
    out = tmp_path / "s.jsonl"
    sweep.run(small(samples=2), out=out)
    with pytest.raises(InputError) as e:
        sweep.run(small(samples=2, seed=4), out=out)
    assert e.value.field == "--out"


def test_falsification_finds_the_chapter4_gains_that_fail_4_34():
    # (4.34) as printed needs L3^2 < L1 L2 (scalar gains); the search finds a violating set and
    # reports whether Theorem 2's bound fails on the trajectory there too
    spec = sweep.SweepSpec("ch4-tracking", {"gains.L1": "uniform(1, 40)", "gains.L2": "uniform(1, 40)",
                                            "gains.L3": "uniform(1, 40)"}, 1, 0, ["horizon=1", *QUICK_REGION])
    out = sweep.falsify(spec, "ch4.gains-4.34", maxiter=2, popsize=4)
    p = out["params"]
    assert out["counterexample"] and p["gains.L3"] ** 2 >= p["gains.L1"] * p["gains.L2"]
    assert out["claims_there"]["ch4.gains-4.34"][0] == "violated"
    bound = out["claims_there"]["ch4.theorem2-bound"][0]   # Theorem 2 asserts nothing where (4.33) fails too
    assert bound == "precondition-failed" if out["claims_there"]["ch4.gains-4.33"][0] == "violated" else \
        bound in ("holds", "violated")


def test_cli_refuses_bad_vary_and_unknown_claim(capsys):
    assert main(["sweep", "ch5-kobuki", "--vary", "initial_pose.0=beta(1,2)"]) == 2
    assert main(["sweep", "ch5-kobuki", "--falsify", "ch9.nothing", "--vary", "initial_pose.0=uniform(0,1)"]) == 2
    assert "ch9.nothing" in capsys.readouterr().err


def test_unquoted_text_in_choice_is_refused_with_an_example_that_works(capsys):
    """choice(kanayama, social) is not JSON: the message shows the quoted form, which then runs."""
    assert main(["sweep", "cbf-keepout", "--samples", "2", "--vary", "nominal=choice(kanayama,social)"]) == 2
    err = capsys.readouterr().err
    example = err.split("e.g. ")[1].split(" or ")[0]
    assert example == 'choice("kanayama", "social")'
    assert main(["sweep", "cbf-keepout", "--samples", "2", "--vary", f"nominal={example}"]) == 0


@pytest.mark.parametrize("vary, names", [
    ("gains.L9=uniform(0,1)", "gains.L9"),                 # misspelt: every sample would be refused
    ("humans.5.center.0=uniform(0,1)", "humans"),          # ch4-tracking has no humans
    ('gains.L1=choice(10, "ten")', "expected a number"),   # one choice value of the wrong kind
])
@pytest.mark.parametrize("mode", [["--samples", "2"], ["--falsify", "ch4.gains-4.34"]])
def test_a_varied_key_that_names_no_parameter_is_refused_before_any_sample(vary, names, mode, capsys):
    key = vary.split("=")[0]
    if mode[0] == "--falsify" and "choice" in vary:
        vary = key + "=choice(1, 2)"
        names = "uniform"                                  # falsification searches a box
    assert main(["sweep", "ch4-tracking", *mode, "--vary", vary]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ricl: error: --vary {key}: ") and names in err, err


@pytest.mark.parametrize("flags, field", [(["--workers", "0"], "--workers"), (["--seed", "-1"], "--seed"),
                                          (["--maxiter", "0"], "--maxiter")])
def test_sweep_flags_out_of_range_are_refused(flags, field, capsys):
    assert main(["sweep", "ch2-ds", "--samples", "1", *flags]) == 2
    assert capsys.readouterr().err.startswith(f"ricl: error: {field}: must be between ")


def test_report_sweep_adds_a_robustness_section(tmp_path):
    from ricl.verify import report

    index = report.write(["ch5-kobuki"], tmp_path, sweep_samples=2)
    rob = index["scenarios"][0]["robustness"]
    assert rob["samples"] == 2 and "ch5.theorem4-barrier" in rob["claims"]
    assert "## Robustness" in (tmp_path / "ch5-kobuki" / "README.md").read_text()
