"""`ricl check`: each controller's closed-form conditions, against closed forms and the thesis's gains,
and broken gains that must be pinpointed."""

import json
import subprocess
import sys

import numpy as np
import pytest

from ricl.ocp.errors import InputError
from ricl.verify.gain_check import check

THESIS_4_46 = {"L1": 10.0, "L2": 20.0, "L3": 20.0, "chi": 0.02, "v_max": 0.35, "omega_max": 0.3}


def _by_id(out):
    return {c["id"]: c for c in out["conditions"]}


def test_chapter4_gains_fail_the_printed_condition_and_pass_the_proofs():
    out = check({"controller": "saturated-kinematic", "gains": THESIS_4_46})
    c = _by_id(out)
    assert not c["gains-4.34"]["holds"] and c["gains-4.33"]["holds"]
    # scalar gains: sigma in (0.5 L3^2 / L1, L2 / 0.5) = (20, 40), closed form
    assert out["sigma_interval"] == pytest.approx([20.0, 40.0], rel=1e-9)
    # rho(sigma) = min(2 (L1 - 0.5 L3^2/sigma), 2 (L2 - 0.5 sigma)) is maximal where the two meet
    s = out["sigma_best"]
    assert 2 * (10 - 200 / s) == pytest.approx(2 * (20 - 0.5 * s), rel=1e-9) == pytest.approx(out["rho"], rel=1e-9)
    # the printed (4.34) is a finding about the thesis, not a failure of the gains: the proof needs (4.33)
    assert c["gains-4.34"]["kind"] == "finding" and c["gains-4.33"]["kind"] == "required"
    assert out["holds"] and "typo" in out["note"]


def test_scalar_kinematic_condition_matches_its_closed_form():
    # (4.34) as printed holds iff L3^2 < L1 L2 for scalar gains
    for L3, expected in ((14.0, True), (14.2, False)):
        out = check({"controller": "saturated-kinematic", "gains": {**THESIS_4_46, "L3": L3}})
        assert _by_id(out)["gains-4.34"]["holds"] is expected


def test_indefinite_gain_is_pinpointed():
    L1 = [[1, 0, 0], [0, -1, 0], [0, 0, 1]]
    out = check({"controller": "saturated-kinematic", "gains": {**THESIS_4_46, "L1": L1}})
    c = _by_id(out)
    assert not c["L1-positive-definite"]["holds"] and c["L1-positive-definite"]["margin"] == pytest.approx(-1.0)


def test_impedance_factorisation_and_its_failure():
    ok = check({"controller": "adaptive-impedance", "gains": {"M_D": 0.1, "C_D": 0.7, "G_D": 1.0}})
    assert ok["holds"]
    lam, gam = np.diag(ok["Lambda"]), np.diag(ok["Gamma"])
    np.testing.assert_allclose(lam + gam, 7.0, rtol=1e-12)     # K_C = C_D / M_D
    np.testing.assert_allclose(lam * gam, 10.0, rtol=1e-12)    # K_G = G_D / M_D
    bad = check({"controller": "adaptive-impedance", "gains": {"M_D": 0.1, "C_D": 0.3, "G_D": 1.0}})
    assert not bad["holds"] and not _by_id(bad)["factorisation"]["holds"]


def test_reference_adaptation_rate_condition():
    g = {"sigma": [0.5, 0.5], "gradient_lower": [0.5, 0.2], "gradient_upper": [1.5, 2.0]}
    c = _by_id(check({"controller": "reference-adaptation", "gains": g}))["rate-3.22"]
    assert c["holds"] and c["margin"] == pytest.approx(min(0.5 * 0.7, 2 - 0.5 * 3.5))
    c = _by_id(check({"controller": "reference-adaptation", "gains": {**g, "sigma": [1.0, 1.0]}}))["rate-3.22"]
    assert not c["holds"]                                       # 1.5 + 2.0 > 2
    c = _by_id(check({"controller": "reference-adaptation", "gains": {"eta": 2.5}}))["rate-algorithm1"]
    assert not c["holds"]


def test_reference_adaptation_learners_other_than_algorithm1(tmp_path, capsys):
    from ricl.verify.cli import main

    f = tmp_path / "g.toml"
    f.write_text('controller = "reference-adaptation"\n[gains]\nlearner = "bayesian"\n')
    assert main(["check", str(f)]) == 0
    assert capsys.readouterr().out.startswith("reference-adaptation: no condition to check")   # not "every ... holds"
    out = check({"controller": "reference-adaptation", "gains": {"learner": "identified-model"}})
    assert out["conditions"] == [] and "no closed-form condition applies to the identified-model" in out["note"]
    with pytest.raises(InputError) as e:     # an unknown learner has no condition to fail: refused
        check({"controller": "reference-adaptation", "gains": {"learner": "foo"}})
    assert e.value.field == "gains.learner"


def test_adp_rank_and_stabilising_K0():
    tables = {"environment": {"kind": "mass-damping-stiffness", "M": 1.0, "C": 1.0, "G": 1.0},
              "reference": {"U": -0.5, "V": 1.0, "z0": 0.2}, "weights": {"Q1": 1.0, "Q2": 1.0, "R": 1.0}}
    out = check({"controller": "impedance-adaptation", "gains": {"interval": 0.5, "explore_time": 2.0}, **tables})
    assert not _by_id(out)["rank-intervals"]["holds"]           # 4 intervals for 3*4/2 + 3 = 9 unknowns
    assert _by_id(out)["K0-stabilising"]["holds"]
    # over an interval: damping C in [0.2, 3] x nominal keeps the default K0 stabilising, a
    # stiffness factor down to 0.1 too (x'' = -(1 + C) x' - (1 + G) x stays Hurwitz for C, G > 0)
    rng = check({"controller": "impedance-adaptation", "gains": {}, **tables,
                 "environment_range": {"C": [0.2, 3.0], "G": [0.1, 2.0]}})
    assert _by_id(rng)["K0-stabilising-range"]["holds"]
    # K0 = [0.5, 0.5, 0]: x'' = -(C - 0.5) x' - (G - 0.5) x, stable at the nominal C = 1 but not
    # for a damping factor below 0.5
    weak = check({"controller": "impedance-adaptation", "gains": {"K0": [[0.5, 0.5, 0.0]]}, **tables,
                  "environment_range": {"C": [0.2, 1.0]}})
    assert _by_id(weak)["K0-stabilising"]["holds"] and not _by_id(weak)["K0-stabilising-range"]["holds"]
    with pytest.raises(InputError) as e:
        check({"controller": "impedance-adaptation", "gains": {}, **tables, "environment_range": {"C": [2.0, 1.0]}})
    assert e.value.field == "environment_range.C"
    # the model is x'' = -x' - x - f with f = -K0 xi: K0 = [5, 5, 0] gives x'' = 4x' + 4x (unstable)
    out = check({"controller": "impedance-adaptation", "gains": {"K0": [[5.0, 5.0, 0.0]]}, **tables})
    assert not _by_id(out)["K0-stabilising"]["holds"]


def test_neural_and_blf_and_cbf_preconditions():
    out = check({"controller": "neural-dynamic", "gains": {}, "state": {"z0": [0.2, 0.0]}})
    c = _by_id(out)
    assert not c["precondition-z0"]["holds"]                    # |v(0)| = 0.2 > k_a = 0.15
    assert out["rho2"] == pytest.approx(min(22.0, 0.1 * 0.02, 0.1 * 0.02))
    humans = [{"center": [1.0, -0.3], "radius": 0.4}]
    out = check({"controller": "blf-kinematic", "gains": {"humans": humans}, "state": {"initial_pose": [1.0, -0.1, 0]}})
    assert not _by_id(out)["precondition-g0-human0"]["holds"]
    out = check({"controller": "cbf-unicycle", "gains": {"humans": humans}, "state": {"initial_pose": [0.0, 0.0, 0]}})
    assert out["holds"]


@pytest.mark.parametrize("doc, field", [({"gains": {}}, "controller"), ({"controller": "pid"}, "controller"),
                                        ({"controller": "kanayama", "gains": {"k_z": 1}}, "gains.k_z"),
                                        ({"controller": "kanayama", "extra": {}}, "extra"),
                                        # a tuple default (k_a = (0.15, 0.25)) is checked like a list: nan is bad
                                        # input, not a failing condition
                                        ({"controller": "neural-dynamic", "gains": {"k_a": float("nan")}},
                                         "gains.k_a"),
                                        ({"controller": "neural-dynamic", "state": {"z_0": [0.0, 0.0]}}, "state.z_0")])
def test_bad_input_names_the_field(doc, field):
    with pytest.raises(InputError) as e:
        check(doc)
    assert e.value.field == field


def test_cli_exit_codes_and_json(tmp_path):
    f = tmp_path / "sat.toml"
    # L3 = 30 fails the proof's (4.33) too (0.25 L3^2 = 225 > L1 L2 = 200): exit 1
    f.write_text('controller = "saturated-kinematic"\n[gains]\nL1 = 10\nL2 = 20\nL3 = 30\n')
    r = subprocess.run([sys.executable, "-m", "ricl", "check", str(f), "--json"], capture_output=True, text=True)
    assert r.returncode == 1 and json.loads(r.stdout)["controller"] == "saturated-kinematic"
    r = subprocess.run([sys.executable, "-m", "ricl", "check", str(f), "--set", "gains.L3=20"],
                       capture_output=True, text=True)   # (4.33) holds, the printed (4.34) does not: a finding
    assert r.returncode == 0 and "every condition checked holds (1 finding" in r.stdout
    assert "not checked: Theorem 2's inequality over a region" in r.stdout   # what the plain check leaves out
    r = subprocess.run([sys.executable, "-m", "ricl", "check", str(f), "--set", "gains.L3=10"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "finding" not in r.stdout
    r = subprocess.run([sys.executable, "-m", "ricl", "check", str(f), "--set", "gains.L4=1"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "gains.L4" in r.stderr and "Traceback" not in r.stderr


GAIN_FILES = {"ch3-adaptive-impedance": True, "ch3-reference-adaptation": True, "ch4-saturated-kinematic": True,
              "ch4-robust-dynamic": True, "ch5-blf-kinematic": True, "ch5-neural-dynamic": True,
              "broken-impedance": False}


@pytest.mark.parametrize("name", sorted(GAIN_FILES))
def test_shipped_gain_files(name):
    # the thesis's gains of chapters 3-5 all hold ((4.34) as printed is a finding); the broken file fails (3.26)
    from pathlib import Path

    from ricl.verify import config

    doc = config.load(Path(__file__).resolve().parent.parent / "examples" / "gains" / f"{name}.toml")
    out = check(doc)
    assert out["holds"] is GAIN_FILES[name]
    failing = {c["id"] for c in out["conditions"] if not c["holds"]}
    expected = {"ch4-saturated-kinematic": {"gains-4.34"}, "broken-impedance": {"factorisation"}}
    assert failing == expected.get(name, set())


def test_a_non_finite_K0_is_named():
    doc = {"controller": "impedance-adaptation", "gains": {"K0": [[float("nan"), 1.0, 1.0]]},
           "environment": {"kind": "mass-damping-stiffness", "M": 0.01, "C": 0.01, "G": 1.0},
           "reference": {"U": -18.0, "V": 1.0, "z0": 0.2}, "weights": {"Q1": 1.0, "Q2": 1.0, "R": 1.0}}
    with pytest.raises(InputError) as e:
        check(doc)
    assert e.value.field == "gains.K0" and "finite" in e.value.message
    doc["gains"]["K0"] = [-1.0, -1.0, 1.0]   # a flat row for the single input
    assert check(doc)["conditions"][0]["id"] == "K0-stabilising"


# -- strict conditions fail at equality; non-strict ones hold there (one test per kind of condition) ----------
ADAPTIVE = {"M_D": 0.1, "C_D": 0.7, "G_D": 1.0, "K": 5.0, "Gamma_psi": 0.1}
NEURAL = {"k_a": [0.15, 0.25]}


@pytest.mark.parametrize("controller, gains, state, condition, holds", [
    # scalar > 0: zero and negative zero fail
    ("saturated-kinematic", {**THESIS_4_46, "chi": 0.0}, {}, "chi-positive", False),
    ("saturated-kinematic", {**THESIS_4_46, "chi": -0.0}, {}, "chi-positive", False),
    ("saturated-kinematic", {**THESIS_4_46, "chi": 1e-15}, {}, "chi-positive", True),   # the least admitted
    ("neural-dynamic", {**NEURAL, "Gamma": 0.0}, {}, "Gamma-positive", False),
    ("neural-dynamic", {**NEURAL, "Gamma": 0.0}, {}, "rho2-positive", False),
    # positive definite: a zero eigenvalue fails, also relative to the matrix's scale
    ("adaptive-impedance", {**ADAPTIVE, "K": 0.0}, {}, "K-positive-definite", False),
    ("adaptive-impedance", {**ADAPTIVE, "K": [[1e6, 0.0], [0.0, 1e-7]]}, {}, "K-positive-definite", False),
    ("adaptive-impedance", {**ADAPTIVE, "K": [[1e6, 0.0], [0.0, 1e-3]]}, {}, "K-positive-definite", True),
    ("adaptive-impedance", {**ADAPTIVE, "Gamma_psi": 0.0}, {}, "Gamma_psi-positive-definite", False),
    # k_c^2 >= 4 k_g: a critically damped target holds, a slightly under-damped one fails, at any scale
    ("adaptive-impedance", {**ADAPTIVE, "M_D": 1.0, "C_D": 2.0, "G_D": 1.0}, {}, "factorisation", True),
    ("adaptive-impedance", {**ADAPTIVE, "M_D": 1.0, "C_D": 1.999, "G_D": 1.0}, {}, "factorisation", False),
    ("adaptive-impedance", {**ADAPTIVE, "M_D": 1e12}, {}, "factorisation", False),   # the largest admitted
    # |1 - eta| < 1: eta = 2 and eta = 0 fail
    ("reference-adaptation", {"eta": 2.0}, {}, "rate-algorithm1", False),
    ("reference-adaptation", {"eta": 0.0}, {}, "rate-algorithm1", False),
    # |z_i(0)| < k_a,i: at the limit it fails
    ("neural-dynamic", NEURAL, {"z0": [0.15, 0.0]}, "precondition-z0", False),
    # g(xi(0)) > 0: on the zone's boundary it fails
    ("blf-kinematic", {"humans": [{"center": [1.0, 0.0], "radius": 1.0}]}, {"initial_pose": [0.0, 0.0, 0.0]},
     "precondition-g0-human0", False),
])
def test_condition_boundary(controller, gains, state, condition, holds):
    out = check({"controller": controller, "gains": gains, "state": state})
    c = _by_id(out)[condition]
    assert c["holds"] is holds, c
    if not holds:
        assert out["holds"] is False


@pytest.mark.parametrize("key, value", [("M_D", 1e300), ("chi", 1e-300)])
def test_numbers_that_would_overflow_are_refused_at_the_boundary(key, value):
    controller, gains = ("adaptive-impedance", ADAPTIVE) if key == "M_D" else ("saturated-kinematic", THESIS_4_46)
    with pytest.raises(InputError, match=f"gains.{key}: numbers must be 0 or between"):
        check({"controller": controller, "gains": {**gains, key: value}})


def test_rank_intervals_hold_at_equality():
    """(2.11) needs as many intervals as unknowns: exactly that many is enough (non-strict)."""
    doc = {"controller": "impedance-adaptation", "gains": {"explore_time": 0.5, "interval": 0.1},
           "environment": {"kind": "damping-stiffness", "C": 1.0, "G": 1.0},
           "reference": {"U": -0.5, "V": 1.0, "z0": 0.2}, "weights": {"Q2": 1.0, "R": 1.0}}
    c = _by_id(check(doc))["rank-intervals"]
    assert c["margin"] == 0 and c["holds"]          # p = 2, q = 1: 3 + 2 = 5 unknowns, 5 intervals
    doc["gains"]["explore_time"] = 0.4
    assert not _by_id(check(doc))["rank-intervals"]["holds"]


def test_overflowing_gains_are_refused_by_name():
    with pytest.raises(InputError, match="gains.M_D"):
        check({"controller": "adaptive-impedance", "gains": {**ADAPTIVE, "M_D": 1e308}})
    with pytest.raises(InputError, match="gains.K"):
        huge = [[1.7e308, 1.7e308], [1.7e308, 1.7e308]]
        check({"controller": "adaptive-impedance", "gains": {**ADAPTIVE, "K": huge}})


def test_theorem2_region_check_finds_the_violation_next_to_the_origin():
    """(4.33) over the default region with the thesis's (4.46) gains: V1' > 0 at a state next to e = 0,
    the saturation's Delta z uncancelled inside the dead zone (docs/deviations.md)."""
    out = check({"controller": "saturated-kinematic", "gains": THESIS_4_46, "region": {}})
    c = _by_id(out)["region-4.33"]
    assert not c["holds"] and not out["holds"]
    state = out["region"]["state"]
    assert out["region"]["worst"] > out["rho"]                     # V1' > 0, not merely slower than -rho
    assert max(abs(state[k]) for k in ("e_x", "e_y", "e_theta")) < 1e-2


def test_theorem2_region_check_holds_where_the_proof_assumptions_hold():
    region = {"e": [0.05, 0.0, 0.0], "eta": 0.0, "v_r": [1e-4, 1e-4], "omega_r": [0.0, 0.0]}
    out = check({"controller": "saturated-kinematic", "gains": {**THESIS_4_46, "v_max": 20.0, "omega_max": 20.0},
                 "region": region})
    assert _by_id(out)["region-4.33"]["holds"], _by_id(out)["region-4.33"]


def test_a_region_table_for_a_controller_without_one_is_refused():
    with pytest.raises(InputError, match="region: region checks exist for .*, not for kanayama"):
        check({"controller": "kanayama", "gains": {}, "region": {}})


#: short region checks (256 samples, 2 searches), one per controller; the neural law with 20 nodes
FAST = {"samples": 256, "searches": 2}


@pytest.mark.parametrize("controller, gains, region, condition, holds", [
    ("adaptive-impedance", {}, FAST, "region-3.42", True),
    ("robust-dynamic", {}, FAST, "region-4.42", False),
    ("robust-dynamic", {}, {**FAST, "psi_hat": 0.0, "z": [0.3, 0.3]}, "region-4.42", True),
    ("blf-kinematic", {}, {**FAST, "e": [0.05, 0.0, 0.0], "eta": 0.0, "x": [0.0, 0.0], "y": [0.0, 0.0],
                           "v_r": [0.0, 0.0], "omega_r": [0.0, 0.0]}, "region-5.20", True),
    ("blf-kinematic", {}, FAST, "region-5.20", False),
    ("neural-dynamic", {"nodes": 20}, FAST, "region-5.57", False),
    ("neural-dynamic", {"nodes": 20, "floor": 0.0, "mu": 1e-12, "s_M": 0.0, "s_P": 0.0}, FAST, "region-5.57", True),
])
def test_region_checks_of_each_controller(controller, gains, region, condition, holds):
    """Each controller's region check runs on its loop and decides the check's status: the thesis's own
    gains fail Theorem 3 ((4.40)'s ||e_z||), Theorem 4 (next to e = 0) and Theorem 5 (ricl's guards on
    (5.40)); each holds where the proof's algebra is exact."""
    out = check({"controller": controller, "gains": gains, "region": region})
    c = _by_id(out)[condition]
    assert c["holds"] is holds and out["holds"] is (holds and all(
        x["holds"] for x in out["conditions"] if x["kind"] == "required" and x["id"] != condition)), c["detail"]
    assert set(out["region"]["state"]) and "a falsifier, not a proof" in c["detail"]


@pytest.mark.parametrize("controller, region, field", [
    ("robust-dynamic", {"z": [-1.0, 1.0]}, "region.z"),
    ("neural-dynamic", {"z": 1.0}, "region.z"),
    ("blf-kinematic", {"x": [1.0, 0.0]}, "region.x"),
    ("adaptive-impedance", {"samples": 100}, "region.samples"),
    ("neural-dynamic", {"colour": 1}, "region.colour"),
    ("saturated-kinematic", {"eta": 1e12}, "region.eta"),          # so wide that the states near 0 go unsampled
    ("adaptive-impedance", {"qd": 1000.0}, "region.qd"),
])
def test_a_bad_region_key_is_named(controller, region, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        check({"controller": controller, "gains": {}, "region": region})
