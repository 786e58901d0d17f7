"""Chapter 2 end to end: LQR ground truth, ADP impedance adaptation, the switched loop, and the chapter's
claims.  The run, its three phases on the ideal inner loop with the LQR loop beside it, is the family's part
(:mod:`ricl.verify.parts.adp_phases`); this module says what is measured and claimed of it.
"""

from __future__ import annotations

import numpy as np

from ricl.ocp.simulate import Trace
from ricl.verify.claims import Check, Claim

# the family's part runs it; the scenario protocol reads FIELDS, SCHEMA, run and gain_documents here
from ricl.verify.parts.adp_phases import FIELDS, SCHEMA, Ch2Run, gain_documents, rel_error, run  # noqa: F401


def summary(r: Ch2Run) -> dict:
    """Summary metrics of ``ricl simulate`` for a chapter-2 scenario."""
    pr = r.problem
    n = pr.n
    off = n if pr.mass else 0
    x_learned = r.learned.x[:, off:off + n]
    e = x_learned - r.learned.signals["x_d"].reshape(x_learned.shape)
    J_star = float(pr.xi0 @ r.lqr.P @ pr.xi0)
    return {
        "K": r.result.K.tolist(), "K_lqr": r.lqr.K.tolist(), "error": rel_error(r.result.K, r.lqr.K),
        "converged": r.result.converged, "warnings": list(r.result.warnings),
        "iterations": len(r.result.iterations),
        "impedance": pr.impedance(r.result.K).as_dict(), "impedance_lqr": pr.impedance(r.lqr.K).as_dict(),
        "cost_optimal": J_star, "cost_lqr_simulated": float(r.optimal.state("cost")[-1]),
        "cost_adaptive_run": float(r.explore.state("cost")[-1] + r.learned.state("cost")[-1]),
        "rest_position_per_x_d": _rest_gain(pr, r.result.K),
        "final_tracking_error": float(np.linalg.norm(e[-1])),
        "rms_tracking_error": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
        "max_abs_force": float(np.max(np.abs(np.concatenate([r.explore.signals["f"].ravel(),
                                                              r.learned.signals["f"].ravel()])))),
        "dt": r.dt, "seed": r.settings.seed, "noise_std": r.settings.noise_std,
        "wall_time_s": r.wall_time_s,
    }


def _rest_gain(pr, K) -> list | None:
    """x per unit x_d at rest under the impedance of ``K`` (x' = x'' = 0, x_d held): (2.4)/(2.5) with
    -f = -C_d x' - G_d x + F x_d give (G_E + G_d) x = F x_d; None where F on x_d does not exist."""
    imp = pr.impedance(K)
    if imp.feedforward is None:
        return None
    return np.linalg.solve(np.asarray(pr.environment.G, float).reshape(pr.n, pr.n) + imp.stiffness,
                           imp.feedforward).tolist()


def trace(r: Ch2Run) -> Trace:
    """The adaptive run (exploration then learned gain) with the LQR loop alongside."""
    p = r.problem.p
    t = np.concatenate([r.explore.t, r.learned.t[1:]])
    x = np.vstack([r.explore.x[:, :p], r.learned.x[1:, :p]])
    signals = {k: np.concatenate([r.explore.signals[k], r.learned.signals[k][1:]]) for k in ("f", "x_d")}
    n = min(t.size, r.optimal.t.size)
    lqr = np.full((t.size, p), np.nan)
    lqr[:n] = r.optimal.x[:n, :p]
    f_lqr = np.full(t.size, np.nan) if r.problem.n == 1 else np.full((t.size, r.problem.n), np.nan)
    f_lqr[:n] = r.optimal.signals["f"][:n]
    signals.update({"lqr_" + name: lqr[:, i] for i, name in enumerate(r.problem.state_names)})
    signals["lqr_f"] = f_lqr
    u = np.zeros((t.size - 1, 0))
    return Trace(t, x, u, list(r.problem.state_names), signals)


# -- claims ----------------------------------------------------------------------------------
def _exact_data(r: Ch2Run) -> str | None:
    if r.settings.noise_std > 0:
        return (f"the convergence results of [36] assume exact measurements; this run has noise_std = "
                f"{r.settings.noise_std:g} (final error {rel_error(r.result.K, r.lqr.K):.3g}, see ricl.adp-warns)")
    return None


def _riccati(r: Ch2Run) -> Check:
    worst = max(r.lqr.residual, *r.lqr.crosscheck.values())
    return Check(1e-10 - worst, f"relative residual {r.lqr.residual:.2e}, Kleinman cross-check "
                 f"{r.lqr.crosscheck.get('kleinman', float('nan')):.2e} (tolerance 1e-10)",
                 {"residual": r.lqr.residual, **{f"crosscheck_{k}": v for k, v in r.lqr.crosscheck.items()}})


def _stabilising(r: Ch2Run) -> Check:
    Ks = [it.K for it in r.result.iterations] + [r.result.K]
    worst = [float(r.problem.closed_loop_env_eigenvalues(K).real.max()) for K in Ks]
    k = int(np.argmax(worst))
    return Check(-max(worst), f"max Re(lambda) of the environment loop over K_0..K_{len(Ks) - 1}: "
                 f"{max(worst):.4g} (at k = {k})", {"max_real_eigenvalue": max(worst), "worst_k": k})


def _monotone(r: Ch2Run) -> Check:
    """P_k-1 - P_k >= 0, to 1e-9 ||P*|| plus twice the measured distance of the ADP iterates from
    the exact (Kleinman) ones, below which the data cannot resolve the ordering, at most 1e-6 ||P*||
    (so that iterates far from Kleinman's cannot widen the tolerance to anything)."""
    Ps = [it.P for it in r.result.iterations]
    gap = max(np.linalg.norm(P - Pk) for P, Pk in zip(Ps, r.kleinman_P, strict=False))
    scale = np.linalg.norm(r.lqr.P)
    tol = 1e-9 * scale + min(2 * gap, 1e-6 * scale)
    if len(Ps) < 2:
        return Check(0.0, "single iteration: nothing to compare", {})
    d = [float(np.linalg.eigvalsh(Ps[k - 1] - Ps[k]).min()) for k in range(1, len(Ps))]
    k = int(np.argmin(d)) + 1
    return Check(min(d) + tol, f"min over k of lambda_min(P_k-1 - P_k) = {min(d):.3g} at k = {k} "
                 f"(tolerance {tol:.2g} = 1e-9 ||P*|| + min(2 max_k ||P_k - P_k(Kleinman)||, 1e-6 ||P*||))",
                 {"min_decrease": min(d), "worst_k": k, "tolerance": tol})


def _convergence(r: Ch2Run) -> Check:
    err = rel_error(r.result.K, r.lqr.K)
    n = len(r.result.iterations)
    ok = r.result.converged and n <= 10
    return Check((1e-6 - err) if ok else -abs(err) - 1e-300,
                 f"||K - K*|| / ||K*|| = {err:.3g} after {n} iterations (tolerance 1e-6 within 10; "
                 f"stop rule {'met' if r.result.converged else 'not met'})",
                 {"error": err, "iterations": n, "converged": r.result.converged})


def _kleinman(r: Ch2Run) -> Check:
    Ks = [it.K for it in r.result.iterations] + [r.result.K]
    m = min(len(Ks), len(r.kleinman_K))
    d = [float(np.linalg.norm(Ks[k] - r.kleinman_K[k]) / np.linalg.norm(r.lqr.K)) for k in range(m)]
    k = int(np.argmax(d))
    return Check(1e-6 - max(d), f"max_k ||K_k(ADP) - K_k(Kleinman)|| / ||K*|| = {max(d):.3g} at k = {k} "
                 "(tolerance 1e-6)", {"max_difference": max(d), "worst_k": k})


def _cost_tail(r: Ch2Run) -> float:
    xT = r.optimal.x[-1, :r.problem.p]
    return float(xT @ r.lqr.P @ xT)


def _tail_small(r: Ch2Run) -> str | None:
    J_star = float(r.problem.xi0 @ r.lqr.P @ r.problem.xi0)
    if _cost_tail(r) > 1e-2 * J_star:
        return f"horizon {r.horizon:g} s leaves {100 * _cost_tail(r) / J_star:.2g} % of the cost untraversed (> 1 %)"
    return None


def _optimal_cost(r: Ch2Run) -> Check:
    """J* = int_0^T l dt + xi(T)' P xi(T) for every T along the LQR loop; T leaves <= 1 % as tail."""
    pr = r.problem
    J_star = float(pr.xi0 @ r.lqr.P @ pr.xi0)
    J_sim = float(r.optimal.state("cost")[-1])
    tail = _cost_tail(r)
    rel = abs(J_sim + tail - J_star) / (J_star if J_star > 0 else 1.0)   # J* = 0 (xi0 = 0): the absolute difference
    return Check(1e-6 - rel, f"xi0' P xi0 = {J_star:.8g}; simulated cost over {r.horizon:g} s = {J_sim:.8g} "
                 f"+ tail xi(T)' P xi(T) = {tail:.3g} ({'relative ' if J_star > 0 else 'absolute, J* = 0: '}difference "
                 f"{rel:.2e}; tolerance 1e-6)",
                 {"cost_riccati": J_star, "cost_simulated": J_sim, "tail": tail, "relative_difference": rel})


def _warns(r: Ch2Run) -> Check:
    """On noisy data: a learned gain off by more than 0.1 % carries a warning, and the warning's own
    number, the leave-one-interval-out spread of K, is not more than ten times below the actual error."""
    err = rel_error(r.result.K, r.lqr.K)
    n = len(r.result.warnings)
    if err <= 1e-3:
        return Check(1e-3 - err, f"error {err:.2g} <= 1e-3: no warning needed ({n} given)",
                     {"error": err, "warnings": n})
    spread = r.result.diagnostics.get("jackknife")
    backed = 0.0 if spread is None else spread / err
    margin = min(1.0, backed - 0.1) if n else -err
    return Check(margin, f"error {err:.3g} > 1e-3, {n} warning(s) given; their estimate, the leave-one-interval-out "
                 f"spread, is {'none' if spread is None else f'{spread:.3g}'} ({backed:.3g} times the error; needs "
                 f">= 0.1): {'; '.join(r.result.warnings)[:300]}", {"error": err, "warnings": n, "spread": spread})


#: what ``ricl report --sweep`` varies by default
SWEEP_VARY = {"environment.C": "uniform(0.5, 2.0)", "environment.G": "uniform(0.5, 2.0)"}


CLAIMS = [
    Claim("ch2.riccati", "(2.22)", "the LQR ground truth solves the Riccati equation",
          "residual and Kleinman cross-check <= 1e-10", _riccati, kind="consistency"),
    Claim("ch2.stabilising", "(2.9), Remark 5", "every iterate K_k stabilises the environment",
          "max Re(lambda) < 0", _stabilising, _exact_data, strict=True),
    Claim("ch2.monotone", "(2.12)-(2.14)", "P_k is non-increasing (Kleinman's monotonicity)",
          "1e-9 ||P*|| + twice the ADP-Kleinman distance, at most 1e-6 ||P*||", _monotone, _exact_data),
    Claim("ch2.convergence", "(2.12)-(2.14), (2.20)", "K_k converges to the LQR gain K* of (2.21)",
          "relative error <= 1e-6 within 10 iterations", _convergence, _exact_data),
    Claim("ch2.kleinman", "(2.12)-(2.14)", "ADP iterates equal model-based Kleinman iterates from the same K0",
          "1e-6 relative to ||K*||", _kleinman, _exact_data),
    Claim("ch2.optimal-cost", "(2.10), (2.22)", "xi0' P xi0 equals the cost integral of the simulated LQR loop",
          "relative 1e-6", _optimal_cost, _tail_small),
    Claim("ricl.adp-warns", "-", "a learned gain off by more than 0.1 % carries a warning backed by a number",
          "error <= 1e-3 or a warning whose spread is >= 0.1 x the error", _warns, kind="ricl",
          applies=lambda r: r.settings.noise_std > 0),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch2:FIGURES",)
