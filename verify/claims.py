"""Claims and verdicts (docs/design.md, "Claims are data").

A :class:`Claim` names a lemma/theorem/property of the thesis, its equations, the
precondition under which it is asserted and a check that returns a *margin*: non-negative
when the asserted inequality holds (within the stated tolerance), negative when it does not.

Each claim says what kind of result it is (:data:`KINDS`):

- ``thesis``: a statement the thesis makes (a property, lemma, theorem, a stated trend);
- ``finding``: a defect of the thesis's text (a typo, an infeasible bound);
- ``ricl``: a target of ricl's own (a learner within 1 % of V*, a filter keeping a zone);
- ``baseline``: a comparison run whose "violation" is the expected result (an unconstrained law);
- ``consistency``: an identity of ricl's own model (catches bugs; no evidence about the thesis).

A claim whose ``applies`` says it cannot apply to a run (a theorem about a law the run does not use)
is not evaluated there at all; a precondition that fails on a run it applies to is reported.  A claim that
``judges`` a part of the run (``filter.enabled``) fails, rather than vanish, where a run turns off what the
scenario has on by default: disabling what a claim judges shows nothing the claim asserts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

VERDICTS = ("holds", "violated", "precondition-failed")
KINDS = ("thesis", "finding", "ricl", "baseline", "consistency")


@dataclass
class Verdict:
    """The outcome of one claim on one run; ``numbers`` holds the quantities behind it."""

    id: str
    equations: str
    verdict: str
    margin: float | None
    detail: str
    numbers: dict = field(default_factory=dict)
    kind: str = "thesis"
    statement: str = ""   # what the claim asserts, in words (its :attr:`Claim.statement`)
    #: with ``certify`` (:meth:`Claim.evaluate`): the certifier's entries (:func:`ricl.verify.region.certified`),
    #: each with its :class:`ricl.verify.certify.Certificate` under "certificate"
    certificates: list = field(default_factory=list)

    def as_dict(self) -> dict:
        out = {"id": self.id, "equations": self.equations, "kind": self.kind, "statement": self.statement,
               "verdict": self.verdict, "margin": _finite(self.margin), "detail": self.detail,
               "numbers": {k: _finite(v) for k, v in self.numbers.items()}}
        if self.certificates:
            out["certificates"] = [{k: v for k, v in c.items() if k != "certificate"} for c in self.certificates]
        return out


def _finite(v):
    """A plain Python value; a non-finite float stays one (JSON output spells it "nan", "inf", "-inf")."""
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


@dataclass(frozen=True)
class Check:
    """What a claim's check returns: margin (>= 0 holds), a one-line detail, the numbers."""

    margin: float
    detail: str
    numbers: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Claim:
    """A checkable statement of the thesis.

    id : stable identifier (``ch2.convergence``).  equations : the thesis's numbers.
    statement : what is asserted, in words.  tolerance : the stated tolerance, in words.
    precondition : ``ctx -> str | None``; a string says why the precondition fails.
    check : ``ctx -> Check``.
    kind : one of :data:`KINDS`, or ``ctx -> kind`` where the run decides (a thesis statement
        evaluated on an unconstrained baseline is a ``baseline``).
    applies : ``ctx -> bool``; False: the claim says nothing about this run, which does not list it.
    strict : the asserted inequality is strict (x > 0, a strict increase): it fails at margin 0.
    judges : the dotted boolean key of the run's ``cfg`` that turns on the part the claim judges (the safety
        filter's ``filter.enabled``); with it off the claim applies only where the scenario has it off too
        (:func:`evaluate`).
    law : the claim is about the thesis's law itself (its gains, its Lyapunov function, its theorem): on a run
        driven by a user's controller (``ctx.controller``, :meth:`ricl.verify.scenarios.Scenario.run`) its
        precondition fails, saying so.
    certify : ``(ctx, options, worst) -> [entry]``: the inequality a region claim searches, put to the certifier
        (:func:`ricl.verify.region.certified`; ``worst`` the falsifier's worst state by name) when the run asks
        for it (``ricl report --certify``); a counterexample it proves turns a "holds" into "violated".
    """

    id: str
    equations: str
    statement: str
    tolerance: str
    check: Callable[[object], Check]
    precondition: Callable[[object], str | None] | None = None
    kind: str | Callable[[object], str] = "thesis"
    applies: Callable[[object], bool] | None = None
    strict: bool = False
    judges: str | None = None
    law: bool = False
    certify: Callable[[object, dict, dict], list] | None = None

    def kind_of(self, ctx) -> str:
        kind = self.kind(ctx) if callable(self.kind) else self.kind
        if kind not in KINDS:
            raise ValueError(f"claim {self.id}: kind {kind!r} is not one of {', '.join(KINDS)}")
        return kind

    def evaluate(self, ctx, certify: dict | None = None) -> Verdict:
        """The verdict on ``ctx``; with ``certify`` (the certifier's options, :data:`ricl.verify.region.CERTIFY`)
        and a :attr:`certify` hook, the region inequality is also put to the certifier."""
        kind = self.kind_of(ctx)
        user = getattr(ctx, "controller", None)
        if self.law and user:
            return Verdict(self.id, self.equations, "precondition-failed", None, f"about the thesis's law; this run "
                           f"is driven by {user}", kind=kind, statement=self.statement)
        if self.precondition is not None:
            why = self.precondition(ctx)
            if why:
                return Verdict(self.id, self.equations, "precondition-failed", None, why, kind=kind,
                               statement=self.statement)
        c = self.check(ctx)
        verdict = "holds" if (c.margin > 0 if self.strict else c.margin >= 0) else "violated"
        margin, detail, entries = float(c.margin), c.detail, []
        if certify is not None and self.certify is not None:
            entries = self.certify(ctx, certify, {k[3:]: v for k, v in c.numbers.items() if k.startswith("at_")})
            detail += "; certify: " + "; ".join(e["detail"] for e in entries)
            refuted = [e["certificate"] for e in entries if e["status"] == "counterexample"]
            if refuted and verdict == "holds":   # the falsifier missed what the certifier proves
                verdict, margin = "violated", -float(refuted[0].value[0])
                detail += " (the margin is then -g at the counterexample, the lower end of its arb enclosure)"
        return Verdict(self.id, self.equations, verdict, margin, detail, dict(c.numbers), kind, self.statement,
                       entries)


def _switch(cfg, key: str):
    for part in key.split("."):
        cfg = cfg[part]
    return cfg


def evaluate(claims: list[Claim], ctx, defaults: dict | None = None, certify: dict | None = None) -> list[Verdict]:
    """Evaluate every claim that applies to ``ctx`` (``certify``: :meth:`Claim.evaluate`).  A claim that
    :attr:`Claim.judges` a part the run (``ctx.cfg``) turns off is violated where ``defaults`` (the scenario's
    parameters) have that part on, and not listed where they have it off as well."""
    out = []
    for c in claims:
        if c.judges is not None and not (value := _switch(ctx.cfg, c.judges)):
            if defaults is not None and _switch(defaults, c.judges):
                shown = str(value).lower() if isinstance(value, bool) else value
                out.append(Verdict(c.id, c.equations, "violated", float("-inf"), f"{c.judges} = {shown} turns off "
                                   "the part this claim judges: the run shows nothing the claim asserts",
                                   kind=c.kind_of(ctx), statement=c.statement))
            continue
        if c.applies is None or c.applies(ctx):
            out.append(c.evaluate(ctx, certify))
    return out


def counts(verdicts: list[dict]) -> dict[str, dict[str, int]]:
    """{kind: {verdict: number}} over verdict dicts; a finding counts once per claim id (where it
    applies), whatever the number of runs that show it."""
    out = {k: dict.fromkeys(VERDICTS, 0) for k in KINDS}
    seen = set()
    for v in verdicts:
        if v["kind"] == "finding":
            if v["id"] in seen:
                continue
            seen.add(v["id"])
        out[v["kind"]][v["verdict"]] += 1
    return out


def failing(verdict: dict) -> bool:
    """A verdict that is a failure of what it checks: a violated thesis statement, ricl target or
    consistency identity (a baseline's violation is its expected result, a finding is a defect of
    the text)."""
    return verdict["verdict"] == "violated" and verdict["kind"] in ("thesis", "ricl", "consistency")
