"""The ledger of the thesis's statements (docs/design.md, "Claims are data"): each statement once, whatever
the number of runs and claims that evaluate it, with what its verdict rests on.

A claim (:mod:`ricl.verify.claims`) is one check on one run; the report evaluates some of them on many
scenarios, and some statements of the thesis through several claims (Theorem 2: its bound along the run,
its inequality over a region, its convergence).  Counting evaluations counts the same statement many
times, and counts identities as if they were evidence.  Here each :class:`Statement` names

- the claims that decide it, each with its :data:`EVIDENCE`: ``certified`` (a region claim whose inequality the
  certifier proved over the region, or whose violation it proved with a counterexample whose sign arb arithmetic
  confirms: ``ricl report --certify``; the claim's own evidence otherwise), ``tested`` (a legitimate change, named in
  :attr:`Statement.change` and run by the tests, makes it fail), ``searched`` (a falsifier over a region:
  no violation found in its samples and searches), ``fault-only`` (only a planted code fault fails it:
  evidence about ricl's code more than about the thesis), ``arithmetic`` (a closed-form evaluation of the
  printed gains: one number however many scenarios use them), ``by-construction`` (the law makes it so:
  a saturation bounds its output), ``identity`` (an algebraic identity of the model or the proof);
- the claims shown beside it that do not decide it (another reading of the same sentence);
- its ``root_cause``: the :class:`Defect` of the thesis's text it follows from, where it is violated;
- what it ``depends_on``: each constant of ricl's own that can flip it, with the verdict over the range
  the run evaluated (``conditional`` where the verdict flips within it).

Findings (claims of kind ``finding``) belong to the defects they show; they are not statements.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

EVIDENCE = ("certified", "tested", "searched", "fault-only", "arithmetic", "by-construction", "identity")
#: the evidence that is about the thesis (a check that can fail for a reason other than a code fault)
EVIDENCE_ABOUT_THE_THESIS = ("certified", "tested", "searched")
VERDICTS = ("holds", "violated", "conditional", "precondition-failed")


@dataclass(frozen=True)
class Change:
    """A legitimate change (a setting a user can make) that makes a claim fail: ``ricl verify scenario --set
    sets... --set change...`` violates ``claim`` where ``sets`` alone leave it holding."""

    claim: str
    what: str
    scenario: str
    sets: tuple = ()
    change: tuple = ()


@dataclass(frozen=True)
class Defect:
    """A defect of the thesis's text: where it is, what the text says against what the argument needs, what
    it breaks, and the findings (claim ids of kind ``finding``) that show it."""

    id: str
    equations: str
    text: str
    breaks: str
    findings: tuple = ()


@dataclass(frozen=True)
class Statement:
    """One statement of the thesis: ``claims`` {claim id: evidence} decide its verdict; ``beside`` are shown with
    it; ``change`` the legitimate changes that fail its tested claims; ``depends`` (scenario entries by name ->
    [dependency]) the constants of ricl's that can flip it."""

    id: str
    where: str
    text: str
    claims: dict
    beside: tuple = ()
    change: tuple = ()
    root_cause: str | None = None
    depends: Callable[[dict], list] | None = None
    note: str = ""


DEFECTS = [
    Defect("4.30-least-squares", "(4.30), (5.17)", "three equations in the two commands v_c, omega_c; ricl solves "
           "them by least squares, which inside the soft saturation (4.26)/(5.8) does not realise the decay the "
           "proofs of Theorems 2 and 4 assume", "Theorem 2 and Theorem 4 (bound, region, convergence) and the "
           "robot's keep-out that tracking was to give",
           ("ch4.theorem2-attainable", "ch5.theorem4-attainable")),
    Defect("eta-inert", "(4.27), (5.12)", "the auxiliary system eta never switches on where the saturation acts "
           "(eta(0) = 0 lies in its dead zone chi)", "what was to absorb the saturation: (4.30)/(5.17) meets it alone",
           ("ch4.auxiliary-active", "ch5.auxiliary-active")),
    Defect("4.34-printed", "(4.34), (5.21)", "the gain conditions as printed differ from those the proofs imply, "
           "(4.33) and (5.20)", "nothing: ricl evaluates the theorems under (4.33)/(5.20)",
           ("ch4.gains-4.34", "ch5.gains-5.21")),
    Defect("4.40-norm", "(4.40)-(4.41)", "the adaptation law prints ||e_z|| where the cancellation in (4.41) needs "
           "||e_z||^2", "nothing: Theorem 3 is evaluated in the form the proof needs; the printed form fails",
           ("ch4.theorem3-region-printed",)),
    Defect("3.20-to-zero", "(3.18), (3.20)", "V(theta^j+1) = (1 - g sigma) V(theta^j) drives V toward 0, not toward "
           "V* > 0: near theta* the step grows as the gradient vanishes", "Algorithm 1's convergence to theta*"),
    Defect("3.4-readings", "3.4.2-3.4.3", "the qualitative results hold for the equilibrium paths; read at the "
           "deepest point or time by time they do not", "nothing the chapter's statements need",
           ("ch3.trend-stiffness-deepest", "ch3.no-field-timed")),
    Defect("5.40-inverse", "(5.40), (5.48)-(5.57)", "the proof assumes that (5.40) realises U_hat = A_hat tau exactly "
           "and that the signs of (5.49)'s robust terms agree; neither (5.40) nor (5.52) ensures it off the run "
           "(ricl's guard on the inverse and delta_M's signs taken before delta_M break it too)",
           "Theorem 5's inequality (5.57) over a region"),
]


# -- what ricl chose that can flip a verdict -------------------------------------------------------------------
def _reset_rows(entries: dict) -> dict:
    """{scenario: Algorithm 1's runs under the sigma resets of ch3.RESET_GRID} from the chapter-3 summaries."""
    return {n: e["summary"]["algorithm1_reset_sensitivity"] for n, e in entries.items()
            if e.get("summary", {}).get("algorithm1_reset_sensitivity")}


def _tally(value, results: dict) -> dict:
    """A dependency's row: at ``value``, the scenarios where the statement holds and where it is violated
    (``results`` {scenario: True holds / False violated}), violated where any is."""
    violated = sorted(n for n, ok in results.items() if not ok)
    return {"value": value, "violated_on": violated, "holds_on": sorted(n for n, ok in results.items() if ok),
            "verdict": "violated" if violated else "holds"}


def _over_reset(judge) -> Callable[[dict], list]:
    """Algorithm 1's sigma reset (3.5.2 gives no numbers): the verdict of ``judge(row)`` (True holds, None not
    judged) over every (threshold, step) the run evaluated, violated where any scenario violates."""
    from ricl.controllers.reference_adaptation.algorithm1 import RESET_STEP, RESET_THRESHOLD

    def depends(entries: dict) -> list:
        rows = _reset_rows(entries)
        if not rows:
            return []
        results: dict = {}
        for name, sens in rows.items():
            for row in sens:
                ok = judge(row)
                at = results.setdefault((row["threshold"], row["step"]), {})
                if ok is not None:
                    at[name] = ok
        return [{"constant": "Algorithm 1's sigma reset (relative threshold, step x V(theta^0))",
                 "where": "3.5.2 (no numbers given)", "chosen": {"threshold": RESET_THRESHOLD,
                                                                 "step": RESET_STEP},
                 "values": [_tally({"threshold": th, "step": st}, r) for (th, st), r in results.items()]}]
    return depends


def _gap_tolerance(entries: dict) -> list:
    """The 1 % of ch3.gap is ricl's: the verdict at tolerances from 0.5 % to 5 %."""
    gaps = {n: v["numbers"]["gap"] for n, e in entries.items() for v in e["claims"]
            if v["id"] == "ch3.gap" and v["verdict"] != "precondition-failed"}
    if not gaps:
        return []
    values = [_tally(tol, {n: g <= tol for n, g in gaps.items()}) for tol in (0.005, 0.01, 0.02, 0.05)]
    return [{"constant": "the tolerance on (V - V*) / V*", "where": "ricl's (the thesis shows figures)",
             "chosen": 0.01, "values": values}]


def _theorem5_inverse(entries: dict) -> list:
    """ricl's guard on the inverse of (5.40) (floor, Tikhonov mu): (5.57) over the region as run, and with (5.40)
    solved exactly (``ch5.theorem5-region-exact``)."""
    from ricl.verify.parts.neural_region import EXACT_INVERSE

    guard, exact, chosen = {}, {}, None
    for n, e in entries.items():
        for v in e["claims"]:
            if v["verdict"] == "precondition-failed":
                continue
            if v["id"] == "ch5.theorem5-region":
                guard[n], chosen = v["verdict"] == "holds", {k: e["parameters"]["neural"][k] for k in EXACT_INVERSE}
            elif v["id"] == "ch5.theorem5-region-exact":
                exact[n] = v["verdict"] == "holds"
    if not (guard and exact):
        return []
    return [{"constant": "ricl's guard on the inverse of (5.40) (neural.floor, neural.mu)",
             "where": "ricl's (docs/deviations.md, \"(5.40): the estimate of M_1^-1 can be singular\")",
             "chosen": chosen, "values": [_tally(chosen, guard), _tally(dict(EXACT_INVERSE), exact)]}]


def _both(*fns) -> Callable[[dict], list]:
    return lambda entries: [d for f in fns for d in f(entries)]


def _lemma1_row(row: dict) -> bool | None:
    return None if row["max_increase"] is None else row["max_increase"] <= 0


STATEMENTS = [
    # -- chapter 2
    Statement("ch2.stabilising", "(2.9), Remark 5", "every policy-iteration iterate K_k stabilises the environment",
              {"ch2.stabilising": "fault-only"}),
    Statement("ch2.monotone", "(2.12)-(2.14)", "P_k is non-increasing (Kleinman's monotonicity)",
              {"ch2.monotone": "fault-only"}),
    Statement("ch2.convergence", "(2.12)-(2.14), (2.20)", "K_k converges to the LQR gain K* of (2.21)",
              {"ch2.convergence": "tested"},
              change=(Change("ch2.convergence", "a world step of 20 ms", "ch2-mds-plausible", ("horizon=4",),
                             ("adp.dt=0.02",)),)),
    Statement("ch2.kleinman", "(2.12)-(2.14)", "the iterates learned from data equal model-based Kleinman "
              "iterates from the same K0", {"ch2.kleinman": "tested"},
              change=(Change("ch2.kleinman", "a world step of 20 ms", "ch2-mds-plausible", ("horizon=4",),
                             ("adp.dt=0.02",)),)),
    Statement("ch2.optimal-cost", "(2.10), (2.22)", "xi0' P xi0 is the cost of the LQR loop",
              {"ch2.optimal-cost": "identity"}),
    Statement("ch2.arm-inner-lyapunov", "[86], (2.3)", "the Slotine-Li Lyapunov function is non-increasing",
              {"ch2.arm-inner-lyapunov": "identity"}),
    Statement("ch2.arm-almost-optimal", "2.3.2", "the arm realises the learned impedance almost exactly",
              {"ch2.arm-almost-optimal": "tested"},
              change=(Change("ch2.arm-almost-optimal", "an inner loop too weak to track", "ch2-mds-arm", (),
                             ("inner.Lambda_q=1.0", "inner.K_D=0.05")),)),
    # -- chapter 3
    Statement("ch3.properties", "Properties 1-3, (3.4)-(3.5)", "M_R is positive definite, 2C_R - M_R' skew, the "
              "dynamics linear in Psi", {"ch3.property1": "identity", "ch3.property2": "identity",
                                         "ch3.property3": "identity"}),
    Statement("ch3.theorem1", "(3.36)-(3.44), Theorem 1", "under (3.34)-(3.35) W is non-increasing, z is in L2 and "
              "Psi_hat bounded", {"ch3.theorem1-W": "identity", "ch3.theorem1-identity": "identity",
                                  "ch3.theorem1-L2": "identity", "ch3.theorem1-bounded": "identity",
                                  "ch3.theorem1-region": "identity"},
              note="W' = -z'Kz is the proof's algebra on the model the law is built from: the checks catch a "
                   "wrong law or model, not a wrong theorem"),
    Statement("ch3.lemma1", "(3.14), (3.20), Lemma 1", "V(theta^j) is non-increasing over Algorithm 1's iterates",
              {"ch3.lemma1": "tested", "mj-ch3.lemma1": "tested"}, depends=_over_reset(_lemma1_row),
              note="Algorithm 1 needs a sigma reset the thesis gives no numbers for; ricl's was chosen for this "
                   "statement's purpose, so the verdict is read over the resets each run evaluates"),
    Statement("ch3.gap", "(3.11), Algorithm 1", "Algorithm 1 converges to theta* (its final V within 1 % of V*)",
              {"ch3.gap": "tested"}, root_cause="3.20-to-zero",
              change=(Change("ch3.gap", "Algorithm 1 stopped after three trials", "ch3-ke110",
                             ("compare=[]", "ground_truth.grid=2"), ("trials=3",)),),
              depends=_both(_over_reset(lambda row: row["gap"] <= 0.01), _gap_tolerance),
              note="on ch3-ke300 it also depends on the inner-loop model (not varied here)"),
    Statement("ch3.trend-stiffness", "3.4.2", "the equilibrium paths move toward the field boundary as K_E grows",
              {"ch3.trend-stiffness": "fault-only"}),
    Statement("ch3.trend-Q", "3.4.3", "the equilibrium actual path moves toward the task path as Q grows",
              {"ch3.trend-Q": "fault-only"}),
    Statement("ch3.trend-R", "3.4.3", "the equilibrium paths move toward the field boundary as R grows",
              {"ch3.trend-R": "fault-only"}),
    Statement("ch3.no-field", "3.4.2", "with K_E = 0 the equilibrium reference and actual paths coincide with the "
              "task", {"ch3.no-field": "fault-only"}),
    # -- chapter 4
    Statement("ch4.properties", "Properties 4-6, (4.9), (4.21)-(4.22)", "the robot's M, C, G + F are bounded, M_1 "
              "positive definite, M_1' - 2C_1 skew; the Kanayama error obeys (4.22)",
              {"ch4.property4": "identity", "ch4.property5": "identity", "ch4.property6": "identity",
               "ch4.kanayama-dynamics": "identity"}),
    Statement("ch4.gains-4.33", "(4.33)", "the thesis's gains satisfy the conditions (4.33) for some sigma",
              {"ch4.gains-4.33": "arithmetic"}),
    Statement("ch4.velocity-limits", "(4.24), (4.26)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
              {"ch4.velocity-limits": "by-construction"}),
    Statement("ch4.theorem2", "(4.28)-(4.33), Theorem 2", "under (4.24)-(4.30) with (4.33), V1(t) <= V1(0) "
              "exp(-rho t) and e converges to 0", {"ch4.theorem2-bound": "tested", "ch4.theorem2-region": "searched",
                                                   "ch4.theorem2-convergence": "tested"},
              root_cause="4.30-least-squares"),
    Statement("ch4.theorem3", "(4.35)-(4.42), Theorem 3", "under (4.39)-(4.40), e_z converges to 0 with psi_hat "
              "bounded, since V2' <= -e_z'K e_z + eps(t)",
              {"ch4.theorem3": "tested", "ch4.theorem3-region": "searched"},
              change=(Change("ch4.theorem3", "a robust gain K too small to drive e_z to 0", "ch4-tracking",
                             ("horizon=10",), ("gains.K=0.001",)),),
              note="evaluated with ||e_z||^2 in (4.40), the form the proof needs; as printed it fails (finding of "
                   "4.40-norm)"),
    Statement("ch4.reference-keepout", "(4.14), (4.17)", "the social reference never enters the zone its field "
              "keeps it out of", {"ch4.reference-keepout": "by-construction"},
              note="the field (4.14) is a barrier: for any alpha > 0 no setting makes the reference enter"),
    Statement("ch4.robot-keepout", "4.4, Theorems 2-3", "the robot, tracking the social reference, keeps out of "
              "the zone", {"ch4.robot-keepout": "tested"}, root_cause="4.30-least-squares",
              note="a hold counts only where the robot stayed closer to its reference than the reference to the "
                   "zone; elsewhere it stayed out without tracking, which is no evidence for Theorems 2-3"),
    Statement("ch4.alpha-trend", "4.4, Fig. 4.11", "the robot deviates more from the desired trajectory if a "
              "larger alpha is selected", {"ch4.alpha-trend": "tested"}, beside=("ch4.alpha-trend-reference",),
              note="read on the robot, the sentence's object; the social reference's deviation, shown beside, "
                   "does grow with alpha"),
    Statement("ch4.follow-approach", "(4.15), 4.4 case 2", "following, the reference settles on the boundary of "
              "the zone it enters", {"ch4.follow-approach": "tested"},
              change=(Change("ch4.follow-approach", "a field too weak to pull the reference in", "ch4-follow",
                             ("horizon=30",), ("social.alpha=0.01",)),)),
    # -- chapter 5
    Statement("ch5.gains-5.20", "(5.20)", "the thesis's gains satisfy the conditions (5.20) for some sigma",
              {"ch5.gains-5.20": "arithmetic"}),
    Statement("ch5.velocity-limits", "(5.6), (5.8)", "|v_c| <= k_1 and |omega_c| <= k_2 at every step",
              {"ch5.velocity-limits": "by-construction"}),
    Statement("ch5.command-limits", "(5.6), (5.8)", "|z_c,i| <= beta k_a,i at every step",
              {"ch5.command-limits": "by-construction"}),
    Statement("ch5.theorem4", "(5.11)-(5.22), Theorem 4", "under (5.12)-(5.17) with (5.20), V1(t) <= V1(0) "
              "exp(-rho t)", {"ch5.theorem4-bound": "tested", "ch5.theorem4-region": "searched"},
              root_cause="4.30-least-squares"),
    Statement("ch5.theorem4-barrier", "(5.9), (5.23)-(5.26), Theorem 4", "the robot never reaches a zone, with a "
              "perfect inner loop and with the real one", {"ch5.theorem4-barrier": "fault-only",
                                                            "ch5.theorem4-barrier-dynamic": "fault-only"}),
    Statement("ch5.theorem5", "(5.28), (5.51)-(5.65), Theorem 5", "under (5.40)-(5.52), |z_i| < k_a,i, V3 stays "
              "bounded, since V3' <= -rho2 V3 + varsigma2", {"ch5.theorem5-velocity": "fault-only",
                                                             "ch5.theorem5-V3": "fault-only",
                                                             "ch5.theorem5-region": "searched"},
              beside=("ch5.theorem5-region-exact",), root_cause="5.40-inverse", depends=_theorem5_inverse,
              note="the inequality over a region fails with ricl's guard on the inverse of (5.40) and holds with "
                   "(5.40) solved exactly (docs/deviations.md, \"(5.57) over a region\")"),
]


def statement_of() -> dict[str, Statement]:
    """{claim id: the statement it decides or is shown beside}."""
    out = {}
    for s in STATEMENTS:
        for cid in (*s.claims, *s.beside):
            if cid in out:
                raise ValueError(f"claim {cid} belongs to statements {out[cid].id} and {s.id}")
            out[cid] = s
    return out


def defect_of() -> dict[str, Defect]:
    """{finding claim id: the defect it shows}."""
    return {cid: d for d in DEFECTS for cid in d.findings}


def _verdict(evals: list[dict]) -> str | None:
    """The statement's verdict over its deciding evaluations: violated where any is; precondition-failed where
    none gave a verdict; holds where some hold and none is violated; None where nothing was evaluated."""
    if not evals:
        return None
    verdicts = {e["verdict"] for e in evals if e.get("credited", True)}
    if "violated" in verdicts:
        return "violated"
    return "holds" if "holds" in verdicts else "precondition-failed"


def _certified(v: dict) -> bool:
    """Whether the certifier settled the claim evaluation ``v``: every inequality certified where it holds, a
    proved counterexample where it is violated."""
    status = {c["status"] for c in v.get("certificates", ())}
    return (v["verdict"] == "holds" and status == {"certified"}) or (v["verdict"] == "violated"
                                                                     and "counterexample" in status)


def _evidence(st: Statement, evals: list[dict]) -> str:
    """The strongest evidence among the claims that gave a verdict (or, with none, among all of them); a claim
    evaluation the certifier settled (:func:`_certified`) counts as ``certified``."""
    given = [("certified" if e.get("certified") else st.claims[e["claim"]]) for e in evals
             if e["verdict"] != "precondition-failed"] or list(st.claims.values())
    return min(given, key=EVIDENCE.index)


def build(entries: list[dict]) -> tuple[list[dict], list[dict]]:
    """(statements, root causes) of the report's scenario ``entries``: each statement evaluated, once, with its
    verdict, evidence, per-scenario results, root cause and dependencies; each defect with the statements it
    explains and its findings."""
    by_name = {e["name"]: e for e in entries}
    of, shows = statement_of(), defect_of()
    evals: dict[str, list] = {s.id: [] for s in STATEMENTS}
    found: dict[str, list] = {d.id: [] for d in DEFECTS}
    for e in entries:
        for v in e["claims"]:
            st = of.get(v["id"])
            if st is not None:
                role = "decides" if v["id"] in st.claims and v["kind"] in ("thesis", "consistency") else "beside"
                row = {"scenario": e["name"], "claim": v["id"], "kind": v["kind"], "role": role,
                       "verdict": v["verdict"], "margin": v["margin"]}
                if v["numbers"].get("credited") is False and v["verdict"] == "holds":
                    row["credited"] = False
                if _certified(v):
                    row["certified"] = True
                evals[st.id].append(row)
            elif v["kind"] == "finding" and v["id"] in shows:
                found[shows[v["id"]].id].append({"scenario": e["name"], "claim": v["id"], "verdict": v["verdict"],
                                                 "margin": v["margin"]})
    statements = []
    for st in STATEMENTS:
        deciding = [r for r in evals[st.id] if r["role"] == "decides"]
        verdict = _verdict(deciding)
        if verdict is None:
            continue
        depends = st.depends(by_name) if st.depends else []
        at = {v["verdict"] for d in depends for v in d["values"]}
        shown = "conditional" if {"holds", "violated"} <= at else verdict
        statements.append({
            "id": st.id, "where": st.where, "statement": st.text, "verdict": shown, "verdict_as_run": verdict,
            "evidence": _evidence(st, deciding), "claims": dict(st.claims), "beside": list(st.beside),
            "evaluations": evals[st.id], "root_cause": st.root_cause if shown in ("violated", "conditional") else None,
            "depends_on": depends,
            "changes": [{"claim": c.claim, "what": c.what, "command": _command(c)} for c in st.change],
            "note": st.note})
    causes = []
    for d in DEFECTS:
        explains = [s["id"] for s in statements if s["root_cause"] == d.id]
        shown_by = found[d.id]
        causes.append({"id": d.id, "equations": d.equations, "text": d.text, "breaks": d.breaks,
                       "explains": explains, "findings": sorted({r["claim"] for r in shown_by}),
                       "shown": any(r["verdict"] == "violated" for r in shown_by) or bool(explains),
                       "evaluations": shown_by})
    return statements, causes


def _command(c: Change) -> str:
    return " ".join(["ricl verify", c.scenario, *(f"--set {s}" for s in (*c.sets, *c.change))])


def counts(statements: list[dict]) -> dict:
    """{"about_the_thesis": {verdict: n}, "not_evidence": {verdict: n}, "total": n}: statements whose evidence can
    fail for a reason other than a code fault, and the rest (fault-only, arithmetic, by construction, identities)."""
    out = {"about_the_thesis": dict.fromkeys(VERDICTS, 0), "not_evidence": dict.fromkeys(VERDICTS, 0),
           "total": len(statements)}
    for s in statements:
        side = "about_the_thesis" if s["evidence"] in EVIDENCE_ABOUT_THE_THESIS or s["verdict"] != "holds" \
            else "not_evidence"
        out[side][s["verdict"]] += 1
    return out
