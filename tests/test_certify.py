"""ricl.certify: interval branch and bound that proves g < 0 over a box minus a ball, a certificate file, and its
recheck by an evaluator (arb) that shares no code with the search.  Systems of known truth are certified, refuted
with a verified counterexample, or left undecided, and never certified when false; a tampered certificate fails the
recheck."""

from __future__ import annotations

import copy
import json

import casadi as ca
import numpy as np
import pytest

import ricl
from ricl.ocp.errors import InputError
from ricl.verify.certify import Unreadable, certify, check_document, read, recheck_file
from ricl.verify.certify.intervals import MeanValue
from ricl.verify.cli import main

X = ca.SX.sym("x", 2)


def _g(expr, x=X) -> ca.Function:
    return ca.Function("g", [x], [expr])


#: V' of a stable nonlinear system, negative outside the origin on the box: -|x|^2 + a cubic that |x| <= 1 dominates
STABLE = _g(-(X[0] ** 2 + X[1] ** 2) + 0.5 * X[0] ** 3 + 0.1 * X[0] * X[1] ** 2)


def test_a_true_inequality_is_certified_and_its_certificate_rechecks(tmp_path):
    c = certify(STABLE, [-1, -1], [1, 1], exclude=([0, 0], 0.05))
    assert c.status == "certified", c.summary()
    path = tmp_path / "stable.json"
    c.save(path)
    assert recheck_file(path).valid
    assert main(["certify", "--recheck", str(path)]) == 0
    doc = json.loads(path.read_text())
    assert doc["region"] == {"lower": [-1.0, -1.0], "upper": [1.0, 1.0]} and doc["exclude"]["radius"] == 0.05
    assert doc["arithmetic"]["recheck"].startswith("float intervals whose endpoints are computed with arb")
    assert ricl.certify is certify


@pytest.mark.parametrize("center", [(0.3141, -0.2718), (0.9, 0.9), (-0.0071, 0.5)])
def test_a_violation_on_a_disk_of_radius_1e_3_is_never_certified(center):
    """g = -1 + 1.5 exp(-|x - p|^2 / r^2), r = 1e-3: g > 0 only on a disk of radius about 0.64e-3 around p."""
    p = ca.DM(center)
    g = _g(-1 + 1.5 * ca.exp(-ca.sumsqr(X - p) / 1e-6))
    c = certify(g, [-1, -1], [1, 1], time_limit=20)
    assert c.status in ("counterexample", "undecided"), c.summary()
    if c.status == "counterexample":
        assert np.linalg.norm(c.counterexample - np.asarray(center)) < 1e-3
        assert c.value[0] > 0      # verified with arb, not only by the float evaluation


def test_an_inequality_that_fails_is_refuted_with_a_verified_state():
    g = _g(X[0] ** 2 - X[1] - 0.5)       # > 0 at (1, 0)
    c = certify(g, [-1, -1], [1, 1])
    assert c.status == "counterexample"
    assert float(g(c.counterexample)) >= 0 and c.value[0] >= 0


def test_a_bound_touching_zero_is_not_certified_strictly():
    """x^2 - 1 < 0 fails only at the corners x = +-1 (where it is 0): never certified as strict."""
    g = _g(X[0] ** 2 - 1 + 0 * X[1])
    assert certify(g, [-1, -1], [1, 1], time_limit=5, max_boxes=20_000).status != "certified"


def test_an_equilibrium_set_is_left_out_as_a_cylinder():
    """g = -x_0^2 vanishes on the whole line x_0 = 0: a centre entry None leaves x_1 out of the ball's distance."""
    g = _g(-X[0] ** 2 + 0 * X[1])
    assert certify(g, [-1, -1], [1, 1], exclude=([0.0, 0.0], 0.05), time_limit=5).status != "certified"
    c = certify(g, [-1, -1], [1, 1], exclude=([0.0, None], 0.05))
    assert c.status == "certified", c.summary()
    assert check_document(c.document()).valid


@pytest.fixture(scope="module")
def certificate():
    return certify(STABLE, [-1, -1], [1, 1], exclude=([0, 0], 0.05)).document()


def _tampered(doc, how):
    d = copy.deepcopy(doc)
    how(d)
    return d


TAMPERING = {
    "region enlarged beyond the boxes": lambda d: d["region"].update(upper=[1.1, 1.0]),
    "a box deleted": lambda d: d["boxes"].pop(7),
    "the ball shrunk below the boxes' hole": lambda d: d["exclude"].update(radius=0.01),
    "a box where g > 0 added with a false bound": lambda d: d["boxes"].append(
        {"lower": [-0.01, -0.01], "upper": [0.0, 0.0], "bound": -1.0, "form": "natural"}),
    "a bound lowered below what g reaches": lambda d: d["boxes"][3].update(bound=-10.0),
    "a bound that proves nothing": lambda d: d["boxes"][0].update(bound=0.5),
    "a mean-value box relabelled natural": lambda d: [b.update(form="natural") for b in d["boxes"]
                                                      if b["form"] == "mean-value"] and None,
    "g replaced by a function that is positive": lambda d: d["function"].update(
        serialized=_g(X[0] ** 2 + X[1] ** 2 + 1).serialize()),
}


@pytest.mark.parametrize("how", sorted(TAMPERING))
def test_a_tampered_certificate_fails_the_recheck(certificate, how, tmp_path):
    doc = _tampered(certificate, TAMPERING[how])
    assert doc != certificate, how   # (the certificate has mean-value boxes to relabel)
    assert not check_document(doc).valid, how
    path = tmp_path / "t.json"
    path.write_text(json.dumps(doc))
    assert main(["certify", "--recheck", str(path)]) == 1


def test_an_unreadable_certificate_exits_2(tmp_path, capsys):
    for text in ("{", "{}", json.dumps({"format": "ricl-certificate"}), "[1, 2]"):
        path = tmp_path / "u.json"
        path.write_text(text)
        with pytest.raises(Unreadable):
            read(path) if text != json.dumps({"format": "ricl-certificate"}) else check_document(read(path))
        assert main(["certify", "--recheck", str(path)]) == 2
    assert main(["certify", "--recheck", str(tmp_path / "missing.json")]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_an_unsound_search_bound_does_not_survive_the_recheck(monkeypatch):
    """A search whose exp is bounded too tightly (a planted fault in the float evaluator) proves a false
    inequality; the arb recheck rejects its boxes, so the result is not certified."""
    from ricl.verify.certify import intervals

    exact = intervals.OPS[ca.OP_EXP]
    monkeypatch.setitem(intervals.OPS, ca.OP_EXP, (1, lambda a: tuple(v - 0.2 for v in exact[1](a))))
    g = _g(ca.exp(X[0]) - 1.1 + 0 * X[1])        # > 0 for x_0 > log 1.1 = 0.095
    c = certify(g, [0.0, 0.0], [0.15, 1.0], time_limit=5)
    assert c.status != "certified", c.summary()


def test_an_unsupported_operation_is_refused_by_name():
    with pytest.raises(InputError, match="'erf'"):
        certify(_g(ca.erf(X[0]) + X[1]), [0, 0], [1, 1])
    with pytest.raises(InputError, match="one output"):
        certify(ca.Function("g", [X], [X[0], X[1]]), [0, 0], [1, 1])
    with pytest.raises(InputError, match="upper"):
        certify(STABLE, [1, 1], [0, 0])


@pytest.mark.parametrize("seed", range(4))
def test_the_search_enclosures_hold_every_sampled_value(seed):
    """Both forms' bounds contain g at random points of random boxes, for every operation the laws use."""
    rng = np.random.default_rng(seed)
    exprs = [X[0] * X[1] - ca.sin(X[0]) ** 2 + ca.exp(X[1]) / (2 + X[0] ** 2),
             ca.atan2(X[1], X[0] + 3) + ca.fabs(X[0] - X[1]) * ca.tanh(X[1]) + ca.atan(3 * X[1]),
             ca.fmin(X[0], X[1]) - ca.fmax(ca.cos(3 * X[0]), X[1] ** 3) + ca.if_else(X[0] < X[1], X[0] ** 2, -X[1]),
             ca.sqrt(X[0] ** 2 + X[1] ** 2) + ca.tan(0.3 * X[0]) + (1 + X[0] ** 2) ** -2 + ca.log(3 + X[1])
             + ca.sign(X[0]) * (4 + X[1]) ** 0.5]
    for e in exprs:
        f = _g(e)
        lo = rng.uniform(-2, 1, (500, 2))
        hi = lo + rng.uniform(0, 1, (500, 2)) ** 3
        L, H, _ = MeanValue(f).bounds(lo, hi)
        pts = lo[:, None, :] + (hi - lo)[:, None, :] * rng.uniform(0, 1, (500, 40, 2))
        v = np.asarray(f.map(500 * 40)(pts.reshape(-1, 2).T)).reshape(500, 40)
        assert np.all(v <= H[:, None]) and np.all(v >= L[:, None])


def test_ricl_check_certify_refutes_the_thesis_chapter4_gains(capsys, tmp_path):
    """The saturated-kinematic gains of 4.4: (4.33) over the default region fails at a state the recheck confirms."""
    rc = main(["check", "examples/gains/ch4-saturated-kinematic.toml", "--certify", "--certificates", str(tmp_path),
               "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    (c,) = out["certificates"]
    assert c["status"] == "counterexample" and c["exclude"]["radius"] > 0
    assert main(["certify", "--recheck", c["file"]]) == 0


def test_ricl_check_certify_says_undecided_for_theorem1_identity_in_its_time(capsys):
    rc = main(["check", "examples/gains/ch3-adaptive-impedance.toml", "--certify", "--set", "certify.time_limit=1",
               "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert [c["status"] for c in out["certificates"]] == ["undecided", "undecided"]
    assert "|W' + z'Kz| <=" in out["certificates"][0]["inequality"]


def test_the_recheck_enclosures_hold_every_sampled_value():
    """The second evaluator (arb endpoints) on the same operations: its bounds contain g at random points too."""
    from ricl.verify.certify.recheck import Graph

    rng = np.random.default_rng(7)
    e = (ca.sqrt(X[0] ** 2 + X[1] ** 2) + ca.tan(0.3 * X[0]) + (1 + X[0] ** 2) ** -2 + ca.log(3 + X[1])
         + ca.sign(X[0]) * (4 + X[1]) ** 0.5 + ca.atan2(X[1], X[0] + 3) - ca.sin(X[0]) * ca.cos(2 * X[1])
         + ca.fmax(ca.exp(X[1]), ca.tanh(X[0])) + ca.if_else(X[0] < X[1], X[0] ** 3, -X[1]))
    f = _g(e)
    graph = Graph(f)
    for _ in range(40):
        lo = rng.uniform(-2, 1, 2)
        hi = lo + rng.uniform(0, 1, 2) ** 3
        (b,) = graph(lo.tolist(), hi.tolist())
        v = np.asarray(f.map(50)(lo[:, None] + (hi - lo)[:, None] * rng.uniform(0, 1, (2, 50)))).ravel()
        assert np.all(v <= b[1]) and np.all(v >= b[0]), (lo, hi, b, v.min(), v.max())


def _filter(velocity):
    from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
    from ricl.ocp.proxemics import Human

    return UnicycleSafetyFilter([Human.make([3.0, 0.5], velocity, radius=1.2)], lookahead=0.1, gamma=1.0)


def test_the_filter_needs_no_relaxation_near_a_static_zone_and_must_relax_before_a_fast_one():
    """A static zone: u = 0 always meets h' + gamma h >= 0 with h >= 0, so the band is certified.  A zone walking
    at 0.05 m/s against a look-ahead point that turns at most l omega_max = 0.03 m/s sideways: at the boundary,
    heading along it, no command keeps up; the counterexample's pose makes the real filter relax."""
    from ricl.verify.certify.feasibility import best_command_margin, certify_band

    assert certify_band(_filter([0.0, 0.0]), (0.1, 0.3), time_limit=20).status == "certified"
    fast = _filter([-0.05, 0.0])
    c = certify_band(fast, (0.0, 0.5), time_limit=20)
    assert c.status == "counterexample" and c.value[0] > 0
    pose = np.asarray(best_command_margin(fast, 0)[3](c.counterexample)).ravel()
    r = fast.filter(pose, [0.3, 0.0], 0.0)
    assert r.status == "relaxed" and r.slack > 0, (r.status, r.slack)


def test_ricl_check_certify_on_a_cbf_filter_names_the_pose_where_it_must_relax(tmp_path, capsys):
    path = tmp_path / "cbf.toml"
    path.write_text('controller = "cbf-unicycle"\n[gains]\nhumans = [{center = [3.0, 0.5], velocity = [-0.05, 0.0], '
                    'radius = 1.2}]\n')
    assert main(["check", str(path), "--certify", "--json"]) == 0     # the gain conditions hold
    (c,) = json.loads(capsys.readouterr().out)["certificates"]
    assert c["status"] == "counterexample" and "the QP must relax" in c["detail"]


def test_ricl_check_certify_proves_the_falsifiers_counterexample_of_theorem3(capsys):
    """(4.40) as printed fails (4.42) where the falsifier's search ends: the certifier tries that state first and
    proves the sign in arb arithmetic."""
    rc = main(["check", "examples/gains/ch4-robust-dynamic.toml", "--certify", "--set", "certify.time_limit=5",
               "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    (c,) = out["certificates"]
    assert c["status"] == "counterexample" and set(c["counterexample"]) >= {"t", "theta", "e_x", "v", "omega"}


def test_a_candidate_counterexample_counts_only_where_it_is_proved():
    g = STABLE
    inside_ball, negative = [0.0, 0.01], [0.5, 0.5]
    c = certify(g, [-1, -1], [1, 1], exclude=([0, 0], 0.05), candidates=[inside_ball, negative, [3.0, 0.0]])
    assert c.status == "certified"
    bad = _g(X[0] ** 2 - X[1] - 0.5)
    c = certify(bad, [-1, -1], [1, 1], candidates=[[0.9, -0.2]])
    assert c.status == "counterexample" and c.counterexample.tolist() == [0.9, -0.2] and c.bounded == 0


def test_a_region_outside_a_zone_is_certified_as_a_minimum_with_the_zones_barrier():
    """Theorem 4's reformulation: min(f, g_zone - delta) <= 0 on the whole box is f <= 0 wherever the zone's barrier
    exceeds delta.  f > 0 only inside the zone (radius 0.3) is certified; f > 0 out to 0.35, beyond the shell, is
    refuted at a state outside the zone."""
    zone = (X[0] - 0.5) ** 2 + (X[1] - 0.5) ** 2 - 0.3**2
    delta = 0.01 * 0.3**2
    for leak, status in ((0.3, "certified"), (0.35, "counterexample")):
        f = leak**2 - (X[0] - 0.5) ** 2 - (X[1] - 0.5) ** 2
        c = certify(_g(ca.fmin(f, zone - delta)), [-1, -1], [1, 1], strict=False, time_limit=20)
        assert c.status == status, (leak, c.summary())
        if status == "counterexample":
            x = c.counterexample
            assert float(ca.Function("z", [X], [zone])(x)) > delta and float(ca.Function("f", [X], [f])(x)) > 0


def test_ricl_check_certify_refutes_theorem4_outside_the_zone(capsys, tmp_path):
    """The barrier-Lyapunov gains of 5.6: (5.20) over Theorem 4's region outside the zone fails at a state with the
    robot and the reference outside the zone's shell, proved in arb; the certificate rechecks."""
    from ricl.controllers import kinematic
    from ricl.ocp.proxemics import humans_from_tables
    from ricl.verify import config, region

    rc = main(["check", "examples/gains/ch5-blf-kinematic.toml", "--certify", "--certificates", str(tmp_path),
               "--set", "certify.time_limit=10", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    (c,) = out["certificates"]
    assert c["status"] == "counterexample" and "barrier g_k exceeds" in c["inequality"]
    assert main(["certify", "--recheck", c["file"]]) == 0
    g = config.load("examples/gains/ch5-blf-kinematic.toml")["gains"]   # the file's own gains and zone, anew
    kg = kinematic.SaturatedGains.from_table(g, g["v_max"], g["omega_max"])
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)["rho"]
    decay, z, inside, _ = region.theorem4_inequality(kg, rho, humans_from_tables(g["humans"]), None)
    x = [c["counterexample"][n] for n in region.THEOREM4_STATE]
    assert float(ca.Function("d", [z], [decay])(x)) > 0 and np.all(np.asarray(ca.Function("i", [z], [inside])(x)) > 0)


def test_ricl_check_certify_refutes_theorem5_on_its_slice(capsys, tmp_path):
    """The neural gains of 5.7: (5.57) on its weight-error slice fails at the falsifier's worst state, its sign
    proved in arb; the counterexample file rechecks, and the state is inside the slice's box."""
    rc = main(["check", "examples/gains/ch5-neural-dynamic.toml", "--certify", "--certificates", str(tmp_path),
               "--set", "certify.time_limit=10", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    (c,) = out["certificates"]
    assert c["status"] == "counterexample" and "(5.57)" in c["inequality"], c["detail"]
    assert main(["certify", "--recheck", c["file"]]) == 0
    x = c["counterexample"]
    assert all(lo <= x[n] <= hi for n, (lo, hi) in c["region"].items())
    K = sum(n.startswith("alpha_") for n in x)
    assert K >= 1 and all(abs(x[f"alpha_{k + 1}"]) <= 1 / np.sqrt(K) for k in range(K))


def _claim(certify_hook):
    """A region claim whose falsifier finds nothing (margin 1) and whose certifier gives ``certify_hook``'s entry."""
    from ricl.verify.claims import Check, Claim

    return Claim("t.region", "(0)", "g <= 0 over the box", "exact", lambda r: Check(1.0, "no violation found"),
                 certify=certify_hook)


def _entry(g, status_box):
    from ricl.verify import region

    c = certify(g, *status_box, strict=False, time_limit=10)
    return region.certificate_entry(c, ["x1", "x2"], "g <= 0")


def test_a_certified_counterexample_turns_a_falsifiers_hold_into_a_violation():
    """The falsifier misses a violation on a disk of radius 0.05 off its samples; the certifier proves one, and the
    claim says violated with -g at the counterexample; with no certify options the hook is not called."""
    bump = _g(0.05**2 - (X[0] - 0.3) ** 2 - (X[1] + 0.2) ** 2)
    claim = _claim(lambda r, options, worst: [_entry(bump, ([-1, -1], [1, 1]))])
    assert claim.evaluate(None).verdict == "holds" and not claim.evaluate(None).certificates
    v = claim.evaluate(None, certify={"time_limit": 10})
    assert v.verdict == "violated" and v.margin < 0 and "counterexample" in v.detail
    x = v.certificates[0]["counterexample"]
    assert (x["x1"] - 0.3) ** 2 + (x["x2"] + 0.2) ** 2 < 0.05**2
    held = _claim(lambda r, options, worst: [_entry(STABLE, ([0.1, 0.1], [1, 1]))]).evaluate(None, certify={})
    assert held.verdict == "holds" and held.as_dict()["certificates"][0]["status"] == "certified"
    assert "certificate" not in held.as_dict()["certificates"][0]   # the object stays out of the JSON


def test_the_ledger_counts_an_evaluation_as_certified_only_where_the_certifier_settled_it():
    from ricl.verify import ledger

    def entries(verdict, status):
        v = {"id": "ch4.theorem3-region", "kind": "thesis", "verdict": verdict, "margin": 0.0, "numbers": {},
             "certificates": [{"status": s} for s in status]}
        return [{"name": "ch4-tracking", "claims": [v], "parameters": {}}]

    def evidence(verdict, status):
        (st,) = [s for s in ledger.build(entries(verdict, status))[0] if s["id"] == "ch4.theorem3"]
        return st["evidence"]

    assert evidence("holds", ["certified"]) == "certified"
    assert evidence("holds", ["undecided"]) == "searched"
    assert evidence("holds", ["certified", "undecided"]) == "searched"
    assert evidence("violated", ["counterexample"]) == "certified"
    assert evidence("holds", []) == "searched"


def test_ricl_report_certify_writes_rechecked_certificates_beside_the_scenario(tmp_path):
    """ch5-kobuki's Theorem 4 region claim under ``ricl report --certify``: a proved counterexample, its file beside
    the scenario rechecked, the statement's evidence certified; without --certify nothing is certified."""
    out = tmp_path / "r"
    assert main(["report", "--only", "ch5-kobuki", "--out", str(out), "--certify", "5", "--workers", "1"]) == 0
    index = json.loads((out / "report.json").read_text())
    (v,) = [v for v in index["scenarios"][0]["claims"] if v["id"] == "ch5.theorem4-region"]
    (c,) = v["certificates"]
    assert v["verdict"] == "violated" and c["status"] == "counterexample"
    assert main(["certify", "--recheck", str(out / c["file"])]) == 0
    (st,) = [s for s in index["statements"] if s["id"] == "ch5.theorem4"]
    assert st["evidence"] == "certified"
    assert "certified: 1 statement;" in (out / "index.md").read_text()
    assert main(["report", "--certify", "0"]) == 2


def test_an_exact_zero_end_stays_in_sqrts_domain_in_the_recheck():
    """sqrt(x0^2 + x1^2) - 1.5 < 0 on [-1, 1]^2 (at most sqrt 2 - 1.5): the sum's lower end is exactly 0, which the
    recheck stepped one ulp below, out of sqrt's domain, and so refused the search's certificate."""
    for expr in (ca.sqrt(X[0] ** 2 + X[1] ** 2) - 1.5, ca.norm_2(X) - 1.5):
        c = certify(_g(expr), [-1, -1], [1, 1], time_limit=10)
        assert c.status == "certified" and c.rechecked.endswith("each bound holds (g < 0)"), c.summary()


def test_a_region_with_a_fixed_coordinate_is_covered_by_the_boxes_that_hold_it():
    """A region of zero volume (x0 = 1 fixed): certified where g < 0 on the segment, refuted where it is not, and
    the recheck's cover test finds a segment no box holds."""
    from ricl.verify.certify.recheck import uncovered

    ok = certify(_g(X[0] ** 2 + X[1] ** 2 - 2.5), [1, -1], [1, 1], time_limit=10)
    assert ok.status == "certified", ok.summary()
    assert certify(_g(X[0] ** 2 + X[1] ** 2 - 1.9), [1, -1], [1, 1], time_limit=10).status == "counterexample"
    boxes_lo, boxes_hi = np.array([[0.0, -1.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [2.0, 1.0]])
    assert uncovered([1.0, -1.0], [1.0, 1.0], boxes_lo, boxes_hi, None) is None
    gap = uncovered([1.0, -1.0], [1.0, 1.0], boxes_lo[:1] + [0.5, 0.0], boxes_hi[:1] + [0.5, 0.0], None)
    assert gap is not None
