"""Claims and verdicts (DESIGN.md, "Claims are data").

A :class:`Claim` names a lemma/theorem/property of the thesis, its equations, the
precondition under which it is asserted and a check that returns a *margin*: non-negative
when the asserted inequality holds (within the stated tolerance), negative when it does not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

VERDICTS = ("holds", "violated", "precondition-failed")


@dataclass
class Verdict:
    """The outcome of one claim on one run; ``numbers`` holds the quantities behind it."""

    id: str
    equations: str
    verdict: str
    margin: float | None
    detail: str
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"id": self.id, "equations": self.equations, "verdict": self.verdict,
                "margin": _finite(self.margin), "detail": self.detail,
                "numbers": {k: _finite(v) for k, v in self.numbers.items()}}


def _finite(v):
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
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
    """

    id: str
    equations: str
    statement: str
    tolerance: str
    check: Callable[[object], Check]
    precondition: Callable[[object], str | None] | None = None

    def evaluate(self, ctx) -> Verdict:
        if self.precondition is not None:
            why = self.precondition(ctx)
            if why:
                return Verdict(self.id, self.equations, "precondition-failed", None, why)
        c = self.check(ctx)
        verdict = "holds" if c.margin >= 0 else "violated"
        return Verdict(self.id, self.equations, verdict, float(c.margin), c.detail, dict(c.numbers))


def evaluate(claims: list[Claim], ctx) -> list[Verdict]:
    """Evaluate every claim on ``ctx``."""
    return [c.evaluate(ctx) for c in claims]
