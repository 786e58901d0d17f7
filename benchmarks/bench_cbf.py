"""Safety-filter speed figures (medians over >= 1000 calls): ``python benchmarks/bench_cbf.py``.

Issue 26, item 3 (rows in ``results/filter.json``): ``filter()`` on the active calls against OSQP's
compiled update + solve of the same QP (the solver path) and against the closed-form projection (the
floor); the inactive calls against the rows and the check alone; and the build of a 1000-human
filter (its rows mapped over the crowd) against a 10-human one.  Issue 42, item 3: the QP path, every
active call through OSQP (the closed form switched off: ``projection = False``), with 1, 10 and 1000 zones
(cbf-crowd's ``crowd(1000)`` for 10 s), against OSQP's update + solve of the rows the filter keeps, and
against that plus the rows' evaluation; its label says how many active calls need OSQP with the closed
form on.

Targets (issue 6): one call, everything included (Lie derivatives, QP update, solve), with 1 zone
+ velocity box <= 100 us and with 10 zones <= 200 us; the same filter on CVXPY (the peer
baseline, needs ``pip install cvxpy``) measured beside it, ricl >= 20x faster.  Also shown: a
bare warm-started OSQP solve of the same QP and the closed-form projection for one constraint
(the floor).

The calls replay the states, times and nominal commands of the closed loops of cbf-keepout
(1 zone) and cbf-crowd (10 zones), in order (so warm starts are those of a real run); the
"active" figures use only the steps where the nominal command was unsafe (a QP is solved).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny dense algebra is steadier on one BLAS thread

import json
import statistics
import tempfile
import time

import numpy as np
import timing

from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
from ricl.verify import scenarios, schema
from ricl.verify.parts.filter_loop import crowd

CALLS = 2000


def _replay(name: str, horizon: float, humans: list | None = None):
    sc = scenarios.get(name)
    cfg = sc.resolve([f"horizon={horizon}"])
    if humans is not None:
        cfg = schema.plain(cfg)
        cfg["humans"] = humans
    r = sc.run(cfg)
    tr = r.trace
    n = tr.u.shape[0]
    active = tr.signals["filter_status"] != 0
    return r, tr.x[:n], tr.t[:n], tr.signals["u_nom"], active


def _time_filter(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    out = []
    for x, t, z in zip(X, T, Z, strict=True):
        t0 = time.perf_counter()
        f.filter(x, z, t)
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _bare_osqp(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    """update + solve only, with A, b computed beforehand."""
    rows = [f.qp.constraints(x, t, f.parameters(t)) for x, t in zip(X, T, strict=True)]
    qp, W = f.qp._qp(f.qp.k), f.qp.W
    out = []
    for (_, A, b), z in zip(rows, Z, strict=True):
        q = -2 * W @ z
        t0 = time.perf_counter()
        qp.solve(A, b, q)
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _bare_kept(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    """OSQP's update + solve of the rows the filter keeps (those some command of the box breaks), with A, b computed
    and pruned beforehand, on the QP objects of the filter ``f`` (its warm starts, a filter of its own)."""
    qp, out = f.qp, []
    for x, t, z in zip(X, T, Z, strict=True):
        _, A, b = qp.constraints(x, t, f.parameters(t))
        keep = np.flatnonzero(np.minimum(A * qp.u_min, A * qp.u_max).sum(axis=1) < b)
        Ar, br, q, solver = A[keep], b[keep], -2 * qp.W @ z, qp._qp(keep.size)
        t0 = time.perf_counter()
        solver.solve(Ar, br, q)
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _rows_and_kept(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    """The rows' evaluation (the filter's compiled call) and OSQP's update + solve of the rows the filter keeps
    (pruned beforehand), per call: the work no filter of these rows can skip."""
    qp, out = f.qp, []
    for x, t, z in zip(X, T, Z, strict=True):
        p = f.parameters(t)
        _, A, b = qp.constraints(x, t, p)
        keep = np.flatnonzero(np.minimum(A * qp.u_min, A * qp.u_max).sum(axis=1) < b)
        Ar, br, q, solver = A[keep], b[keep], -2 * qp.W @ z, qp._qp(keep.size)
        t0 = time.perf_counter()
        qp._rows(np.concatenate([x, (t,), p, z]))
        solver.solve(Ar, br, q)
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _closed_form(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    """The projection onto one half-space in the W-norm (box ignored): the floor."""
    rows = [f.qp.constraints(x, t, f.parameters(t)) for x, t in zip(X, T, strict=True)]
    Wi = np.linalg.inv(f.qp.W)
    w0, w1 = Wi[0, 0], Wi[1, 1]
    out = []
    for (_, A, b), z in zip(rows, Z, strict=True):
        a0, a1, bb, z0, z1 = float(A[0, 0]), float(A[0, 1]), float(b[0]), float(z[0]), float(z[1])
        t0 = time.perf_counter()
        gap = bb - a0 * z0 - a1 * z1
        if gap > 0:
            lam = gap / (a0 * a0 * w0 + a1 * a1 * w1)
            z0, z1 = z0 + lam * w0 * a0, z1 + lam * w1 * a1
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _cvxpy(f: UnicycleSafetyFilter, X, T, Z) -> list[float] | None:
    """The same QP (same Lie derivatives, same box and weight), built once with CVXPY parameters
    and solved by OSQP through CVXPY at each call."""
    try:
        import cvxpy as cp
    except ImportError:
        return None
    k, m = f.qp.k, f.qp.m
    u, A, b, un = cp.Variable(m), cp.Parameter((k, m)), cp.Parameter(k), cp.Parameter(m)
    Wh = np.linalg.cholesky(f.qp.W).T
    prob = cp.Problem(cp.Minimize(cp.sum_squares(Wh @ (u - un))),
                      [A @ u >= b, u >= f.qp.u_min, u <= f.qp.u_max])
    out = []
    for x, t, z in zip(X, T, Z, strict=True):
        t0 = time.perf_counter()
        _, Av, bv = f.qp.constraints(x, t, f.parameters(t))
        A.value, b.value, un.value = Av, bv, z
        prob.solve(solver=cp.OSQP, warm_start=True, eps_abs=1e-9, eps_rel=1e-9, polish=True)
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _inactive_floor(f: UnicycleSafetyFilter, X, T, Z) -> list[float]:
    """The rows and the inactive test alone (A z >= b and the box), per call."""
    qp, out = f.qp, []
    for x, t, z in zip(X, T, Z, strict=True):
        t0 = time.perf_counter()
        _, A, b = qp.constraints(x, t, f.parameters(t))
        bool((A @ z >= b).all() and (z >= qp.u_min).all() and (z <= qp.u_max).all())
        out.append((time.perf_counter() - t0) * 1e6)
    return out


def _crowd_build(n: int) -> float:
    """Seconds to build an n-human filter with an empty compiled-code cache."""
    from ricl.ocp.proxemics import Human

    rng = np.random.default_rng(0)
    humans = [Human.make(rng.uniform(-20, 20, 2), rng.uniform(-0.05, 0.05, 2), 1.0, 0.5) for _ in range(n)]
    old = os.environ.get("RICL_CACHE_DIR")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["RICL_CACHE_DIR"] = tmp
        try:
            t0 = time.perf_counter()
            UnicycleSafetyFilter(humans)
            return time.perf_counter() - t0
        finally:
            os.environ.pop("RICL_CACHE_DIR") if old is None else os.environ.__setitem__("RICL_CACHE_DIR", old)


def filter_rows() -> list[dict]:
    """Issue 26 item 3's comparisons, from the replayed closed loops."""
    out = []
    for name, horizon, humans in (("cbf-keepout", 40.0, None), ("cbf-crowd", 60.0, None),
                                  ("cbf-crowd", 10.0, crowd(1000))):
        r, X, T, Z, active = _replay(name, horizon, humans)
        f = UnicycleSafetyFilter(r.humans, v_max=r.cfg["v_max"], omega_max=r.cfg["omega_max"],
                                 lookahead=r.cfg["filter"]["lookahead"], gamma=r.cfg["filter"]["gamma"])
        ia, ii = np.flatnonzero(active)[:CALLS], np.flatnonzero(~active)[:CALLS]
        what = f"{name} ({len(r.humans)} zones)"
        ricl, bare, floor = [], [], []
        for _ in range(3 if len(r.humans) <= 10 else 0):   # alternating, so that load falls on all alike; the
            ricl += _time_filter(f, X[ia], T[ia], Z[ia])       # whole QP of 1000 rows takes ms, and is left out
            bare += _bare_osqp(f, X[ia], T[ia], Z[ia])
            if len(r.humans) == 1:
                floor += _closed_form(f, X[ia], T[ia], Z[ia])
        if bare:
            out.append(timing.row("3", f"filter() active, {what}", [s * 1e-6 for s in ricl],
                                  [s * 1e-6 for s in bare], "OSQP update + solve", unit="µs", scale=1e6, goal="<= 1.5"))
        if floor:
            out.append(timing.row("3", f"filter() active, {what}", [s * 1e-6 for s in ricl],
                                  [s * 1e-6 for s in floor], "closed-form projection", unit="µs", scale=1e6))
        through = sum(f.filter(x, z, t).iterations > 0 for x, t, z in zip(X[ia], T[ia], Z[ia], strict=True))
        # the QP path: every active call through OSQP (the closed form off), against OSQP's update + solve of the
        # rows the filter keeps, and against that plus the rows' evaluation
        qp_only, fresh = (UnicycleSafetyFilter(r.humans, v_max=r.cfg["v_max"], omega_max=r.cfg["omega_max"],
                                               lookahead=r.cfg["filter"]["lookahead"], gamma=r.cfg["filter"]["gamma"])
                          for _ in range(2))
        qp_only.projection = False
        ricl, bare, floor = [], [], []
        for _ in range(3):
            ricl += _time_filter(qp_only, X[ia], T[ia], Z[ia])
            bare += _bare_kept(fresh, X[ia], T[ia], Z[ia])
            floor += _rows_and_kept(fresh, X[ia], T[ia], Z[ia])
        what_q = f"filter() through OSQP (closed form off), {what}; {through} of {ia.size} active calls need OSQP"
        out.append(timing.row("3", what_q, [s * 1e-6 for s in ricl], [s * 1e-6 for s in bare],
                              "OSQP update + solve of the kept rows", unit="µs", scale=1e6, goal="<= 1.5"))
        out.append(timing.row("3", what_q, [s * 1e-6 for s in ricl], [s * 1e-6 for s in floor],
                              "the rows' evaluation + OSQP update + solve of the kept rows", unit="µs", scale=1e6))
        ricl, floor = [], []
        for _ in range(3):
            ricl += _time_filter(f, X[ii], T[ii], Z[ii])
            floor += _inactive_floor(f, X[ii], T[ii], Z[ii])
        out.append(timing.row("3", f"filter() inactive, {what}", [s * 1e-6 for s in ricl], [s * 1e-6 for s in floor],
                              "rows + inactive test", unit="µs", scale=1e6))
    big, small = [_crowd_build(1000)], [_crowd_build(10)]
    out.append(timing.row("3", "build, 1000 humans (empty cache)", big, small, "10 humans", unit="s", scale=1.0,
                          goal="code size constant in the crowd"))
    return out


def _case(name: str, horizon: float) -> dict:
    r, X, T, Z, active = _replay(name, horizon)
    f = UnicycleSafetyFilter(r.humans, v_max=r.cfg["v_max"], omega_max=r.cfg["omega_max"],
                             lookahead=r.cfg["filter"]["lookahead"], gamma=r.cfg["filter"]["gamma"])
    ia = np.flatnonzero(active)[:CALLS]
    Xa, Ta, Za = X[ia], T[ia], Z[ia]
    res = {"zones": len(r.humans), "active_calls": int(ia.size),
           "ricl_all_steps_median_us": statistics.median(_time_filter(f, X[:CALLS * 5], T[:CALLS * 5], Z[:CALLS * 5])),
           "ricl_active_median_us": statistics.median(_time_filter(f, Xa, Ta, Za)),
           "bare_osqp_update_solve_median_us": statistics.median(_bare_osqp(f, Xa, Ta, Za))}
    if len(r.humans) == 1:
        res["closed_form_projection_median_us"] = statistics.median(_closed_form(f, Xa, Ta, Za))
    cv = _cvxpy(f, Xa[:1000], Ta[:1000], Za[:1000])
    if cv is not None:
        res["cvxpy_active_median_us"] = statistics.median(cv)
        res["speedup_vs_cvxpy"] = res["cvxpy_active_median_us"] / res["ricl_active_median_us"]
    return res


def main() -> dict:
    result = {"one_zone": _case("cbf-keepout", 40.0), "ten_zones": _case("cbf-crowd", 60.0)}
    print(json.dumps(result, indent=2))
    timing.emit("filter", filter_rows())
    return result


if __name__ == "__main__":
    main()
