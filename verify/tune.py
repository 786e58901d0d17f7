"""From a gain file that fails ``ricl check`` to the nearest gains that pass it (``ricl tune``, :func:`tune`).

The conditions are the gain check's own (:func:`ricl.verify.gain_check.check`): every ``required`` condition it
evaluates for the controller, each with its margin (> 0, or >= 0, where it holds).  Nothing is typed again here.
The unknowns are the gains the file gives, less the limits and zones of the task (:data:`FIXED`) and those the user
keeps (``keep``): a scalar gain is changed itself, a matrix gain by one factor on the whole matrix.  "Nearest" is in
relative change per gain, sum_k ((x_k - x0_k) / s_k)^2 with s_k = |x0_k| (the default's magnitude where x0_k = 0),
so no gain's unit decides.  Each failing margin must reach a hundredth of its own violation's size above zero
(``target``), each passing margin must stay above that much of its own size: a file that passes by 1e-12 would not
be what a control engineer asks for.

The margins are piecewise smooth in the gains (a least eigenvalue, a product bound, the sigma interval of
(4.33)/(5.20)), so the search is COBYLA (scipy, derivative-free, constraints by linear models) on the check's
margins, started from the given gains; its result is then checked by ``check`` itself, and where it does not pass,
the step it took is lengthened until it does (or the result says it could not).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from ricl.controllers import factory
from ricl.ocp.errors import InputError
from ricl.verify import gain_check

#: gains that describe the task and the plant (limits, zones, the arm, the networks' structure), never tuned
FIXED = frozenset({"v_max", "omega_max", "humans", "k_a", "beta", "arm", "x_home", "psi_hat0", "psi_hat0_scale",
                   "seed", "nodes", "low", "high", "floor", "mu", "learner", "theta0", "trials", "lookahead",
                   "n_humans", "reverse", "W"})


@dataclass
class Tuned:
    """What :func:`tune` did: ``doc`` the tuned document, ``changes`` [(gain, old, new)], ``before`` and ``after``
    the gain check's results, ``passes`` whether ``after`` holds, ``message`` one line saying so or why not."""

    doc: dict
    changes: list = field(default_factory=list)
    before: dict = field(default_factory=dict)
    after: dict = field(default_factory=dict)
    passes: bool = False
    message: str = ""


def _required(out: dict, findings: bool = False) -> list[dict]:
    """The conditions a tuned file must pass: the required ones, and with ``findings`` those about the printed
    form too."""
    return [c for c in out["conditions"] if c["kind"] == "required" or (findings and c["kind"] == "finding")]


def _unknowns(doc: dict, keep) -> list[str]:
    gains = doc.get("gains", {})
    names = []
    for k, v in gains.items():
        if k in FIXED or k in keep:
            continue
        a = np.asarray(v, dtype=object)
        if a.size and all(isinstance(x, int | float) and not isinstance(x, bool) for x in a.ravel()):
            names.append(k)
    return names


def _slots(doc: dict, keep, defaults: dict) -> tuple[list, list, np.ndarray, list]:
    """The unknowns: a scalar gain itself, each entry of a vector gain, each diagonal entry of a diagonal matrix
    gain, a full matrix gain by one factor.  Returns (slots (gain, kind, index), their given values, their scales
    (|value|, else the default's magnitude, else 1), the gains' names)."""
    names = _unknowns(doc, keep)
    slots, x0, scales = [], [], []
    for k in names:
        v = doc["gains"][k]
        a = np.asarray(v, float)
        d = defaults.get(k)
        typical = abs(float(np.asarray(d, float).ravel()[0])) if d is not None and np.size(d) else 1.0
        entries = ([("scalar", None, float(a))] if a.ndim == 0 else [("entry", i, float(x)) for i, x in enumerate(a)]
                   if a.ndim == 1 else [("diag", i, float(a[i, i])) for i in range(a.shape[0])]
                   if a.ndim == 2 and a.shape[0] == a.shape[1] and not np.any(a - np.diag(np.diag(a)))
                   else [("matrix", None, v)])
        for kind, i, value in entries:
            slots.append((k, kind, i))
            x0.append(value)
            scales.append(1.0 if kind == "matrix" else (abs(value) if value != 0 else (typical or 1.0)))
    return slots, x0, np.array(scales), names


def _apply(doc: dict, slots: list, x0: list, scales: np.ndarray, y: np.ndarray, log: bool = False) -> dict:
    """The document with each unknown moved: a value to x0 + s y (``log``: x0 exp(y)), a whole matrix to
    x0 (1 + y) (``log``: x0 exp(y))."""
    out = copy.deepcopy(doc)
    for (k, kind, i), v0, s, yk in zip(slots, x0, scales, y, strict=True):
        factor = math.exp(min(yk, 700.0)) if log else None
        if kind == "matrix":
            out["gains"][k] = (np.asarray(v0, float) * (factor if log else 1.0 + yk)).tolist()
            continue
        value = float(v0 * factor if log else v0 + s * yk)
        if kind == "scalar":
            out["gains"][k] = value
        else:
            g = np.array(out["gains"][k], float)
            if kind == "entry":
                g[i] = value
            else:
                g[i, i] = value
            out["gains"][k] = g.tolist()
    return out


#: the conditions that are convex in the logarithms of the gains, each with why: there the nearest point in
#: log-gains is a convex program, which the local solver finds as the global one
CONVEX = {"-positive-definite": "a least eigenvalue of a gain scaled as a whole, linear in its logarithm",
          "-positive": "a positive gain", "gains-4.33": "a product bound of (4.33), linear in log L1, L2, L3",
          "gains-4.34": "a product bound of (4.34)", "gains-5.20": "a product bound of (5.20)",
          "gains-5.21": "a product bound of (5.21)", "factorisation": "C_D^2 >= 4 M_D G_D per mode (3.26), linear in "
                                                                      "the logarithms"}


def _convex(cid: str) -> str | None:
    return next((why for key, why in CONVEX.items() if cid == key or (key.startswith("-") and cid.endswith(key))),
                None)


def _checked(doc: dict, ids: list[str]) -> tuple[np.ndarray, dict | None]:
    """The check's result of ``doc`` and the margins of the conditions ``ids`` (-1e6 where one is missing, or all
    where the gains are refused outright: the result is then None)."""
    try:
        out = gain_check.check(doc, build=False)
    except InputError:
        return np.full(len(ids), -1e6), None
    by_id = {c["id"]: c["margin"] for c in out["conditions"]}
    return np.array([-1e6 if by_id.get(i) is None else by_id[i] for i in ids], float), out


def _margins(doc: dict, ids: list[str]) -> np.ndarray:
    return _checked(doc, ids)[0]


#: what ``maximise`` may ask for: the decay rate of (4.33)/(5.20), or the smallest margin (each relative to its own
#: size at the given gains)
MAXIMISE = ("rho", "margin")


def _request(doc, keep) -> set[str]:
    """The checks every tuning makes of its caller's arguments first: a document that is a table, ``keep`` a
    collection of gain names (a bare string is refused, not read letter by letter)."""
    if not isinstance(doc, dict):
        raise InputError("doc", f"must be a gain document (a dict: controller, gains, ...), got {type(doc).__name__}")
    if isinstance(keep, str | bytes) or not all(isinstance(k, str) for k in keep):
        raise InputError("--keep", f"a list of gain names, e.g. ['M_D'], got {keep!r:.60}")
    return set(keep)


def tune(doc: dict, keep=(), target: float = 0.01, maximise: str | None = None, within: float | None = None,
         findings: bool = False) -> Tuned:
    """The nearest gains to ``doc``'s that pass every required condition of ``ricl check`` (see the module
    docstring); or, with ``maximise``, the gains within ``within`` of the given ones (relative change per gain)
    that pass and make ``maximise`` largest.

    Parameters
    ----------
    doc : dict
        A gain document (what a gain file holds: ``controller``, ``gains``, ``state``, ...).
    keep : iterable of str, optional
        Gains not to change (besides :data:`FIXED`).
    target : float, optional
        The margin asked of each condition, as a fraction of its own size (a failing one's violation, a passing
        one's margin).
    maximise : {"rho", "margin"}, optional
        "rho": the decay rate rho of (4.33)/(5.20) (the kinematic laws); "margin": the smallest of the required
        margins, each divided by its size at the given gains.
    within : float, optional
        With ``maximise``: the largest relative change of any gain (default 0.5, i.e. 50 %).
    findings : bool, optional
        Also pass the conditions the check reports as findings about the thesis's printed form ((4.34) as printed):
        what the thesis's gains would have needed to meet its own text.
    """
    return _tune(doc, keep, target, maximise, within, findings, linear=False)


def _tune(doc: dict, keep, target: float, maximise: str | None, within: float | None, findings: bool,
          linear: bool) -> Tuned:
    """:func:`tune`; ``linear``: move the gains by plain changes even where the conditions are convex in their
    logarithms (the fallback when the search in log-gains stalls)."""

    from scipy.optimize import minimize

    from ricl.ocp import validate

    keep = _request(doc, keep)
    if not validate.positive("target", target) <= 100:
        raise InputError("target", f"the margin asked of each condition, a fraction of its size in (0, 100]; got "
                                   f"{target!r}")
    if not isinstance(findings, bool):
        raise InputError("findings", f"must be true or false, got {findings!r:.40}")
    given = doc.get("gains", {})
    unknown = sorted(keep - set(given))
    if unknown:
        raise InputError("--keep", f"{unknown[0]} is not a gain of this file; its gains: {', '.join(given)}")
    if maximise is not None and maximise not in MAXIMISE:
        raise InputError("--maximise", f"must be one of {', '.join(MAXIMISE)}; got {maximise!r}")
    if within is not None and not (isinstance(within, int | float) and 0 < within < 100):
        raise InputError("--within", f"must be a relative change in (0, 100) (0.5 is 50 %); got {within!r}")
    before = gain_check.check(doc)
    if maximise == "rho" and before.get("rho") is None:
        raise InputError("--maximise", f"rho is the decay rate of (4.33)/(5.20): the kinematic laws have it, "
                                       f"{doc['controller']} does not (--maximise margin works for every controller)")
    required = _required(before, findings)
    if maximise is None and all(c["holds"] for c in required):
        return Tuned(copy.deepcopy(doc), [], before, before, True, "every condition already holds: nothing to change")
    slots, x0, scales, names = _slots(doc, keep, factory.parameters(doc["controller"]))
    if not slots:
        return Tuned(copy.deepcopy(doc), [], before, before, all(c["holds"] for c in required),
                     "no gain is free to change (every gain is a limit, a zone or kept)")
    all_ids = [c["id"] for c in required]
    memo: dict = {}
    log = False   # decided below, once it is known which conditions the gains move

    def evaluate(y) -> tuple[np.ndarray, dict | None]:
        key = tuple(np.round(np.asarray(y, float), 15))
        if key not in memo:
            memo[key] = _checked(_apply(doc, slots, x0, scales, np.asarray(y, float), log), all_ids)
        return memo[key]

    # a failing condition no gain moves (a start inside a zone, a limit) is not the tuner's: it is said, and the
    # gains are tuned for the others
    base = evaluate(np.zeros(len(slots)))[0]
    moved = np.zeros(len(required), bool)
    for i in range(len(slots)):
        for f in (0.7, 1.3):
            y = np.zeros(len(slots))
            y[i] = math.log(f) if log else f - 1.0
            moved |= np.abs(evaluate(y)[0] - base) > 1e-12
    positive = all(isinstance(v, list) or v > 0 for v in x0)
    log = (maximise is None and positive and not linear
           and all(_convex(c["id"]) for c, m in zip(required, moved, strict=True) if m))
    memo.clear()
    stuck = [c for c, m in zip(required, moved, strict=True) if not m and not c["holds"]]
    keep_rows = np.array([bool(m or c["holds"]) for c, m in zip(required, moved, strict=True)])
    required = [c for c, k in zip(required, keep_rows, strict=True) if k]
    ids = [c["id"] for c in required]
    m0 = np.array([c["margin"] if c["margin"] is not None else -1.0 for c in required], float)
    # the size of a failing margin: its violation, or (where the violation is 0 or tiny, a gain of 0) the margin
    # at the controller's default gains, the check's own number for what a working gain gives
    defaults = factory.parameters(doc["controller"])
    ref = _margins({**doc, "gains": {**given, **{k: defaults[k] for k in names if defaults.get(k) is not None}}}, ids)
    ref = np.where(np.isfinite(ref) & (ref > 0), ref, 0.0)
    tau = np.where(m0 < 0, target * np.maximum(np.abs(m0), ref),
                   np.minimum(target * np.abs(m0), np.abs(m0)))
    tau = np.where(m0 == 0, target * ref, tau)
    tau = np.maximum(tau, 1e-9)
    size = np.maximum(np.abs(m0), 1e-9)

    def constraints(y):
        return evaluate(y)[0][keep_rows] - tau

    n = len(slots)
    cons = [{"type": "ineq", "fun": lambda v: constraints(v[:n])}]
    start = np.zeros(n)
    if maximise is None:
        objective = lambda v: float(np.asarray(v) @ np.asarray(v))  # noqa: E731
    else:
        bound = 0.5 if within is None else float(within)
        cons.append({"type": "ineq", "fun": lambda v: bound - np.abs(np.asarray(v[:n]))})
        if maximise == "rho":
            def objective(v):
                out = evaluate(v)[1]
                return -float(out["rho"]) if out is not None and out.get("rho") is not None else 1e6
        else:   # max min_j m_j / size_j as max s subject to m_j / size_j >= s (s the last unknown)
            start = np.r_[start, float(np.min(base[keep_rows] / size))]
            objective = lambda v: -float(v[n])  # noqa: E731
            cons.append({"type": "ineq", "fun": lambda v: evaluate(v[:n])[0][keep_rows] / size - v[n]})
    res = minimize(objective, start, method="COBYLA", constraints=cons,
                   options={"maxiter": 2000, "rhobeg": 0.25 if maximise else 0.5})
    for rhobeg in (1.0, 0.1):   # COBYLA's linear models can stall far from the feasible set: restart from its point
        if maximise is not None or np.all(constraints(res.x[:n]) >= 0):
            break
        res = minimize(objective, res.x, method="COBYLA", constraints=cons, options={"maxiter": 4000,
                                                                                      "rhobeg": rhobeg})
    if maximise is None and not np.all(constraints(res.x[:n]) >= 0):
        # still short: first any gains that pass (the largest worst margin, each relative to its size, capped at
        # its target), then the nearest from there
        scale_c = np.maximum(tau, 1e-12)
        worst = lambda v: float(np.min(constraints(v[:n]) / scale_c))  # noqa: E731
        feas = minimize(lambda v: -v[n], np.r_[res.x[:n], worst(res.x)], method="COBYLA",
                        constraints=[{"type": "ineq", "fun": lambda v: constraints(v[:n]) / scale_c - v[n]},
                                     {"type": "ineq", "fun": lambda v: 1.0 - v[n]}],
                        options={"maxiter": 4000, "rhobeg": 0.5})
        if np.all(constraints(feas.x[:n]) >= 0):
            res = minimize(objective, feas.x[:n], method="COBYLA", constraints=cons,
                           options={"maxiter": 4000, "rhobeg": 0.1})
            if not np.all(constraints(res.x[:n]) >= 0):
                res.x = feas.x[:n]
    y = np.asarray(res.x, float)[:n]
    if maximise is not None:
        y = np.clip(y, -bound, bound)
    new = _apply(doc, slots, x0, scales, y, log)
    for stretch in (1.0, 1.05, 1.2, 1.5, 2.0, 3.0) if maximise is None else (1.0,):   # a step that falls just
        trial = _apply(doc, slots, x0, scales, stretch * y, log)                     # short is lengthened
        if np.all(constraints(stretch * y) >= -1e-12 * (1 + np.abs(tau))):
            new, y = trial, stretch * y
            break
    new = _rounded(doc, new, names, lambda d: np.all(_margins(d, ids) > 0))
    if not np.all(_margins(new, ids) > 0):   # nothing passes: the closest point reached, shown to 6 digits
        new = copy.deepcopy(new)
        for k in names:
            new["gains"][k] = _round(new["gains"][k], 6)
    after = gain_check.check(new)
    passes = all(c["holds"] for c in _required(after, findings))
    changes = [(k, given[k], new["gains"][k]) for k in names if new["gains"][k] != given[k]]
    worst = max(abs(math.expm1(v) if log else v) for v in y) if len(y) else 0.0
    how = ("; the conditions the gains move are convex in the gains' logarithms (" + "; ".join(sorted(
           {_convex(c["id"]) for c in required if _convex(c["id"])})) + "), so this is the nearest point in "
           "log-gains, not only a local one") if log else \
        ("; solved as a nonlinear program (COBYLA on the check's margins): a local result" if maximise is None
         else "")
    if stuck:
        tuned_rest = all(c["holds"] for c in _required(after, findings) if c["id"] in ids)
        message = (f"{', '.join(c['id'] for c in stuck)} fail(s) and no gain changes it: {stuck[0]['detail']}; the "
                   f"start, a limit or a zone decides it. " + ("The other conditions hold with the gains below"
                                                               if tuned_rest else "The others still fail too"))
    elif passes and maximise == "rho":
        message = (f"rho raised from {before['rho']:.4g} to {after['rho']:.4g} 1/s, each gain within "
                   f"{100 * bound:.3g} % of the given one (the largest change {100 * worst:.3g} %)")
    elif passes and maximise == "margin":
        m_after = np.array([{c['id']: c['margin'] for c in _required(after, findings)}[i] for i in ids], float)
        message = (f"the smallest margin relative to its size at the given gains: {np.min(m0 / size):.3g} -> "
                   f"{np.min(m_after / size):.3g}, each gain within {100 * bound:.3g} %")
    elif passes:
        message = (f"{len(changes)} gain(s) changed, the largest by {100 * worst:.3g} %: every required condition "
                   f"now holds{' (and every finding about the printed form)' if findings else ''}{how}")
    else:
        if log:   # the solver stalled in log-gains (a convex set, but not a concave margin): try plain changes
            again = _tune(doc, keep, target, maximise, within, findings, linear=True)
            if again.passes:
                return again
        failing = [c["id"] for c in _required(after, findings) if not c["holds"]]
        message = (f"no gains found that pass: {', '.join(failing)} still fail(s) wherever the search went (COBYLA, "
                   f"a local search from the given gains: {res.message}); the gains are left as they were")
        new, changes, after = copy.deepcopy(doc), [], before
    return Tuned(new, changes, before, after, passes, message)


_NEAREST: dict = {}


def nearest_passing(doc: dict) -> dict:
    """What the report shows beside a gain check that fails a condition (required, or a finding about the printed
    form): the nearest gains that pass every one (:func:`tune` with ``findings``), as {passes, message, changes};
    computed once per document in a process."""
    import json

    key = json.dumps(doc, sort_keys=True, default=str)
    if key not in _NEAREST:
        t = tune(doc, findings=True)
        _NEAREST[key] = {"passes": t.passes, "message": t.message,
                         "changes": [{"gain": k, "from": old, "to": new} for k, old, new in t.changes]}
    return copy.deepcopy(_NEAREST[key])


def nearest_line(controller: str, nearest: dict) -> str:
    """One line for a report: :func:`nearest_passing`'s gains, from -> to, or why none pass."""
    moves = ", ".join(f"{c['gain']} {c['from']} → {c['to']}" for c in nearest["changes"])
    return (f"Nearest gains of {controller} that pass every condition, the findings too (ricl tune): "
            f"{moves or 'none changed'} ({nearest['message']}).")


def tune_region(doc: dict, keep=(), within: float | None = None, time_limit: float = 240.0,
                certify: bool = False) -> Tuned:
    """The gains within ``within`` (default 50 %) of the given ones that pass the pointwise conditions and make the
    region inequality (``ricl check --region``: Theorems 1-5 by controller) hold over the largest fraction of the
    region's error box, found by COBYLA on the falsifier's result (each evaluation a region search with a quarter of
    the samples and one local search, then the final gains checked with the document's own settings), within
    ``time_limit`` seconds.  Where no gains tried make it hold, the message says so with the closest result and the
    falsifier's worst state there: a search over gains, not a proof that none exist.  With ``certify``, the final
    gains' inequality is also put to :func:`ricl.verify.certify.certify` (``ricl check --certify``) and its answer
    (certified, counterexample or undecided) joins the message."""
    import time

    from scipy.optimize import minimize

    keep = _request(doc, keep)
    if doc.get("controller") not in gain_check.REGIONS:
        raise InputError("--region", f"region inequalities exist for {', '.join(gain_check.REGIONS)}, not for "
                                     f"{doc.get('controller')}")
    full = {**copy.deepcopy(doc), "region": dict(doc.get("region") or {})}
    quick = copy.deepcopy(full)
    quick["region"].setdefault("samples", 1024)
    quick["region"].setdefault("searches", 1)
    bound = 0.5 if within is None else float(within)
    given = doc.get("gains", {})
    slots, x0, scales, names = _slots(doc, keep, factory.parameters(doc["controller"]))
    before = gain_check.check(full)
    pointwise = [c["id"] for c in _required(before) if not c["id"].startswith("region-")]
    t0, tried = time.perf_counter(), []

    class _Stop(Exception):
        pass

    def score(y):
        if time.perf_counter() - t0 > time_limit:
            raise _Stop
        d = _apply(quick, slots, x0, scales, np.asarray(y, float))
        try:
            out = gain_check.check(d, build=False)
        except InputError:
            return -1.0, -1e6, None
        reg = [c for c in _required(out) if c["id"].startswith("region-")][0]
        fraction = out.get("region", {}).get("largest_fraction") or 0.0
        point = min([c["margin"] for c in _required(out) if c["id"] in pointwise] or [1.0])
        tried.append((fraction, reg["margin"], point, np.asarray(y, float).copy()))
        return fraction, reg["margin"], point

    def objective(y):
        f, m, p = score(y)
        return -(f + 1e-3 * np.tanh(m)) + (0.0 if p > 0 else 10.0 - min(p, 0.0))

    try:
        minimize(objective, np.zeros(len(slots)), method="COBYLA", options={"maxiter": 60, "rhobeg": bound / 2},
                 constraints=[{"type": "ineq", "fun": lambda v: bound - np.abs(np.asarray(v))}])
    except _Stop:
        pass
    # the quick searches rank the gain sets; the best few are searched again with the document's own settings
    feasible = sorted([t for t in tried if t[2] > 0] or tried, key=lambda t: (t[0], t[1]), reverse=True)
    best_full, new = (-1.0, -math.inf), full
    for t in feasible[:3]:
        cand = _rounded(doc, _apply(full, slots, x0, scales, np.clip(t[3], -bound, bound)), names, lambda d: True)
        out = gain_check.check(cand, build=False)
        reg = [c for c in _required(out) if c["id"].startswith("region-")][0]
        score_full = (out.get("region", {}).get("largest_fraction") or 0.0, reg["margin"])
        if score_full > best_full and (score_full[0] > 0 or score_full[1] >= 0):
            best_full, new = score_full, cand
    after = gain_check.check(new)
    reg_after = [c for c in _required(after) if c["id"].startswith("region-")][0]
    passes = all(c["holds"] for c in _required(after))
    changes = [(k, given[k], new["gains"][k]) for k in names if new["gains"][k] != given[k]]
    seconds = time.perf_counter() - t0
    if passes:
        message = (f"{reg_after['id']} holds over the whole region with the gains below ({len(tried)} gain sets "
                   f"searched in {seconds:.0f} s)")
    else:
        state = after.get("region", {}).get("state", {})
        where = ", ".join(f"{k} = {v:.3g}" for k, v in list(state.items())[:6]) or "none (no decay rate to search)"
        frac = max(best_full[0], 0.0)
        near = max((abs(v) for k, v in state.items() if k.startswith(("e_", "eta_"))), default=None)
        message = (f"no gains within {100 * bound:.3g} % of these made {reg_after['id']} hold over the region "
                   f"({len(tried)} gain sets searched in {seconds:.0f} s: a search over gains, not a proof that none "
                   f"exist); the largest fraction of the error box without a violation found: {frac:.3g}"
                   + (f"; it fails within {near:.2g} of e = 0, at {where}" if near is not None else f"; at {where}"))
    if certify:
        proved = gain_check.check({**new, "certify": dict(doc.get("certify") or {})}).get("certificates", [])
        message += "; certify: " + "; ".join(f"{c['status']} ({c['inequality']})" for c in proved)
        after["certificates"] = [{k: v for k, v in c.items() if k != "certificate"} for c in proved]
    return Tuned(new, changes, before, after, passes, message)


def _round(v, digits: int):
    if isinstance(v, list):
        return [_round(x, digits) for x in v]
    return float(f"{v:.{digits}g}") if v != 0 and math.isfinite(v) else v


def _rounded(doc: dict, new: dict, names: list[str], passes) -> dict:
    """``new`` with each changed gain rounded to the fewest significant digits (3 to 12) that still pass."""
    for digits in (3, 4, 5, 6, 8, 10, 12):
        trial = copy.deepcopy(new)
        for k in names:
            if trial["gains"][k] != doc["gains"][k]:
                trial["gains"][k] = _round(trial["gains"][k], digits)
        if passes(trial):
            return trial
    return new


def write(path_in, path_out, tuned: Tuned, force: bool = False) -> None:
    """The input file with its tuned gains (comments, order and the other tables kept), written to ``path_out``
    whole (a temporary file renamed over it); an existing ``path_out`` only with ``force``."""
    from pathlib import Path

    import tomlkit

    from ricl.ocp.files import replaced

    path_in, path_out = Path(path_in), Path(path_out)
    if path_out.exists() and not force:
        raise InputError("--out", f"{path_out} exists; give another path or --force to replace it")
    if path_out.resolve() == path_in.resolve() and not force:
        raise InputError("--out", "would replace the input file; give another path (or --force)")
    if path_in.suffix == ".json":
        import json

        text = json.dumps(tuned.doc, indent=1) + "\n"
    else:
        toml = tomlkit.parse(path_in.read_text(encoding="utf-8"))
        for k, _, v in tuned.changes:
            toml["gains"][k] = v
        text = tomlkit.dumps(toml)
    with replaced(path_out) as fh:
        fh.write(text)
