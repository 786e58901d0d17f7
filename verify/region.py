"""Region checks: a proof's key inequality g(z) <= 0 searched over a box of states (issue 22).

A claim along a trace sees the thin curve one run visits; the theorem speaks of every state of a
region.  :func:`search` looks for the worst state of ``g`` over the box ``lower <= z <= upper``:
scrambled Sobol samples (``scipy.stats.qmc``), then IPOPT (through CasADi, exact derivatives)
maximising g from the worst samples.  It is a falsifier, not a proof: "holds" means that no
violation was found in ``samples`` samples and ``searches`` local searches, and the result says so.

``g`` is a CasADi expression of the symbols ``z`` built from ricl's own closed-loop vector field
(V' by differentiation along it, never a retyped proof step).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.controllers import kinematic
from ricl.ocp.errors import InputError
from ricl.ocp.unicycle import kanayama_terms
from ricl.ocp.validate import number as validate_number
from ricl.verify.claims import Check
from ricl.verify.schema import Field, half_widths, integer, interval, optional

#: IPOPT quiet: no banner, no iteration log
_IPOPT = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.max_iter": 200,
          "show_eval_warnings": False}


@dataclass(frozen=True)
class RegionResult:
    """The worst g found over the box: ``worst`` = max g (g <= 0 holds), at ``state`` (name -> value)."""

    worst: float
    state: dict
    samples: int
    searches: int
    lower: dict
    upper: dict
    sampled: tuple = ()     # the max over the samples of each entry of ``search``'s ``also``

    @property
    def margin(self) -> float:
        return -self.worst

    def region_text(self) -> str:
        parts = [f"{k} = {self.lower[k] + 0.0:.4g}" if self.lower[k] == self.upper[k] else
                 f"{k} in [{self.lower[k] + 0.0:.4g}, {self.upper[k] + 0.0:.4g}]" for k in self.lower]
        return ", ".join(parts)

    def searched_text(self) -> str:
        return f"{self.samples} Sobol samples and {self.searches} IPOPT searches (a falsifier, not a proof)"


def search(g: ca.SX, z: ca.SX, names: list[str], lower, upper, *, samples: int = 4096, searches: int = 8,
           seed: int = 0, inside: ca.SX | None = None, also: ca.SX | None = None) -> RegionResult:
    """The maximum of the scalar ``g(z)`` over ``lower <= z <= upper`` (degenerate axes allowed) and, given
    ``inside`` (a vector expression of z), where every entry of ``inside`` is > 0 (e.g. outside every zone).
    ``also`` (a vector expression of z): the max of each entry over the same samples, in ``sampled``."""
    from ricl.ocp.sequences import scrambled

    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    d = z.numel()
    if lo.shape != (d,) or hi.shape != (d,) or len(names) != d or np.any(lo > hi):
        raise InputError("region", f"needs {d} lower <= upper bounds, one per name {names}")
    if samples < 2 or samples & (samples - 1):
        raise InputError("region.samples", f"must be a power of two >= 2 (Sobol), got {samples}")
    f, ok_in, solver = _prepared(g, z, inside)
    U = scrambled("sobol", d, samples, seed)
    Z = lo + U * (hi - lo)
    if ok_in is not None:
        keep = np.all(np.asarray(ok_in.map(samples)(Z.T)) > 0, axis=0)
        if not keep.any():
            raise InputError("region", "no sample of the box lies in the region (every one inside a zone)")
        Z = Z[keep]
    vals = np.asarray(f.map(Z.shape[0])(Z.T)).ravel()
    vals = np.where(np.isfinite(vals), vals, np.inf)       # a state where g is undefined counts as violated
    sampled = () if also is None else tuple(
        float(m) for m in np.max(np.asarray(ca.Function("also", [z], [also]).map(Z.shape[0])(Z.T)), axis=1))
    best_k = int(np.argmax(vals))
    worst, where = float(vals[best_k]), Z[best_k]
    free = hi > lo
    starts = Z[np.argsort(-vals)[:searches]]
    done = 0
    if free.any() and np.isfinite(worst):
        for z0 in starts:
            res = solver(x0=z0, lbx=lo, ubx=hi, **({} if inside is None else {"lbg": 1e-9, "ubg": np.inf}))
            done += 1
            x = np.clip(np.asarray(res["x"]).ravel(), lo, hi)
            val = float(f(x))
            if ok_in is not None and not np.all(np.asarray(ok_in(x)) > 0):
                continue                                    # the search left the region: not a state of it
            if np.isfinite(val) and val > worst:
                worst, where = val, x
    return RegionResult(worst, dict(zip(names, map(float, where), strict=True)), Z.shape[0], done,
                        dict(zip(names, map(float, lo), strict=True)), dict(zip(names, map(float, hi), strict=True)),
                        sampled)


_PREPARED: dict = {}


def _prepared(g: ca.SX, z: ca.SX, inside: ca.SX | None) -> tuple:
    """g and ``inside`` as Functions of z and IPOPT's maximiser of g (over bounds given per solve), built once per
    expression: a region shrunk by bisection searches the same g over smaller boxes (the last 32 kept, with
    the expressions themselves, so that their ids stay theirs)."""
    key = (id(g), id(z), id(inside))
    if key not in _PREPARED:
        nlp = {"x": z, "f": -g} if inside is None else {"x": z, "f": -g, "g": inside}
        _PREPARED[key] = (ca.Function("region_g", [z], [g]),
                          ca.Function("region_in", [z], [inside]) if inside is not None else None,
                          ca.nlpsol("region_max", "ipopt", nlp, _IPOPT), (g, z, inside))
        if len(_PREPARED) > 32:
            _PREPARED.pop(next(iter(_PREPARED)))
    return _PREPARED[key][:3]


# -- the regions' parameters (the ``region`` table of a scenario or of ``ricl check``) -------------
def _power_of_two(key: str, value) -> None:
    integer(2, 2**20)(key, value)
    if int(value) & (int(value) - 1):
        raise InputError(key, f"must be a power of two between 2 and 2^20 (Sobol), got {value!r}")


def _inside(key: str, value) -> None:
    if not 0 < float(validate_number(key, value)) < 1:
        raise InputError(key, f"must be between 0 and 1 (exclusive: the barrier is at 1), got {value!r}")


def _fields(theorem: str, items: dict) -> dict:
    """``region.<key>`` fields of ``theorem``'s region check, with the search's own two."""
    out = {f"region.{k}": Field(u, f"{theorem}'s region check: {d}", c) for k, (u, d, c) in items.items()}
    out["region.samples"] = Field("1", f"{theorem}'s region check: Sobol samples (a power of two, at most 2^20)",
                                  _power_of_two)
    out["region.searches"] = Field("1", f"{theorem}'s region check: IPOPT searches from the worst samples "
                                   "(at most 64)", integer(0, 64))
    return out


SEARCH = {"samples": 4096, "searches": 8}
#: the widest half-width a region check takes, in the key's own unit: a box sampled uniformly beyond it
#: leaves the states near 0 (where Theorems 2 and 4 fail) unsampled, and its V1 floor hides them
WIDEST = 100.0
_E = ("m, m, rad", "|e_x| <= e[0], |e_y| <= e[1], |e_theta| <= e[2] (half-widths, at most 100)",
      half_widths(3, WIDEST))
_ETA = ("1", "|eta_i| <= eta (at most 100)", half_widths(1, WIDEST))
_VR = ("m/s", "v_r in [low, high] (null: the reference's, [c, c sqrt 2])", optional(interval))
_WR = ("rad/s", "omega_r in [low, high] (null: the reference's, [-c, c])", optional(interval))
#: Theorem 1 (ch3): joints, joint rates, filter state x_l, weight error Psi~ = Psi_hat - Psi, reference x_r
THEOREM1 = {"q1": None, "q2": None, "qd": 2.0, "x_l": 0.5, "x_r": 0.5, "psi": 1.0, **SEARCH}
THEOREM1_FIELDS = _fields("Theorem 1", {
    "q1": ("rad", "q1 in [low, high] (null: q0[0] -/+ 1 rad, or any angle in `ricl check`)", optional(interval)),
    "q2": ("rad", "q2 in [low, high] (null: the elbow side of q0, 0.2 rad clear of the singular q2 = 0, pi)",
           optional(interval)),
    "qd": ("rad/s", "|q'_i| <= qd (at most 100)", half_widths(1, WIDEST)),
    "x_l": ("m", "|x_l,i| <= x_l (the filtered reference of (3.26); at most 100)", half_widths(1, WIDEST)),
    "x_r": ("m", "|x_r,i| <= x_r (the reference, relative to the start; at most 100)", half_widths(1, WIDEST)),
    "psi": ("1", "|Psi_hat_i - Psi_i| <= psi |Psi_i| (the bounded weight-error box; at most 100)",
            half_widths(1, WIDEST))})
#: Theorem 2 (ch4): the Kanayama error, the auxiliary state; the reference's velocities from the scenario
THEOREM2 = {"e": [1.0, 1.0, float(np.pi)], "eta": 0.5, **SEARCH}
THEOREM2_FIELDS = _fields("Theorem 2", {"e": _E, "eta": _ETA})
#: Theorem 3 (ch4, dynamic inner loop): velocities |v| <= z[0], |omega| <= z[1] (Property 4's box), estimates
#: 0 <= psi_hat_j <= psi_hat, t in [0, horizon], the reference's velocities and accelerations along its path
THEOREM3 = {"z": [1.0, 1.0], "psi_hat": 1.0}
THEOREM3_ITEMS = {"z": ("m/s, rad/s", "Theorem 3: |v| <= z[0], |omega| <= z[1] (within Property 4's box)",
                        half_widths(2, WIDEST)),
                  "psi_hat": ("1", "Theorem 3: 0 <= psi_hat_j <= psi_hat (the law (4.40) keeps psi_hat >= 0; at most "
                              "100)", half_widths(1, WIDEST))}
#: Theorem 4 (ch5): as Theorem 2, with the robot's position box outside every zone, any heading
THEOREM4 = {"e": [1.0, 1.0, float(np.pi)], "eta": 0.5, "x": [-0.5, 3.0], "y": [-1.5, 1.5], "v_r": None,
            "omega_r": None, **SEARCH}
THEOREM4_FIELDS = _fields("Theorem 4", {
    "e": _E, "eta": _ETA, "x": ("m", "the robot's x in [low, high] (outside every zone)", interval),
    "y": ("m", "the robot's y in [low, high]", interval), "v_r": _VR, "omega_r": _WR})


#: Theorem 5 (ch5-sim): the robot's position box, any heading, |z_i| <= z k_a,i (inside the barrier (5.29)),
#: |z_c,i| <= beta k_a,i, |z_c,i'| <= zc_dot_i, and the weight error W_hat - W* on a slice of ``directions``
#: orthonormal directions (the first along the run's W_hat(0) - W*) of radius ``weights`` |W_hat(0) - W*|
THEOREM5 = {"x": [-0.5, 3.5], "y": [-1.5, 1.5], "z": 0.99, "zc_dot": [0.1, 0.1], "directions": 4, "weights": 1.0,
            **SEARCH}
THEOREM5_FIELDS = _fields("Theorem 5", {
    "x": ("m", "the robot's x in [low, high]", interval), "y": ("m", "the robot's y in [low, high]", interval),
    "z": ("1", "|z_i| <= z k_a,i, inside the barrier (5.29) (0 < z < 1)", lambda key, value: _inside(key, value)),
    "zc_dot": ("m/s^2, rad/s^2", "|z_c,i'| <= zc_dot[i] (at most 100)", half_widths(2, WIDEST)),
    "directions": ("1", "weight-error directions of the slice (at most 16)", integer(1, 16)),
    "weights": ("1", "radius of the weight-error slice, in units of the run's |W_hat(0) - W*| (at most 100)",
                half_widths(1, WIDEST))})


def largest(check_at, steps: int = 5) -> tuple[float, Check | None]:
    """The largest scale s in [0, 1] of a region at which ``check_at(s)`` (a Check) finds no violation, by
    bisection over ``steps`` halvings (a falsifier's answer: at most this large); with the Check there."""
    lo, hi, best = 0.0, 1.0, None
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        c = check_at(mid)
        if c.margin >= 0:
            lo, best = mid, c
        else:
            hi = mid
    return lo, best


def parse_table(table, defaults: dict, fields: dict, name: str = "region") -> dict:
    """A ``[region]`` (or ``[certify]``, ``name``) table of ``ricl check`` merged onto ``defaults`` and checked by
    ``fields``."""
    from ricl.verify import config, schema

    if not isinstance(table, dict):
        raise InputError(name, "must be a table")
    return dict(schema.parse({name: config.merge(defaults, table, f"{name}.")}, fields)[name])


def verify_line(scenario: str, base: dict, cfg: dict, start: dict) -> str:
    """The ``ricl verify`` line that runs ``scenario`` as ``cfg`` does (every key that differs from ``base``, the
    scenario's defaults, the region table left out) from the start ``start`` (key -> value)."""
    import shlex

    from ricl.verify import config

    sets = config.differences(base, dict(cfg), skip=("region", *start))
    sets += [f"{k}={config.set_text(v)}" for k, v in start.items()]
    return shlex.join(["ricl", "verify", scenario, *[a for s in sets for a in ("--set", s)]])


# -- certificates ------------------------------------------------------------------------------
#: what ``[certify]`` (``ricl check --certify``) takes: the search's time per inequality [s], the radius of the
#: ball left out around the equilibrium, as a fraction of the region's smallest half-width over the coordinates
#: that vanish there, and (the CBF filter) the band of the barrier h [m] over which the QP's feasibility is
#: certified
CERTIFY = {"time_limit": 40.0, "radius": 0.01, "band": [0.0, 0.5]}


def certified(g: ca.SX, z: ca.SX, names: list[str], lower, upper, *, equilibrium=None, what: str,
              options: dict | None = None, worst: dict | None = None) -> dict:
    """:func:`ricl.verify.certify.certify` of ``g(z) <= 0`` over the box, the ball around ``equilibrium`` (a value
    per coordinate, None where the equilibrium set is free along it) left out with the radius of ``options``, the
    falsifier's ``worst`` state (by name) tried first as a counterexample: the result as the gain check reports it
    (status, region, ball, seconds, detail) and the certificate itself."""
    from ricl.verify.certify import certify

    opts = {**CERTIFY, **(options or {})}
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    exclude, radius = None, None
    if equilibrium is not None:
        used = [i for i, c in enumerate(equilibrium) if c is not None]
        radius = float(opts["radius"]) * float(min(0.5 * (hi[i] - lo[i]) for i in used))
        exclude = (list(equilibrium), radius)
    candidates = None if not worst or set(worst) != set(names) else [[worst[n] for n in names]]
    c = certify(ca.Function("g", [z], [g]), lo, hi, exclude=exclude, strict=False,
                time_limit=float(opts["time_limit"]), candidates=candidates)
    ball = ("" if exclude is None else f"; left out: the ball of radius {radius:.3g} around "
            + ", ".join(f"{n} = {v:g}" for n, v in zip(names, equilibrium, strict=True) if v is not None))
    center = None if exclude is None else {n: v for n, v in zip(names, equilibrium, strict=True) if v is not None}
    return certificate_entry(c, names, what, ball, None if exclude is None else {"center": center, "radius": radius})


def certificate_entry(c, names: list[str], what: str, note: str = "", exclude: dict | None = None) -> dict:
    """What ``ricl check --certify`` reports of the :class:`ricl.verify.certify.Certificate` ``c`` of ``what`` over
    the coordinates ``names``: status, seconds, boxes, region, the ball left out, the counterexample by name, the
    fraction certified, one line of detail (``note`` appended) and the certificate itself."""
    return {"inequality": what, "status": c.status, "seconds": c.seconds, "boxes": len(c.boxes),
            "region": {n: [float(a), float(b)] for n, a, b in zip(names, c.lower, c.upper, strict=True)},
            "exclude": exclude,
            "counterexample": None if c.counterexample is None else dict(zip(names, c.counterexample.tolist(),
                                                                                strict=True)),
            "fraction": c.fraction, "detail": f"{what}: {c.summary()}{note}", "certificate": c}


def certify_theorem2(kg: kinematic.SaturatedGains, rho: float, e_half, eta_half: float, v_r, omega_r, *,
                     unit_slope: bool = True, options: dict | None = None, worst: dict | None = None) -> dict:
    """Theorem 2's (4.33), V1' + rho V1 <= 0, certified over the box of :func:`theorem2`, the equilibrium set
    e = eta = 0 (any reference velocity) left out."""
    ew, hw = np.asarray(e_half, float), float(eta_half)
    g, z, _ = theorem2_decay(kg, rho, unit_slope)
    lo = np.concatenate([-ew, np.full(3, -hw), [v_r[0], omega_r[0]]])
    hi = np.concatenate([ew, np.full(3, hw), [v_r[1], omega_r[1]]])
    return certified(g, z, THEOREM2_STATE, lo, hi, equilibrium=[0.0] * 6 + [None, None],
                     what=f"(4.33) V1' + rho V1 <= 0 with rho = {rho:.4g}", options=options, worst=worst)


def certify_theorem4(kg: kinematic.SaturatedGains, rho: float, humans, e_half, eta_half: float, x_box, y_box, v_r,
                     omega_r, *, options: dict | None = None, worst: dict | None = None) -> dict:
    """Theorem 4's (5.20)/(5.22), V1' + rho V1 <= 0, certified over the box of :func:`theorem4` outside the zones:
    what is certified is min(V1' + rho V1, g_k - delta_k) <= 0 over the whole box, so that wherever every barrier g_k
    of (5.9) (at the robot and at the reference) exceeds delta_k = ``radius`` R_k^2 the inequality holds; a
    counterexample has every g_k > delta_k.  The shell 0 < g_k <= delta_k is left out (V1 has 1/g_k: no interval
    bound holds up to the boundary), and so is the equilibrium set e = eta = 0 (any pose and reference velocity)."""
    ew, hw = np.asarray(e_half, float), float(eta_half)
    decay, z, inside, _ = theorem4_inequality(kg, rho, humans, None)
    frac = float({**CERTIFY, **(options or {})}["radius"])
    deltas = [frac * h.radius**2 for h in humans] * 2          # the robot's barriers, then the reference's
    g = decay if inside is None else ca.fmin(decay, ca.mmin(inside - ca.DM(deltas)))
    lo = np.concatenate([-ew, np.full(3, -hw), [x_box[0], y_box[0], -np.pi, v_r[0], omega_r[0]]])
    hi = np.concatenate([ew, np.full(3, hw), [x_box[1], y_box[1], np.pi, v_r[1], omega_r[1]]])
    shell = (f" where every zone's barrier g_k exceeds {frac:g} R_k^2 at the robot and at the reference"
             if humans else "")
    return certified(g, z, THEOREM4_STATE, lo, hi, equilibrium=[0.0] * 6 + [None] * 5,
                     what=f"(5.20) V1' + rho V1 <= 0 with rho = {rho:.4g}{shell}", options=options, worst=worst)


def certify_theorem1(terms, lower, upper, *, tolerance: float = 1e-9, options: dict | None = None) -> list[dict]:
    """Theorem 1's W' = -z'Kz (3.42) rests on an exact cancellation of the adaptation terms, which interval
    bounds cannot see (the terms cancel on the whole box, not at a point); so what is certified is the identity to
    a named tolerance, |W' + z'Kz| <= ``tolerance`` W(corner) on the box, as two inequalities (W' <= -z'Kz then
    follows from it and K > 0, which the gain check proves in closed form)."""
    from ricl.verify.parts.arm_trial import THEOREM1_STATE

    W_dot, z, W, zKz, _ = terms
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    corner = np.where(np.abs(lo) > np.abs(hi), lo, hi)
    tol = tolerance * float(ca.Function("W", [z], [W])(corner))
    what = f"(3.42) |W' + z'Kz| <= {tol:.3g} (a {tolerance:g} of W at the box's corner)"
    return [certified(sign * (W_dot + zKz) - tol, z, list(THEOREM1_STATE), lo, hi,
                      what=f"{what}, {'upper' if sign > 0 else 'lower'} side", options=options) for sign in (1, -1)]


# -- Theorem 1 ---------------------------------------------------------------------------------
def theorem1_box(reg: dict, q0, psi) -> tuple[np.ndarray, np.ndarray]:
    """The box of :data:`THEOREM1` around the start ``q0`` (None: any q1, the elbow-up side) for the true
    weights ``psi``, in the order of :func:`ricl.verify.parts.arm_trial.theorem1_terms`'s z."""
    side = 1.0 if q0 is None or q0[1] >= 0 else -1.0
    q1 = reg["q1"] or ([-np.pi, np.pi] if q0 is None else [q0[0] - 1.0, q0[0] + 1.0])
    q2 = reg["q2"] or sorted([side * 0.2, side * (np.pi - 0.2)])
    half = np.concatenate([[reg["qd"]] * 2, [reg["x_l"]] * 2, reg["psi"] * np.abs(psi), [reg["x_r"]] * 2])
    return np.concatenate([[q1[0], q2[0]], -half]), np.concatenate([[q1[1], q2[1]], half])


def theorem1(terms, lower, upper, *, samples: int = 4096, searches: int = 8, seed: int = 0) -> Check:
    """Theorem 1's inequality W' <= 0 ((3.36), (3.42)) over the box ``lower <= z <= upper`` of
    :func:`ricl.verify.parts.arm_trial.theorem1_terms` (``terms`` = its return value).

    Searched as h = (W' - 1e-9 (z'Kz + |z'Y Psi~|)) / (W + eps), eps = 1e-12 W at the box's corner: W' may
    exceed 0 only by round-off of the terms that cancel in (3.42) (W' = -z'Kz makes h < 0).  Holds when
    max h <= 0.  The detail gives max W' / (W + eps) and the identity (3.42), max |W' + z'Kz| / (W + eps),
    over the samples."""
    from ricl.verify.parts.arm_trial import THEOREM1_STATE

    W_dot, z, W, zKz, cross = terms
    names = list(THEOREM1_STATE)
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    corner = np.where(np.abs(lo) > np.abs(hi), lo, hi)
    eps = 1e-12 * max(float(ca.Function("W", [z], [W])(corner)), 1e-300)
    h = (W_dot - 1e-9 * (zKz + ca.fabs(cross))) / (W + eps)
    res = search(h, z, names, lo, hi, samples=samples, searches=searches, seed=seed,
                 also=ca.vertcat(W_dot / (W + eps), ca.fabs(W_dot + zKz) / (W + eps)))
    rate, ident = res.sampled
    where = ", ".join(f"{k} = {v:.4g}" for k, v in res.state.items())
    detail = (f"max of (W' - 1e-9 (z'Kz + |z'Y Psi~|)) / (W + {eps:.2g}) over {res.region_text()}: {res.worst:.4g} "
              f"1/s at {where} (needs <= 0: W' > 0 only within round-off of the terms (3.42) cancels); max W' / W "
              f"on the samples {rate:.3g} 1/s; (3.42) W' = -z'Kz to {ident:.2g} 1/s there; "
              f"{res.searched_text()}")
    return Check(-res.worst, detail, {"worst": res.worst, "max_rate": rate, "identity": ident,
                                      **{f"at_{k}": v for k, v in res.state.items()}})


# -- Theorem 2 ---------------------------------------------------------------------------------
#: the names of Theorem 2's region variables, in the order of :func:`theorem2_inequality`'s z
THEOREM2_STATE = ["e_x", "e_y", "e_theta", "eta_1", "eta_2", "eta_3", "v_r", "omega_r"]


def theorem2_inequality(kg: kinematic.SaturatedGains, rho: float, unit_slope: bool = True, eps: float = 0.0):
    """(4.33) at the state z = [e (3), eta (3), v_r, omega_r], as the decay shortfall
    h = (V1' + rho V1) / (V1 + eps) <= 0: V1 of (4.28) differentiated along the closed loop of (4.22)
    (perfect inner loop, z = z_c) with the saturated law (4.26)-(4.30) and the auxiliary system
    (4.27); h is V1'/V1 + rho where V1 >> eps.  Returns (h, z, V1)."""
    decay, z, V1 = theorem2_decay(kg, rho, unit_slope)
    return decay / (V1 + eps), z, V1


def theorem2_decay(kg: kinematic.SaturatedGains, rho: float, unit_slope: bool = True):
    """(4.33) as V1' + rho V1 <= 0 at z = [e (3), eta (3), v_r, omega_r] (see :func:`theorem2_inequality`).
    Returns (V1' + rho V1, z, V1)."""
    z = ca.SX.sym("z", 8)
    e, eta, z_r = z[0:3], z[3:6], z[6:8]
    z_c, eta_dot, _, _ = kinematic.saturated(kg, e, eta, z_r, unit_slope)
    F_e, G_e = kanayama_terms(e, z_r)
    x, x_dot = ca.vertcat(e, eta), ca.vertcat(F_e + ca.mtimes(G_e, z_c), eta_dot)
    V1 = kinematic.lyapunov(e, eta)
    return ca.jtimes(V1, x, x_dot) + rho * V1, z, V1


def theorem2(kg: kinematic.SaturatedGains, rho: float, e_half, eta_half: float, v_r, omega_r, *,
             samples: int = 4096, searches: int = 8, seed: int = 0, unit_slope: bool = True,
             shrink: bool = True) -> Check:
    """Theorem 2's inequality (4.33) over |e_i| <= e_half_i, |eta_i| <= eta_half, v_r and omega_r in
    their intervals; holds when (V1' + rho V1)/V1 <= 1e-9 rho everywhere searched (V1 floored at 1e-9 of
    its value at the box's corner).  Where it fails (and ``shrink``), the largest scale of the error box
    (e and eta together) with no violation found (:func:`shrunk`)."""
    ew, hw = np.asarray(e_half, float), float(eta_half)
    eps = _floor(ew, hw)
    h, z, V1 = theorem2_inequality(kg, rho, unit_slope, eps)
    lo = np.concatenate([-ew, np.full(3, -hw), [v_r[0], omega_r[0]]])
    hi = np.concatenate([ew, np.full(3, hw), [v_r[1], omega_r[1]]])
    res = search(h, z, THEOREM2_STATE, lo, hi, samples=samples, searches=searches, seed=seed)
    check = _decay_check(res, rho, "", ca.Function("V1", [z], [V1]), eps)
    if not shrink:
        return check
    return shrunk(check, lambda f: theorem2(kg, rho, f * ew, f * hw, v_r, omega_r, samples=_fewer(samples),
                                            searches=min(searches, 1), seed=seed, unit_slope=unit_slope,
                                            shrink=False), "the error box (e and eta)")


def _fewer(samples: int) -> int:
    """The samples of a bisection step of :func:`shrunk`: a quarter of the check's (at least 256)."""
    return max(samples // 4, min(samples, 256))


def shrunk(check: Check, at, what: str, steps: int = 5) -> Check:
    """``check`` with, where it fails, the largest fraction of ``what`` at which ``at(fraction)`` finds no
    violation (:func:`largest`, ``steps`` bisections; each step searches with :func:`_fewer` samples and
    one IPOPT search) in its detail and numbers (``largest_fraction``)."""
    if check.margin >= 0:
        return check
    frac, _ = largest(at, steps)
    text = (f"no violation found on {frac:.3g} of {what}" if frac > 0 else
            f"a violation on every fraction of {what} down to 1/{2 ** steps}")
    return Check(check.margin, f"{check.detail}; {text}", {**check.numbers, "largest_fraction": frac})


def _floor(ew: np.ndarray, hw: float) -> float:
    """The floor on V1 in the decay shortfall: 1e-9 of V1 at the box's corner."""
    return 1e-9 * 0.5 * (float(ew @ ew) + 3 * hw**2)


def _decay_check(res: RegionResult, rho: float, where_too: str, V1: ca.Function, eps: float) -> Check:
    """The claim's Check of a decay shortfall search: holds when max (V1' + rho V1)/(V1 + eps) <= 1e-9 rho.
    The detail gives V1'/V1 itself at the worst state (unfloored)."""
    tol = 1e-9 * rho
    where = ", ".join(f"{k} = {v:.4g}" for k, v in res.state.items())
    v1 = float(V1(list(res.state.values())))
    rate = res.worst * (v1 + eps) / v1 - rho if v1 > 0 else float("nan")
    detail = (f"max of (V1' + rho V1) / (V1 + {eps:.2g}) (rho = {rho:.4g}; tolerance {tol:.2g}) over "
              f"{res.region_text()}{where_too}: {res.worst:.4g}, at {where}, where V1 = {v1:.3g} and "
              f"V1' = {rate:.4g} V1 against -rho V1; {res.searched_text()}")
    return Check(tol - res.worst, detail, {"worst": res.worst, "rho": rho, "rate": rate,
                                            **{f"at_{k}": v for k, v in res.state.items()}})


# -- Theorem 3 ---------------------------------------------------------------------------------
def theorem3(terms, names, lower, upper, *, samples: int = 4096, searches: int = 8, seed: int = 0) -> Check:
    """(4.42) over the box: ``terms`` = (g, z, scale) of :func:`ricl.verify.parts.tracking.theorem3_terms`, with
    g = V2' + e_z'K e_z - eps(t) <= 0; searched as g / scale (scale = e_z'K e_z + eps > 0), holds when
    its max is <= 1e-9."""
    g, z, scale = terms
    res = search(g / scale, z, names, lower, upper, samples=samples, searches=searches, seed=seed)
    at = ca.Function("terms", [z], [g, scale])(list(res.state.values()))
    where = ", ".join(f"{k} = {v:.4g}" for k, v in res.state.items())
    detail = (f"max of (V2' + e_z'K e_z - eps) / (e_z'K e_z + eps) (tolerance 1e-9) over {res.region_text()}: "
              f"{res.worst:.4g}, at {where}, where V2' + e_z'K e_z - eps = {float(at[0]):.4g} W against "
              f"e_z'K e_z + eps = {float(at[1]):.4g} W; {res.searched_text()}")
    return Check(1e-9 - res.worst, detail, {"worst": res.worst, **{f"at_{k}": v for k, v in res.state.items()}})


# -- Theorem 5 ---------------------------------------------------------------------------------
def theorem5(terms, names, lower, upper, radius: float, directions: int, *, samples: int = 4096, searches: int = 8,
             seed: int = 0, steps: int = 5) -> Check:
    """(5.57) over the box, the last ``directions`` coordinates the weight-error coordinates alpha in
    [-1/sqrt K, 1/sqrt K]: ``terms`` = (g, z, scale) of
    :func:`ricl.verify.parts.neural_region.theorem5_terms` for the slice W_hat - W* = radius sum alpha_k d_k,
    with g = V3' + rho2 V3 - varsigma2 <= 0; searched as g / scale, holds when its max is <= 1e-9.  Where it
    fails, the largest radius (a fraction of ``radius``, by bisection) with no violation found: the alpha box
    scaled by that fraction, the same expressions."""
    g, z, scale = terms
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    ratio = g / scale   # one expression for every box of the bisection (its solver is built once)

    def at(frac: float, n_search: int, n_samples: int) -> RegionResult:
        k = len(lo) - directions
        box = [np.concatenate([b[:k], frac * b[k:]]) for b in (lo, hi)]
        return search(ratio, z, names, *box, samples=n_samples, searches=n_search, seed=seed)

    res = at(1.0, searches, samples)
    vals = ca.Function("terms", [z], [g, scale])(list(res.state.values()))
    where = ", ".join(f"{k} = {v:.4g}" for k, v in res.state.items())
    detail = (f"max of (V3' + rho2 V3 - varsigma2) / (rho2 V3 + varsigma2) (tolerance 1e-9) over {res.region_text()} "
              f"(alpha: the weight error W_hat - W* = {radius:.4g} sum alpha_k d_k): {res.worst:.4g}, at {where}, "
              f"where V3' + rho2 V3 - varsigma2 = {float(vals[0]):.4g} against rho2 V3 + varsigma2 = "
              f"{float(vals[1]):.4g}; {res.searched_text()}")
    numbers = {"worst": res.worst, "radius": radius, **{f"at_{k}": v for k, v in res.state.items()}}
    return shrunk(Check(1e-9 - res.worst, detail, numbers), lambda f: Check(
        1e-9 - at(f, min(searches, 1), _fewer(samples)).worst, ""), f"the weight-error radius {radius:.4g}", steps)


# -- Theorem 4 ---------------------------------------------------------------------------------
#: the names of Theorem 4's region variables, in the order of :func:`theorem4_inequality`'s z
THEOREM4_STATE = ["e_x", "e_y", "e_theta", "eta_1", "eta_2", "eta_3", "x", "y", "theta", "v_r", "omega_r"]


def theorem4_inequality(kg: kinematic.SaturatedGains, rho: float, humans, eps: float | None = 0.0):
    """(5.20)/(5.22) at z = [e (3), eta (3), p (3), v_r, omega_r] (static zones, t = 0): the decay
    shortfall h = (V1' + rho V1)/(V1 + eps) <= 0 of the barrier Lyapunov function (5.11) (``eps`` None:
    V1' + rho V1 itself), differentiated along e' = F_e + G_e z_c (4.22), p' = H(theta) z_c and eta' of (5.12)
    with the law (5.12)-(5.17) (perfect inner loop).  Returns (h, z, g, V1): g the barriers g_k of (5.9) at the
    robot and at the reference xi_r = xi + R(theta)' [e_x, e_y] (Assumption 1), all > 0 in the region."""
    from ricl.ocp.unicycle import H_matrix

    z = ca.SX.sym("z", 11)
    e, eta, p, z_r = z[0:3], z[3:6], z[6:9], z[9:11]
    t = ca.SX.sym("t")          # the law differentiates the barriers in t; evaluated at t = 0 below
    gs = [h.g(p[0:2], t) for h in humans]
    z_c, eta_dot, _, _ = kinematic.barrier_lyapunov(kg, t, p, e, eta, z_r, gs)
    F_e, G_e = kanayama_terms(e, z_r)
    x = ca.vertcat(e, eta, p)
    x_dot = ca.vertcat(F_e + ca.mtimes(G_e, z_c), eta_dot, ca.mtimes(H_matrix(p[2]), z_c))
    V1 = kinematic.barrier_lyapunov_candidate(e, eta, gs)
    decay = ca.jtimes(V1, x, x_dot) + ca.jacobian(V1, t) + rho * V1
    h = decay if eps is None else decay / (V1 + eps)
    h0, V10 = (ca.substitute(a, t, 0) for a in (h, V1))
    c, s_ = ca.cos(p[2]), ca.sin(p[2])
    xi_r = p[0:2] + ca.vertcat(c * e[0] - s_ * e[1], s_ * e[0] + c * e[1])
    inside = ca.vertcat(*gs, *[h.g(xi_r, t) for h in humans])
    return h0, z, ca.substitute(inside, t, 0) if gs else None, V10


def theorem4(kg: kinematic.SaturatedGains, rho: float, humans, e_half, eta_half: float, x_box, y_box, v_r,
             omega_r, *, samples: int = 4096, searches: int = 8, seed: int = 0, shrink: bool = True) -> Check:
    """Theorem 4's inequality over |e_i| <= e_half_i, |eta_i| <= eta_half, the position box outside
    every zone, any heading, v_r and omega_r in their intervals (tolerance and ``shrink`` as
    :func:`theorem2`)."""
    ew, hw = np.asarray(e_half, float), float(eta_half)
    eps = _floor(ew, hw)
    h, z, gs, V1 = theorem4_inequality(kg, rho, humans, eps)
    lo = np.concatenate([-ew, np.full(3, -hw), [x_box[0], y_box[0], -np.pi, v_r[0], omega_r[0]]])
    hi = np.concatenate([ew, np.full(3, hw), [x_box[1], y_box[1], np.pi, v_r[1], omega_r[1]]])
    res = search(h, z, THEOREM4_STATE, lo, hi, samples=samples, searches=searches, seed=seed, inside=gs)
    check = _decay_check(res, rho, ", the robot and the reference outside every zone (V1 of (5.11), Assumption 1)",
                         ca.Function("V1", [z], [V1]), eps)
    if not shrink:
        return check
    return shrunk(check, lambda f: theorem4(kg, rho, humans, f * ew, f * hw, x_box, y_box, v_r, omega_r,
                                            samples=_fewer(samples), searches=min(searches, 1), seed=seed,
                                            shrink=False),
                  "the error box (e and eta)")
