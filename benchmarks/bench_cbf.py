"""Safety-filter speed figures (medians over >= 1000 calls): ``python benchmarks/bench_cbf.py``.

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
import time

import numpy as np

from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
from ricl.verify import scenarios

CALLS = 2000


def _replay(name: str, horizon: float):
    sc = scenarios.get(name)
    r = sc.run(sc.resolve([f"horizon={horizon}"]))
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
    qp, W = f.qp._hard, f.qp.W
    out = []
    for (_, A, b), z in zip(rows, Z, strict=True):
        q = -2 * W @ z
        t0 = time.perf_counter()
        qp.solve(A, b, q)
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
    return result


if __name__ == "__main__":
    main()
