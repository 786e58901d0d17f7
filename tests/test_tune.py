"""ricl tune: from a gain file that fails ricl check to the nearest gains that pass it, the file written back with
its comments and other tables, the limits, zones and kept gains untouched."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import ricl
from ricl.ocp.errors import InputError
from ricl.verify import config, tune
from ricl.verify.cli import main
from ricl.verify.gain_check import check

SHIPPED = sorted((Path(__file__).resolve().parents[1] / "examples" / "gains").glob("*.toml"))

#: failing files of the four controllers whose conditions are the gains' (comments and a [state] table among them)
FAILING = {
    "saturated": '# too much cross-coupling\ncontroller = "saturated-kinematic"\n[gains]\nL1 = 10.0\nL2 = 20.0\n'
                 'L3 = 40.0  # L3 too large for (4.33)\nchi = 0.02\nv_max = 0.35\nomega_max = 0.3\n',
    "blf": 'controller = "blf-kinematic"\n[gains]\nL1 = 114.0\nL2 = 3.3\nL3 = 40.0\nchi = 0.001\nv_max = 0.4\n'
           'omega_max = 0.4\nhumans = [{center = [1.0, -0.3], radius = 0.4}]\n[state]\n'
           'initial_pose = [0.0, 0.0, 0.0]  # the robot starts here\n',
    "impedance": 'controller = "adaptive-impedance"\n[gains]\nM_D = 0.1\nC_D = 0.3  # under-damped\nG_D = 1.0\n'
                 'K = 5.0\nGamma_psi = 0.1\n',
    "robust": 'controller = "robust-dynamic"\n[gains]\nK = 15.0\nb = 0.01\na0 = 1.0\ndecay = -0.01  # growing\n',
}


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_gain_file_tunes_to_one_that_passes(path):
    doc = config.load(path)
    tuned = ricl.tune(doc)
    assert tuned.passes == all(c["holds"] for c in check(tuned.doc)["conditions"] if c["kind"] == "required")
    if check(doc)["holds"]:
        assert tuned.passes and tuned.changes == []
    else:
        assert tuned.passes, tuned.message


@pytest.mark.parametrize("name", sorted(FAILING))
def test_a_failing_file_is_tuned_to_a_file_that_passes_ricl_check(name, tmp_path, capsys):
    src = tmp_path / f"{name}.toml"
    src.write_text(FAILING[name])
    assert main(["check", str(src)]) == 1
    out = tmp_path / f"{name}-tuned.toml"
    assert main(["tune", str(src), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "->" in printed and "written" in printed
    assert main(["check", str(out)]) == 0
    before, after = config.load(src), config.load(out)
    for k in ("v_max", "omega_max", "humans"):   # the task's limits and zones are not the tuner's to change
        assert before["gains"].get(k) == after["gains"].get(k)
    assert before.get("state") == after.get("state")
    text = out.read_text()
    assert [line.split("#", 1)[1] for line in text.splitlines() if "#" in line] == \
        [line.split("#", 1)[1] for line in FAILING[name].splitlines() if "#" in line]   # every comment kept


def test_a_kept_gain_stays_and_the_others_move(tmp_path, capsys):
    src = tmp_path / "imp.toml"
    src.write_text(FAILING["impedance"])
    assert main(["tune", str(src), "--keep", "C_D", "--keep", "M_D", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {c["gain"] for c in out["changes"]} == {"G_D"}
    assert main(["tune", str(src), "--keep", "Z"]) == 2


def test_what_no_gain_can_fix_is_said_in_one_line(tmp_path, capsys):
    """A start inside the zone (a precondition of Theorem 4 on the state, not the gains): exit 1, the reason."""
    src = tmp_path / "inside.toml"
    src.write_text(FAILING["blf"].replace("initial_pose = [0.0, 0.0, 0.0]", "initial_pose = [1.0, -0.3, 0.0]"))
    assert main(["tune", str(src)]) == 1
    assert "precondition-g0-human0" in capsys.readouterr().out.splitlines()[0]


def test_an_existing_output_is_not_replaced_without_force(tmp_path):
    src, out = tmp_path / "r.toml", tmp_path / "mine.toml"
    src.write_text(FAILING["robust"])
    out.write_text("# the user's own file\n")
    assert main(["tune", str(src), "--out", str(out)]) == 2
    assert out.read_text() == "# the user's own file\n"
    assert main(["tune", str(src), "--out", str(out), "--force"]) == 0
    assert config.load(out)["gains"]["decay"] > 0


def test_maximise_rho_raises_the_decay_rate_within_the_change_allowed(capsys):
    doc = config.load(SHIPPED[[p.stem for p in SHIPPED].index("ch4-saturated-kinematic")])
    for within in (0.1, 0.5):
        tuned = ricl.tune(doc, maximise="rho", within=within)
        assert tuned.passes and tuned.after["rho"] > tuned.before["rho"]
        for k, old, new in tuned.changes:
            assert abs(new - old) <= within * abs(old) * (1 + 1e-9), (k, old, new)
    assert main(["tune", str(SHIPPED[0]), "--maximise", "rho", "--within", "ten"]) == 2


def test_maximise_margin_raises_the_smallest_relative_margin():
    doc = config.load(SHIPPED[[p.stem for p in SHIPPED].index("ch3-adaptive-impedance")])
    tuned = ricl.tune(doc, maximise="margin", within=0.5)
    rel = {c["id"]: c["margin"] for c in tuned.before["conditions"] if c["kind"] == "required"}
    after = {c["id"]: c["margin"] for c in tuned.after["conditions"] if c["kind"] == "required"}
    assert tuned.passes and min(after[i] / abs(rel[i]) for i in rel) > 1.2
    with pytest.raises(ricl.InputError, match="rho is the decay rate"):
        ricl.tune(doc, maximise="rho")


def test_tune_region_on_the_thesis_chapter4_gains_ends_with_one_clear_line(capsys):
    """(4.33) fails near e = 0 for the least-squares law under |v| <= 0.35 m/s: the search over gains says so, with
    the closest result and where it fails, in one line, and changes nothing."""
    path = SHIPPED[[p.stem for p in SHIPPED].index("ch4-saturated-kinematic")]
    assert main(["tune", str(path), "--region", "--within", "20%", "--certify"]) == 1
    first = capsys.readouterr().out.splitlines()[0]
    assert "no gains within 20 % of these made region-4.33 hold" in first and "of e = 0" in first
    assert "not a proof" in first and "certify: counterexample" in first
    assert main(["tune", str(path), "--certify"]) == 2


def test_the_report_shows_what_the_thesis_gains_would_have_needed(tmp_path):
    """ch4-tracking's gains fail (4.34) as printed (a finding): the report gives the nearest gains that pass it too,
    and those gains do pass every condition and finding of ricl check."""
    assert main(["report", "--only", "ch4-tracking", "--out", str(tmp_path / "r")]) == 0
    index = json.loads((tmp_path / "r" / "report.json").read_text())
    (entry,) = index["scenarios"]
    (sat,) = [ch for ch in entry["gain_checks"] if ch["controller"] == "saturated-kinematic"]
    near = sat["nearest_passing"]
    assert near["passes"] and {c["gain"] for c in near["changes"]} <= {"L1", "L2", "L3", "chi"}
    gains = {**{k: v for k, v in config.load(SHIPPED[[p.stem for p in SHIPPED].index("ch4-saturated-kinematic")])
                ["gains"].items()}, **{c["gain"]: c["to"] for c in near["changes"]}}
    out = check({"controller": "saturated-kinematic", "gains": gains})
    assert all(c["holds"] for c in out["conditions"] if c["kind"] in ("required", "finding"))
    assert "Nearest gains of saturated-kinematic" in (tmp_path / "r" / "ch4-tracking" / "README.md").read_text()


def test_convex_conditions_are_said_so_and_solved_to_their_nearest_point():
    """C_D^2 >= 4 M_D G_D is linear in the logarithms, 2 log C_D - log M_D - log G_D >= log 4: the nearest point in
    log-gains moves them along (-1, 2, -1) (up to the margin asked above 0, and the rounding to 3 digits), which the
    tuner reaches, just past the boundary; a negative decay is no logarithm: said local."""
    import math

    doc = {"controller": "adaptive-impedance",
           "gains": {"M_D": 0.1, "C_D": 0.3, "G_D": 1.0, "K": 5.0, "Gamma_psi": 0.1}}
    tuned = ricl.tune(doc, keep=("K", "Gamma_psi"))
    assert tuned.passes and "convex in the gains' logarithms" in tuned.message
    y = {k: math.log(new / old) for k, old, new in tuned.changes}
    assert y["C_D"] / -y["M_D"] == pytest.approx(2.0, rel=0.15) and y["G_D"] == pytest.approx(y["M_D"], rel=0.15)
    (fact,) = [c for c in tuned.after["conditions"] if c["id"] == "factorisation"]
    assert 0 < fact["margin"] < 0.05 * 31.0      # on the boundary's near side (the margin was -31), not beyond
    robust = ricl.tune({"controller": "robust-dynamic", "gains": {"K": 15.0, "b": 0.01, "a0": 1.0, "decay": -0.01}})
    assert robust.passes and "a local result" in robust.message


@pytest.mark.parametrize("call, field", [
    (lambda d: tune.tune(None), "doc"),
    (lambda d: tune.tune(d, keep="M_D"), "--keep"),
    (lambda d: tune.tune(d, target=-1.0), "target"),
    (lambda d: tune.tune(d, target=float("nan")), "target"),
    (lambda d: tune.tune(d, findings="yes"), "findings"),
    (lambda d: tune.tune_region(None), "doc"),
])
def test_the_python_callers_arguments_are_refused_by_name(call, field):
    """What the command cannot pass but a Python caller can: no document, a bare string for keep (it was read
    letter by letter: "D is not a gain"), a negative or NaN target (taken), a string for findings (taken as true)."""
    doc = {"controller": "adaptive-impedance", "gains": {"M_D": 0.1, "C_D": 0.1, "G_D": 1.0}}
    with pytest.raises(InputError) as e:
        call(doc)
    assert e.value.field == field
