"""The numbers the thesis prints about its own results, beside ricl's for the same scenario.

These are for comparison only (docs/design.md, "Claims are data"): no claim
tests against them, and a difference is information, explained in ``docs/deviations.md`` (e.g. "2.3.1: the
printed learned models and the arm inner loop").  Each :class:`Printed` row quotes the thesis (with its
section) and computes ricl's value from the scenario's run and summary.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Printed:
    quantity: str
    thesis: str                                   # as printed
    where: str                                    # the section that prints it
    ricl: Callable[[object, dict], str]           # (run, summary) -> ricl's value, formatted


def _model(imp: dict) -> str:
    """f = -d x' - k x + c x_d, the printed form of (2.24)/(2.32) (ricl's signs: deviations, "the sign of f")."""
    d, k, c = (None if imp[key] is None else float(np.ravel(imp[key])[0])
               for key in ("damping", "stiffness", "feedforward"))
    coef = ([(-d, "x'")] if d is not None else []) + [(-k, "x"), (c, "x_d")]
    return "f = " + " ".join(("-" if a < 0 else "" if i == 0 else "+") + ("" if i == 0 else " ") + f"{abs(a):.3f}{s}"
                             for i, (a, s) in enumerate(coef))


def _gain_error(_, s: dict) -> str:
    K, K_lqr = np.asarray(s["K"], float), np.asarray(s["K_lqr"], float)
    return f"{np.linalg.norm(K - K_lqr):.2g}"


def _iterations(_, s: dict) -> str:
    return f"{s['iterations']}"


def _final_position(r, s: dict) -> str:
    off = r.problem.n if r.problem.mass else 0
    return f"{r.learned.x[-1, off]:.3f} m at t = {r.learned.t[-1]:.0f} s (the scenario's horizon)"


def _settled(V: list, tol: float = 0.01) -> int:
    """The first iterate (1-based) from which V stays within ``tol`` of its final value."""
    V = np.asarray(V, float)
    inside = np.abs(V - V[-1]) <= tol * abs(V[-1])
    k = len(V)
    while k > 0 and inside[k - 1]:
        k -= 1
    return k + 1


def _convergence(key: str) -> Callable[[object, dict], str]:
    return lambda r, s: (f"iterate {_settled(s[key])} of {len(s[key])} (V within 1 % of its final value from "
                         "there on)")


def _contact(r, s: dict) -> str:
    tr = r.traces[min(r.traces)]
    f = np.linalg.norm(tr.signals["f"], axis=1)
    hit = np.flatnonzero(f > 0)
    return f"t = {tr.t[hit[0]]:.1f} s (first trial)" if hit.size else "no contact in the first trial"


def _ch2(lqr: str, adp: str, iters: str, err: str, position: str | None = None) -> list[Printed]:
    rows = [Printed("optimal impedance model from known A, B (LQR)", lqr, "2.3",
                    lambda _, s: _model(s["impedance_lqr"])),
            Printed("impedance model learned by ADP", adp, "2.3", lambda _, s: _model(s["impedance"])),
            Printed("policy iterations until the stop rule", iters, "2.3", _iterations),
            Printed("final ||K_k - K*||", err, "2.3", _gain_error)]
    if position:
        rows.append(Printed("position the learned loop settles to", position, "2.3.2", _final_position))
    return rows


#: scenario -> the thesis's printed numbers about it
NUMBERS: dict[str, list[Printed]] = {
    "ch2-mds": _ch2("f = -0.99x' - 0.41x + 0.04x_d", "f = -0.98x' - 0.38x + 0.06x_d", "5", "about 0.05",
                    "about 0.25 m within 6 s"),
    "ch2-mds-q10": _ch2("f = -3.15x' - 0.41x + 0.02x_d", "f = -3.14x' - 0.42x + 0.04x_d", "5", "0.02",
                        "about 0.23 m within 10 s"),
    "ch2-mds-arm": [
        Printed("impedance model learned by ADP (the printed one came from the loop with the arm inside)",
                "f = -0.98x' - 0.38x + 0.06x_d", "2.3.2", lambda _, s: _model(s["impedance"])),
        Printed("policy iterations until the stop rule", "5", "2.3.2", _iterations),
        Printed("final ||K_k - K*||", "about 0.05", "2.3.2", _gain_error)],
    "ch2-ds": _ch2("f = -0.41x + 0.70x_d", "f = -0.40x + 0.92x_d", "4", "0.03"),
    "ch3-experiment": [
        Printed("iterations until trajectories and force converge", "about 14 (of 16)", "3.5.1",
                _convergence("V")),
        Printed("time the arm first touches the surface", "around t = 15 s", "3.5.1", _contact)],
    "mj-ch3-experiment": [
        Printed("iterations until trajectories and force converge", "about 14 (of 16)", "3.5.1",
                _convergence("V"))],
}


def rows(name: str, run, summary: dict) -> list[dict]:
    """The printed numbers of scenario ``name`` beside ricl's: [{quantity, thesis, where, ricl}]."""
    out = []
    for p in NUMBERS.get(name, []):
        try:
            mine = p.ricl(run, summary)
        except (KeyError, IndexError, AttributeError, ValueError) as e:   # a run that lacks the part (--set)
            mine = f"not available for this run ({type(e).__name__})"
        out.append({"quantity": p.quantity, "thesis": p.thesis, "where": p.where, "ricl": mine})
    return out
