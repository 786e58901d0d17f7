"""The safety filters' checks, shared by the scenarios that run a filter (cbf-keepout, cbf-crowd, cbf-vs-blf on
the unicycle; cbf-arm and cbf-arm-7dof on the arms): each step's outcome recorded into the trace, the summary's
filter fields, and the claims' checks on a run ``r`` with ``r.trace`` (its signals ``filter_status``,
``filter_slack``, ``u_nom``, the barrier ``h_filter`` or, on the unicycle, its extremes ``r.zones["h_filter"]``,
and ``filter_p`` where the loop keeps it), ``r.filt`` (its ``qp``, its ``parameters(t)``) and ``r.cfg``."""

from __future__ import annotations

import numpy as np

from ricl.controllers.safety_filter import STATUS
from ricl.ocp.simulate import Trace
from ricl.verify.claims import Check
from ricl.verify.parts.zones import Stream, ZoneExtremes


class FilterRecord:
    """Per-step filter outcomes, a call at a time (:meth:`add`), into the trace's signals (:meth:`finish`): status
    code, slack, violation and time of each step, and the barrier values h of each zone (with the final state's
    appended) as the (steps, zones) signal ``h_filter`` (``rows``) or, for a crowd, as their
    :class:`ricl.verify.parts.zones.ZoneExtremes` alone (the signal ``min_h_filter``, the least over the zones).

    Parameters
    ----------
    steps : int
        The number of calls.
    zones : int
        The number of barrier values per call.
    rows : bool, optional
        Keep every value (True) or only the extremes.
    """

    def __init__(self, steps: int, zones: int, rows: bool = True):
        self.status, self._k = np.empty(steps, int), 0
        self.values = {key: np.empty(steps) for key in ("slack", "violation", "time_us")}
        self._rows = [] if rows else None
        self._h = Stream(zones)

    def add(self, r) -> None:
        """One call's :class:`ricl.controllers.safety_filter.FilterResult`."""
        k = self._k
        self.status[k] = STATUS.index(r.status)
        for key, a in self.values.items():
            a[k] = getattr(r, key)
        if self._rows is not None:
            self._rows.append(r.h)
        self._h.append(r.h)
        self._k = k + 1

    def finish(self, tr: Trace, h_end: np.ndarray) -> ZoneExtremes:
        """The signals into ``tr``; the extremes of h (with the final state's ``h_end``)."""
        tr.signals["filter_status"] = self.status[:self._k]
        for key, a in self.values.items():
            tr.signals[f"filter_{key}"] = a[:self._k]
        self._h.append(h_end)
        h = self._h.done()
        if self._rows is not None:
            tr.signals["h_filter"] = np.vstack([*self._rows, h_end])
        else:
            tr.signals["min_h_filter"] = h.step_min
        return h


def record_filter(tr: Trace, results: list, h_end: np.ndarray) -> ZoneExtremes:
    """:class:`FilterRecord` of the calls ``results``, every barrier value kept (``h_filter``)."""
    rec = FilterRecord(len(results), int(np.size(h_end)))
    for r in results:
        rec.add(r)
    return rec.finish(tr, h_end)


def filter_summary(tr: Trace, h: ZoneExtremes | None = None) -> dict:
    """The filter fields of the summary (README, "JSON fields"), the relaxed/failed split, and the steps called with
    the state outside the safe set (whatever their status said); ``h`` the barrier's extremes where the trace does
    not keep ``h_filter``."""
    s = tr.signals
    h = ZoneExtremes.of(s["h_filter"]) if h is None else h
    st = s["filter_status"]
    return {"filter_active_steps": int(np.sum(st != 0)),
            "filter_fallback_steps": int(np.sum(st == STATUS.index("fallback"))),
            "filter_relaxed_steps": int(np.sum(st == STATUS.index("relaxed"))),
            "filter_failed_steps": int(np.sum(st == STATUS.index("failed"))),
            "filter_infeasible_steps": int(np.sum(st >= STATUS.index("relaxed"))),
            "max_slack": float(np.nanmax(s["filter_slack"], initial=0.0)),
            "max_constraint_violation": float(np.max(s["filter_violation"], initial=0.0)),
            "filter_median_us": float(np.median(s["filter_time_us"])),
            "filter_median_active_us": float(np.median(s["filter_time_us"][st != 0])) if np.any(st != 0) else None,
            "min_barrier_h_filter": h.min(),
            "filter_steps_inside": int(np.sum(h.step_min[:-1] < 0))}


#: steps per chunk of the recomputed rows: memory bounded by the chunk, whatever the run's length and zones
CHUNK = 500


def row_checks(r) -> tuple[np.ndarray, np.ndarray]:
    """Per recorded step, recomputed from the filter's own expressions (mapped CasADi calls on the recorded states
    and parameters, a chunk of steps at a time), independently of what it reported: the returned command's worst
    violation of the CBF rows A u >= b, max_i (b - A u)_i, and whether the nominal command met every row.  The
    parameters are the trace's ``filter_p`` where it keeps them, else the filter's own of each step's time (the
    zones' motions: a crowd's would be 8 numbers per human per step)."""
    held = _RECOMPUTED.get(id(r))
    if held is None or held[0] is not r:
        tr, qp = r.trace, r.filt.qp
        N, k, m = tr.u.shape[0], qp.k, qp.m
        viol, nominal_ok = np.empty(N), np.empty(N, bool)
        un = tr.signals["u_nom"]
        for a in range(0, N, CHUNK):
            e = min(a + CHUNK, N)
            p = tr.signals["filter_p"][a:e] if "filter_p" in tr.signals else r.filt.parameters(tr.t[a:e])
            out = qp.rows_function.map(e - a)(np.hstack([tr.x[a:e, :qp.n], tr.t[a:e, None], p]).T).full().T
            A = out[:, k:k + k * m].reshape(e - a, m, k).transpose(0, 2, 1)
            b = out[:, k + k * m:k + k * m + k]
            viol[a:e] = (b - np.einsum("nkm,nm->nk", A, tr.u[a:e])).max(axis=1, initial=-np.inf)
            nominal_ok[a:e] = np.all(np.einsum("nkm,nm->nk", A, un[a:e]) >= b, axis=1)
        held = (r, (viol, nominal_ok))
        _RECOMPUTED.clear()
        _RECOMPUTED[id(r)] = held
    return held[1]


#: the last run's recomputed row checks (:func:`row_checks`), held with the run itself: its claims read them in turn
_RECOMPUTED: dict = {}


def commands_check(r) -> Check:
    """Every returned command inside the box and on the safe side of every CBF row (1e-6), the rows
    recomputed at the returned commands."""
    s, qp, u = r.trace.signals, r.filt.qp, r.trace.u
    per_step, _ = row_checks(r)
    bad = int(np.sum(s["filter_status"] >= STATUS.index("relaxed")))
    viol = float(max(per_step.max(initial=0.0), 0.0))
    box = float(max((u - qp.u_max).max(), (qp.u_min - u).max(), 0.0))
    # a relaxed or failed step violates, by its slack or its rows' violation (at least the tolerance)
    margin = 1e-6 - max(viol, box) if bad == 0 else -max(float(np.nanmax(s["filter_slack"], initial=0.0)), viol,
                                                          box, 1e-6)
    return Check(margin, f"max violation of the CBF rows {viol:.2g}, of the box {box:.2g} (tolerance 1e-6); "
                 f"{bad} steps relaxed or failed (max slack {np.nanmax(s['filter_slack'], initial=0.0):.3g})",
                 {"max_violation": viol, "max_box_violation": box, "infeasible_steps": bad})


def solver_exercised(r) -> str | None:
    """cbf.solver's precondition: some step was active (the QP ran); with none, "holds" would rest on nothing."""
    if not np.any(r.trace.signals["filter_status"] != 0):
        return "no step was active (the nominal command was safe at every step): the QP never ran"
    return None


def solver_check(r) -> Check:
    """OSQP solved the filter's QP at every active step: no step fell back to a certified command or
    failed (-count of those steps)."""
    st = r.trace.signals["filter_status"]
    fell = int(np.sum(st == STATUS.index("fallback")) + np.sum(st == STATUS.index("failed")))
    active = int(np.sum(st != 0))
    return Check(-float(fell), f"{fell} of {active} active steps fell back (OSQP failed: "
                 f"{int(np.sum(st == STATUS.index('fallback')))} to a certified command, "
                 f"{int(np.sum(st == STATUS.index('failed')))} to none)", {"fallback_steps": fell})


def _safe_nominal(r) -> np.ndarray:
    """The steps whose nominal command already satisfies the recomputed rows and the box."""
    qp, un = r.filt.qp, r.trace.signals["u_nom"]
    return row_checks(r)[1] & np.all(un >= qp.u_min, axis=1) & np.all(un <= qp.u_max, axis=1)


def inactive_exercised(r) -> str | None:
    """cbf.inactive's precondition: some step had a safe nominal command; with none, "holds" would rest on nothing."""
    if not _safe_nominal(r).any():
        return (f"no step of {r.trace.u.shape[0]} had a safe nominal command (e.g. the robot starts inside a zone): "
                "the filter never had one to pass through")
    return None


def inactive_check(r) -> Check:
    """u = u_nom wherever u_nom already satisfies the recomputed rows and the box."""
    tr = r.trace
    un = tr.signals["u_nom"]
    ok = _safe_nominal(r)
    dev = float(np.abs(tr.u[ok] - un[ok]).max(initial=0.0))
    return Check(1e-9 - dev, f"{int(ok.sum())} of {tr.u.shape[0]} steps had a safe nominal command; max |u - u_nom| "
                 f"there = {dev:.2g} (tolerance 1e-9)", {"steps": int(ok.sum()), "max_deviation": dev})


def workspace_check(r, reference_margin: np.ndarray) -> Check:
    """min_t h(q(t)) >= 0 up to the sampling of the held torque: a violation v(dt) = max(-min h, 0)
    is accepted as a zero-order-hold artefact only if it shrinks when dt is halved,
    v(dt/2) <= 0.75 v(dt) (it converges to 0 at first order or better).  ``reference_margin``: the
    reference's (N+1, planes) margins, to say how far it goes beyond the limits."""
    h, t, dt = r.trace.signals["h_workspace"], r.trace.t, r.cfg["dt"]
    k = np.unravel_index(int(np.argmin(h)), h.shape)
    v, v2 = max(-float(h[k]), 0.0), max(-r.min_h_half_dt, 0.0) if r.min_h_half_dt is not None else None
    ref = float(max(-reference_margin.min(), 0.0))
    if v <= 1e-12:
        margin = float(h[k])
    elif v2 is None:
        margin = -v
    else:
        margin = 0.75 * v - v2
    return Check(margin, f"min_t (d - n'x) = {h[k]:.3g} m (plane {k[1]}, t = {t[k[0]]:.3f} s) at dt = {dt:g}, "
                 f"{r.min_h_half_dt if r.min_h_half_dt is not None else float('nan'):.3g} m at dt/2 (a violation "
                 f"must shrink by >= 25 %); the reference goes {ref:.3f} m beyond the limit",
                 {"min_h": float(h[k]), "min_h_half_dt": r.min_h_half_dt, "reference_beyond": ref})


def torque_limits_check(tau: np.ndarray, lim: float) -> Check:
    """|tau_i| <= lim at every step (the returned torques (steps, joints))."""
    return Check(float((lim - np.abs(tau)).min()), f"max |tau| = {np.abs(tau).max():.4g} N m (limit {lim:.4g})",
                 {"max_abs_tau": float(np.abs(tau).max())})
