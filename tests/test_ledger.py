"""The ledger of the thesis's statements (ricl.verify.ledger): each statement once, each claim in one statement,
each finding under one defect, and the verdicts read from the evaluations as stated."""

from __future__ import annotations

import pytest

from ricl.verify import ledger, scenarios
from ricl.verify.claims import Claim

#: consistency claims that are ricl's checks of its own ground truth, not statements of the thesis
NOT_STATEMENTS = {"ch2.riccati"}


def _claims() -> dict[str, set]:
    """{claim id: the kinds it can take} over every registered scenario's claims."""
    out: dict[str, set] = {}
    for name in scenarios.names():
        for c in scenarios.get(name)._mod().CLAIMS:
            assert isinstance(c, Claim)
            out.setdefault(c.id, set()).add(c.kind if isinstance(c.kind, str) else "decided by the run")
    return out


def test_each_statement_once_and_each_claim_in_one_statement():
    ids = [s.id for s in ledger.STATEMENTS]
    assert len(ids) == len(set(ids)), sorted({i for i in ids if ids.count(i) > 1})
    of = ledger.statement_of()   # raises where a claim sits in two statements
    claims = _claims()
    for cid, kinds in claims.items():
        if cid in NOT_STATEMENTS or not kinds & {"thesis", "consistency", "decided by the run"}:
            continue
        if cid.startswith(("ricl.", "cbf", "ch3-urdf.", "mj-ch3.identified")):
            continue   # ricl's own targets, whatever their kind on a run
        if "consistency" in kinds and cid not in of:
            pytest.fail(f"consistency claim {cid} is in no statement and not in NOT_STATEMENTS")
        assert cid in of, f"the thesis's claim {cid} is in no statement of the ledger"
    assert set(of) <= set(claims), sorted(set(of) - set(claims))


def test_each_finding_shows_one_defect_and_every_reference_resolves():
    shows = ledger.defect_of()
    findings = {cid for cid, kinds in _claims().items() if "finding" in kinds}
    assert findings <= set(shows), sorted(findings - set(shows))
    defects = {d.id for d in ledger.DEFECTS}
    assert len(defects) == len(ledger.DEFECTS)
    for s in ledger.STATEMENTS:
        assert s.root_cause is None or s.root_cause in defects, s.id
        assert set(s.claims.values()) <= set(ledger.EVIDENCE), s.id
        assert {c.claim for c in s.change} <= set(s.claims), s.id
        if "tested" in s.claims.values():
            tested = [c for c, e in s.claims.items() if e == "tested"]
            # a tested claim names the change that fails it, is violated on a run, or depends on a constant
            assert s.change or s.depends or s.root_cause or s.id == "ch4.alpha-trend", (s.id, tested)


def _entry(name: str, claims: list[dict], summary: dict | None = None) -> dict:
    return {"name": name, "claims": [{"numbers": {}, "margin": 0.0, "kind": "thesis", **c} for c in claims],
            "summary": summary or {}}


def test_verdicts_are_read_once_per_statement():
    entries = [
        _entry("a", [{"id": "ch4.theorem2-bound", "verdict": "violated"},
                     {"id": "ch4.theorem2-region", "verdict": "violated"},
                     {"id": "ch4.theorem2-attainable", "verdict": "violated", "kind": "finding"},
                     {"id": "ch4.robot-keepout", "verdict": "holds", "numbers": {"credited": False}},
                     {"id": "ch4.alpha-trend", "verdict": "violated"},
                     {"id": "ch4.alpha-trend-reference", "verdict": "holds"}]),
        _entry("b", [{"id": "ch4.theorem2-convergence", "verdict": "holds", "kind": "ricl"},
                     {"id": "ch4.velocity-limits", "verdict": "violated", "kind": "baseline"},
                     {"id": "ch4.robot-keepout", "verdict": "holds"}]),
        _entry("c", [{"id": "ch4.velocity-limits", "verdict": "holds"}]),
    ]
    st, causes = ledger.build(entries)
    by = {s["id"]: s for s in st}
    assert by["ch4.theorem2"]["verdict"] == "violated" and by["ch4.theorem2"]["root_cause"] == "4.30-least-squares"
    assert len(by["ch4.theorem2"]["evaluations"]) == 3   # the ricl-kind convergence is shown, not deciding
    assert by["ch4.velocity-limits"]["verdict"] == "holds"   # a baseline's violation is its expected result
    assert by["ch4.alpha-trend"]["verdict"] == "violated"   # the reference's reading beside does not decide
    assert by["ch4.robot-keepout"]["verdict"] == "holds"   # one credited hold, one uncredited
    assert "ch5.theorem4" not in by   # evaluated nowhere: not counted
    c = {d["id"]: d for d in causes}["4.30-least-squares"]
    assert c["explains"] == ["ch4.theorem2"] and c["findings"] == ["ch4.theorem2-attainable"]
    entries[1]["claims"][2]["numbers"] = {"credited": False}
    st, _ = ledger.build(entries)
    assert {s["id"]: s for s in st}["ch4.robot-keepout"]["verdict"] == "precondition-failed"   # no hold credited
    counts = ledger.counts(st)
    assert counts["total"] == len(st) == 4


def _sensitivity(rows):
    return {"algorithm1_reset_sensitivity": [{"threshold": t, "step": s, "resets": 1, "max_increase": inc,
                                              "gap": g} for t, s, inc, g in rows]}


def test_a_verdict_that_flips_with_ricls_reset_is_conditional():
    rows = [(1e-6, 0.01, 0.2, 0.5), (0.1, 0.01, -1e-4, 0.005), (0.1, 0.02, 1e-4, 0.001)]
    entries = [_entry("ch3-x", [{"id": "ch3.lemma1", "verdict": "holds"},
                                {"id": "ch3.gap", "verdict": "holds", "numbers": {"gap": 0.005}}], _sensitivity(rows))]
    by = {s["id"]: s for s in ledger.build(entries)[0]}
    lemma = by["ch3.lemma1"]
    assert lemma["verdict"] == "conditional" and lemma["verdict_as_run"] == "holds"
    values = {(v["value"]["threshold"], v["value"]["step"]): v["verdict"] for v in lemma["depends_on"][0]["values"]}
    assert values == {(1e-6, 0.01): "violated", (0.1, 0.01): "holds", (0.1, 0.02): "violated"}
    gap = by["ch3.gap"]   # holds at the 1 % of the run, fails at 0.5 %, and without a reset
    assert gap["verdict"] == "conditional"
    tol = {v["value"]: v["verdict"] for v in gap["depends_on"][1]["values"]}
    assert tol[0.01] == "holds" and tol[0.005] == "holds" and tol[0.05] == "holds"
    entries = [_entry("ch3-x", [{"id": "ch3.lemma1", "verdict": "holds"}],
                      _sensitivity([(0.1, 0.01, -1e-4, 0.005), (0.3, 0.01, -1e-4, 0.005)]))]
    assert ledger.build(entries)[0][0]["verdict"] == "holds"   # the same verdict over the whole range


CHANGES = [c for s in ledger.STATEMENTS for c in s.change]


@pytest.mark.parametrize("change", CHANGES, ids=[f"{c.claim}:{c.scenario}" for c in CHANGES])
def test_the_legitimate_change_fails_the_tested_claim(change):
    """Each statement's named change: the claim holds on the short run and is violated with the change."""
    sc = scenarios.get(change.scenario)

    def verdict(sets):
        by_key = {s.split("=", 1)[0]: s for s in sets}
        return {v.id: v for v in sc.claims(sc.run(sc.resolve(list(by_key.values()))), only=change.claim)}[change.claim]

    assert verdict(change.sets).verdict == "holds", verdict(change.sets).detail
    after = verdict((*change.sets, *change.change))
    assert after.verdict == "violated", after.detail


def test_theorem5_is_conditional_on_ricls_inverse_of_5_40():
    e = _entry("ch5-sim", [{"id": "ch5.theorem5-region", "verdict": "violated"},
                           {"id": "ch5.theorem5-region-exact", "verdict": "holds"},
                           {"id": "ch5.theorem5-V3", "verdict": "holds"}])
    e["parameters"] = {"neural": {"floor": 0.3, "mu": 1e-4}}
    st = {s["id"]: s for s in ledger.build([e])[0]}["ch5.theorem5"]
    assert st["verdict"] == "conditional" and st["verdict_as_run"] == "violated"
    assert [v["verdict"] for v in st["depends_on"][0]["values"]] == ["violated", "holds"]
    assert st["depends_on"][0]["chosen"] == {"floor": 0.3, "mu": 1e-4}
    e["claims"][1]["verdict"] = "violated"   # fails with the exact solve too: violated, whatever ricl chose
    assert {s["id"]: s for s in ledger.build([e])[0]}["ch5.theorem5"]["verdict"] == "violated"


# -- the readings the ledger rests on: each on the object the thesis's sentence is about ---------------------------
def _run(name: str, sets: list[str], only: str | None = None) -> dict:
    sc = scenarios.get(name)
    return {v.id: v for v in sc.claims(sc.run(sc.resolve(sets)), only=only)}


def test_the_alpha_trend_is_read_on_the_robot_and_fails_there():
    v = _run("ch4-keepout-alpha", [])
    assert v["ch4.alpha-trend"].verdict == "violated", v["ch4.alpha-trend"].detail
    assert "the robot" in v["ch4.alpha-trend"].detail
    assert v["ch4.alpha-trend-reference"].verdict == "holds"   # the reference's reading, beside it


def test_disabling_the_filter_fails_its_claims_instead_of_dropping_them():
    v = _run("cbf-keepout", ["filter.enabled=false"])
    assert {c: x.verdict for c, x in v.items()} == dict.fromkeys(
        ["cbf.keepout", "cbf.forward-invariance", "cbf.commands", "cbf.solver", "cbf.inactive", "cbf.velocity-limits"],
        "violated")
    assert "filter.enabled = false" in v["cbf.keepout"].detail
    assert not any(c.startswith("cbf-arm-urdf") for c in _run("ch3-7dof", ["trials=0", "horizon=0.5"]))


def test_a_broken_premise_of_theorem3_is_a_failed_precondition():
    v = _run("ch4-tracking", ["horizon=2", "gains.decay=0"])
    assert v["ch4.theorem3"].verdict == "precondition-failed" and "decay = 0" in v["ch4.theorem3"].detail
    assert v["ch4.theorem3-region"].verdict == "precondition-failed"
