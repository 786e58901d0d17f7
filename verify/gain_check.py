"""``ricl check``: the closed-form gain conditions the thesis states for each controller, the
tighter ones its own proofs imply where they differ, and the preconditions on an initial state.

Input (TOML/JSON): ``controller`` (a name from ``ricl.controllers.available()``), a ``[gains]`` table
with that controller's parameter names (a scalar stands for kI wherever the thesis writes kI),
and, where a condition needs them, ``[state]`` (``initial_pose``, ``z0``) and the
``[environment]``, ``[reference]``, ``[weights]`` tables of ``ricl adp`` (impedance adaptation).
Each condition: ``{id, equations, holds, margin, detail, kind}``. A strict inequality (x > 0, a
positive definite matrix) holds only when its margin is > 0, so it fails at equality; a non-strict
one (x >= 0) when the margin is >= 0. Positive definiteness is judged relative to the matrix's scale,
and numbers that overflow or underflow double precision are refused by name. ``kind`` is
``required`` (a condition the proof needs: any failure fails the check) or ``finding`` (the thesis's
printed form of a condition where it differs from what its proof needs: reported, never failing).
``redundant-impedance`` (a URDF arm: ``arm``, ``base``, ``tip``, ``q0``) adds that the tip's Jacobian at q0
has full row rank 3, which the joint-space law's J+ needs.

A ``[region]`` table (or ``ricl check --region``) adds the search of the proof's key inequality over a
region (:mod:`ricl.verify.region`), a required condition whose worst state is the counterexample:
``saturated-kinematic`` Theorem 2's (4.33) over errors, auxiliary states and reference velocities (``e``,
``eta``, ``v_r``, ``omega_r``); ``adaptive-impedance`` Theorem 1's W' <= 0 over joints, rates, x_l, the
weight-error box and x_r (``q1``, ``q2``, ``qd``, ``x_l``, ``x_r``, ``psi``), without an environment force;
``blf-kinematic`` Theorem 4's (5.20), ``robust-dynamic`` Theorem 3's (4.42) and ``neural-dynamic`` Theorem
5's (5.57) on the loops of ch5-kobuki, ch4-tracking and ch5-sim with the given gains (the keys of those
scenarios' ``region`` tables).  Every one takes ``samples`` (a power of two) and ``searches``.
"""

from __future__ import annotations

import importlib
from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import kinematic
from ricl.controllers.reference_adaptation import ALL_LEARNERS
from ricl.controllers.specs import SPECS
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.verify import config, region, schema
from ricl.verify.schema import Field, integer, interval

#: a matrix is positive definite when lambda_min > PD_RTOL * max |lambda|
PD_RTOL = 1e-12
KINDS = ("required", "finding")


@dataclass
class Condition:
    id: str
    equations: str
    holds: bool
    margin: float | None
    detail: str
    kind: str = "required"

    def as_dict(self) -> dict:
        d = asdict(self)
        d["margin"] = None if self.margin is None or not np.isfinite(self.margin) else float(self.margin)
        return d


def _cond(id_, eq, margin, detail, *, strict: bool = True, kind: str = "required") -> Condition:
    """A condition with ``margin`` > 0 (``strict``) or >= 0 to hold; a non-finite margin fails."""
    m = float(margin)
    holds = bool(np.isfinite(m) and (m > 0 if strict else m >= 0))
    return Condition(id_, eq, holds, m, detail, kind)


def _matrix(name, value, n):
    a = validate.numbers(f"gains.{name}", value)
    if not np.all(np.isfinite(a)):
        raise InputError(f"gains.{name}", f"entries must be finite; got {a.tolist()}")
    if a.ndim == 0:
        return float(a) * np.eye(n)
    if a.shape != (n, n):
        raise InputError(f"gains.{name}", f"must be a scalar (for kI) or {n}x{n}; got shape {a.shape}")
    return a


def _pd_margin(name, a) -> float:
    """lambda_min of the symmetric part, less PD_RTOL times the largest |lambda|: > 0 exactly when the
    matrix is positive definite relative to its own scale."""
    lam = np.linalg.eigvalsh(0.5 * a + 0.5 * a.T)   # (halves first: a + a' may overflow)
    if not np.all(np.isfinite(lam)):
        raise InputError(f"gains.{name}", "its eigenvalues overflow double precision; scale the gains down")
    return float(lam.min() - PD_RTOL * np.abs(lam).max())


def _positive(id_, eq, name, value, what="> 0") -> Condition:
    v = np.atleast_1d(validate.numbers(f"gains.{name}", value))
    return _cond(id_, eq, float(v.min()), f"{name} = {v.tolist() if v.size > 1 else float(v[0])} (needs {what})")


def _pd(id_, eq, name, value, n) -> Condition:
    a = _matrix(name, value, n)
    m = _pd_margin(name, a)
    lam_min = float(np.linalg.eigvalsh(0.5 * a + 0.5 * a.T).min())
    return _cond(id_, eq, m, f"lambda_min({name}) = {lam_min:.4g} (needs > 0, relative to the matrix's scale)")


# -- kinematic controllers (4.33)/(4.34), (5.20)/(5.21) ------------------------------------------
def _kinematic(g: dict, state: dict, blf: bool) -> tuple[list, dict]:
    eq_print, eq_proof = ("(5.21)", "(5.20)") if blf else ("(4.34)", "(4.33)")
    L1, L2, L3 = (_matrix(k, g[k], 3) for k in ("L1", "L2", "L3"))
    conds = [_pd(f"{k}-positive-definite", "(4.27)" if k != "L2" else "(4.30)", k, g[k], 3) for k in ("L1", "L2")]
    conds += [_positive("chi-positive", "(4.27)", "chi", g["chi"]),
              _positive("limits-positive", "(4.24)", "[v_max, omega_max]", [g["v_max"], g["omega_max"]])]
    extra = {}
    for factor, eq, label in ((1.0, eq_print, "as printed"), (0.5, eq_proof, "implied by the proof (factor 0.5)")):
        r = kinematic.rho_condition(L1, L2, L3, factor=factor)
        if r["holds"]:
            lo, hi = r["sigma_interval"]
            detail = (f"{label}: L1 - {factor:g} sigma^-1 L3'L3 > 0 and L2 - {factor:g} sigma I > 0 for sigma in "
                      f"({lo:.4g}, {hi:.4g}); best sigma = {r['sigma_best']:.4g}, rho = {r['rho']:.4g}")
        else:
            detail = (f"{label}: no sigma > 0 makes both L1 - {factor:g} sigma^-1 L3'L3 and L2 - {factor:g} sigma I "
                      f"positive definite (best rho = {r['rho']:.4g}); raise L1 or L2 or lower L3 (scalar gains: "
                      f"needs {factor:g}^2 L3^2 < L1 L2)")
        conds.append(_cond(f"gains-{eq.strip('()')}", eq, r["rho"] if r["holds"] else min(r["rho"], -1e-300), detail,
                           kind="finding" if factor == 1.0 else "required"))
        extra[{1.0: "printed", 0.5: "proof"}[factor]] = r
    proof = extra["proof"]
    out = {"sigma_interval": proof["sigma_interval"], "sigma_best": proof["sigma_best"], "rho": proof["rho"],
           "printed": {k: extra["printed"][k] for k in ("holds", "sigma_interval", "sigma_best", "rho")}}
    if extra["proof"]["holds"] and not extra["printed"]["holds"]:
        out["note"] = (f"the gains fail {eq_print} as printed (a typo of the thesis, reported as a finding) but "
                       f"satisfy {eq_proof}, which is what the proof of V1' <= -rho V1 uses (docs/deviations.md)")
    if blf:
        conds += _blf_precondition(g, state)
    return conds, out


_SEED = {"region.seed": Field(None, "seed of the region check's Sobol samples", integer(0))}
#: Theorem 2's default region: the error box of ch4-tracking's check, and the sine reference of (4.46)
THEOREM2 = ({**region.THEOREM2, "v_r": [0.1, 0.1 * float(np.sqrt(2))], "omega_r": [-0.1, 0.1], "seed": 0},
            {**region.THEOREM2_FIELDS, **_SEED,
             "region.v_r": Field("m/s", "Theorem 2's region check: v_r in [low, high]", interval),
             "region.omega_r": Field("rad/s", "Theorem 2's region check: omega_r in [low, high]", interval)})
#: Theorem 1's default region: any q1, the elbow-up side, no environment force (it cancels in W' = -z'Kz)
THEOREM1 = ({**region.THEOREM1, "seed": 0}, {**region.THEOREM1_FIELDS, **_SEED})


def _theorem2_region(g: dict, reg: dict, extra: dict) -> Condition:
    """(4.33) over the region ``reg``; the worst state lands in ``extra``."""
    rho = extra.get("rho")
    if rho is None or not rho > 0:
        return _cond("region-4.33", "(4.28)-(4.33)", -1.0, "(4.33) admits no sigma with rho > 0: no inequality "
                     "to search", strict=False)
    kg = kinematic.SaturatedGains.from_table(g, g["v_max"], g["omega_max"])
    c = region.theorem2(kg, rho, reg["e"], reg["eta"], reg["v_r"], reg["omega_r"], samples=int(reg["samples"]),
                        searches=int(reg["searches"]), seed=int(reg["seed"]))
    if "certify" in extra:
        extra["certificates"] = [region.certify_theorem2(kg, rho, reg["e"], reg["eta"], reg["v_r"], reg["omega_r"],
                                                         options=extra["certify"], worst=_worst(c))]
    return _region_condition("region-4.33", "(4.28)-(4.33)", c, extra)


def _theorem1_region(g: dict, reg: dict, extra: dict) -> Condition:
    """W' <= 0 of Theorem 1 over the region ``reg`` (no environment force)."""
    from ricl.controllers.impedance import gains as impedance_gains
    from ricl.ocp.arm import resolve
    from ricl.verify.parts.arm_trial import theorem1_terms

    arm = resolve(g["arm"])
    ig = impedance_gains(*(_matrix(k, g[k], 2) for k in ("M_D", "C_D", "G_D", "K")), _matrix("Gamma_psi",
                         g["Gamma_psi"], 5))
    lo, hi = region.theorem1_box(reg, None, arm.psi)
    terms = theorem1_terms(arm, ig, lambda x: ca.DM.zeros(2), np.zeros(2))
    c = region.theorem1(terms, lo, hi, samples=int(reg["samples"]), searches=int(reg["searches"]),
                        seed=int(reg["seed"]))
    if "certify" in extra:
        extra["certificates"] = region.certify_theorem1(terms, lo, hi, options=extra["certify"])
    return _region_condition("region-3.42", "(3.36)-(3.42)", c, extra)


def _worst(c) -> dict:
    """The falsifier's worst state by name (its ``at_*`` numbers): the first candidate counterexample to certify."""
    return {k[3:]: v for k, v in c.numbers.items() if k.startswith("at_")}


def _region_condition(id_: str, eq: str, c, extra: dict) -> Condition:
    extra["region"] = {"worst": c.numbers["worst"],
                       "state": {k[3:]: v for k, v in c.numbers.items() if k.startswith("at_")},
                       "largest_fraction": 1.0 if c.margin >= 0 else c.numbers.get("largest_fraction")}
    return _cond(id_, eq, c.margin, c.detail, strict=False)


#: the parts whose loops the region checks run on, and the scenario whose parameters each part's are
LOOPS = {"barrier_loop": "ch5-kobuki", "tracking": "ch4-tracking", "neural_region": "ch5-sim"}


def _loop_region(part: str, eq: str, sets):
    """A region check run on an experiment's own loop: the parameters of ``ricl.verify.parts.<part>`` (those of
    the scenario ``LOOPS[part]``) with the gains set by ``sets(gains)`` (dotted key -> value) and the ``[region]``
    table's keys as ``region.<key>``; the check is the part's ``region_check(cfg)``."""
    loop = LOOPS[part]

    def run(g: dict, reg: dict, extra: dict) -> Condition:
        mod = importlib.import_module(f"ricl.verify.parts.{part}")
        assignments = [f"{k}={config.set_text(v)}" for k, v in {**sets(g), **{f"region.{k}": v for k, v in
                                                                            reg.items()}}.items()]
        try:
            cfg = schema.resolve(mod.SCHEMA, mod.FIELDS, assignments)
        except InputError as exc:
            field = exc.field if exc.field.startswith("region.") else f"gains ({exc.field} of {loop})"
            raise InputError(field, exc.message) from None
        c = mod.region_check(cfg)
        if "certify" in extra:
            extra["certificates"] = [mod.certify_check(cfg, extra["certify"], worst=_worst(c))]
        return _region_condition(f"region-{eq}", f"({eq}), on {loop}'s loop", c, extra)
    return run


def _blf_sets(g: dict) -> dict:
    humans = _humans(g)
    if not all(h.motion.at_rest() for h in humans):
        raise InputError("gains.humans", "the region check takes the zones at rest: give every human velocity [0, 0]")
    return {**{f"gains.{k}": g[k] for k in ("L1", "L2", "L3", "chi")}, "v_max": g["v_max"],
            "omega_max": g["omega_max"], "humans": g.get("humans") or []}


#: the ``[certify]`` table's keys (defaults: :data:`ricl.verify.region.CERTIFY`)
CERTIFY_FIELDS = {
    "certify.time_limit": Field("s", "the most seconds the branch and bound spends on each inequality",
                                lambda key, v: validate.positive(key, v)),
    "certify.radius": Field("1", "the ball left out around the equilibrium, as a fraction of the region's smallest "
                                 "half-width there", lambda key, v: validate.positive(key, v)),
    "certify.band": Field("m", "cbf-unicycle: the band [h_lo, h_hi] of the look-ahead point's barrier over which "
                               "the QP's feasibility without slack is certified", lambda key, v: validate.vector(
                                   key, v, 2)),
}


_NEURAL = ("L_ez", "c", "Gamma", "Lambda", "gamma", "beta", "s_M", "s_P", "mu", "floor", "nodes", "low", "high",
           "init_scale")


def _defaults(part: str) -> tuple[dict, dict]:
    """The ``region`` table's defaults and fields of ``ricl.verify.parts.<part>`` (for a check on its loop)."""
    mod = importlib.import_module(f"ricl.verify.parts.{part}")
    return dict(mod.SCHEMA["region"]), {k: f for k, f in mod.FIELDS.items() if k.startswith("region.")}


def _robust_sets(g: dict) -> dict:
    return {f"gains.{k}": g[k] for k in ("K", "b", "a0", "decay")}


def _neural_sets(g: dict) -> dict:
    return {"k_a": list(g["k_a"]), "seed": g["seed"], **{f"neural.{k}": g[k] for k in _NEURAL}}


#: the region checks of ``[region]`` / ``--region``: controller -> (defaults, fields, check), or (part, check)
#: where the law is checked on an experiment's loop (its robot, reference and kinematic law, the region's defaults)
REGIONS = {
    "saturated-kinematic": (*THEOREM2, _theorem2_region),
    "adaptive-impedance": (*THEOREM1, _theorem1_region),
    "blf-kinematic": ("barrier_loop", _loop_region("barrier_loop", "5.20", _blf_sets)),
    "robust-dynamic": ("tracking", _loop_region("tracking", "4.42", _robust_sets)),
    "neural-dynamic": ("neural_region", _loop_region("neural_region", "5.57", _neural_sets)),
}


def _humans(g: dict) -> list:
    from ricl.ocp.proxemics import humans_from_tables

    return humans_from_tables(g.get("humans") or [], "gains.humans")


def _blf_precondition(g: dict, state: dict) -> list:
    humans = _humans(g)
    if "initial_pose" not in state or not humans:
        return []
    xi = np.asarray(state["initial_pose"], float)[:2]
    out = []
    for i, h in enumerate(humans):
        gi = float(h.g(ca.DM(xi), 0.0))
        out.append(_cond(f"precondition-g0-human{i}", "(5.9), Theorem 4", gi,
                         f"g(xi(0)) = {gi:.4g} for human {i} (needs > 0: the robot starts outside the zone)"))
    return out


# -- the others --------------------------------------------------------------------------------
def _impedance_target(g: dict, m: int) -> tuple[list, dict]:
    """M_D positive definite (3.25) and the factorisation (3.26) of the m x m target impedance."""
    from ricl.controllers.impedance import factorise

    M, C, G = (_matrix(k, g[k], m) for k in ("M_D", "C_D", "G_D"))
    conds = [_pd("M_D-positive-definite", "(3.25)", "M_D", M, m)]
    if not conds[0].holds:
        return conds, {}
    with np.errstate(all="ignore"):
        K_C, K_G = np.linalg.solve(M, C), np.linalg.solve(M, G)
    for label, K in (("K_C = M_D^-1 C_D", K_C), ("K_G = M_D^-1 G_D", K_G)):
        if not np.all(np.isfinite(K)) or np.any((K != 0) & (np.abs(K) < np.finfo(float).tiny)):
            raise InputError("gains.M_D", f"{label} over- or underflows double precision (M_D, C_D, G_D differ in "
                             "scale by more than a double holds); give them in compatible units")
    # scalar-like test of the discriminant along each eigen-direction of K_C (K_C, K_G commuting)
    disc = float(np.min(np.linalg.eigvals(K_C @ K_C - 4 * K_G).real))
    try:
        Lam, Gam = factorise(K_C, K_G)
        pd = min(_pd_margin("M_D", Lam), _pd_margin("M_D", Gam))
        conds.append(_cond("factorisation", "(3.26)", max(disc, 0.0) if pd > 0 else min(pd, -1e-300),
                           f"Lambda + Gamma = K_C, Lambda Gamma = K_G with Lambda = {np.diag(Lam).tolist()}, "
                           f"Gamma = {np.diag(Gam).tolist()} (needs both positive definite)", strict=False))
        extra = {"Lambda": Lam.tolist(), "Gamma": Gam.tolist()}
    except InputError as e:
        conds.append(_cond("factorisation", "(3.26)", min(disc, -1e-300),
                           f"no positive definite Lambda, Gamma: {str(e).split(': ', 1)[1]} (scalar target: needs "
                           "C_D^2 >= 4 M_D G_D, an over- or critically damped impedance)", strict=False))
        extra = {}
    return conds, extra


def _impedance(g: dict, state: dict) -> tuple[list, dict]:
    conds, extra = _impedance_target(g, 2)
    gains = [_pd("K-positive-definite", "(3.34)", "K", g["K"], 2),
             _pd("Gamma_psi-positive-definite", "(3.35)", "Gamma_psi", g["Gamma_psi"], 5)]
    return conds[:1] + gains + conds[1:], extra


def _redundant(g: dict, state: dict) -> tuple[list, dict]:
    """The joint-space reading of (3.25)-(3.35) on a URDF arm: the 3 x 3 target, K_q and Gamma_psi positive
    definite, and J(q0) of full row rank (J+ = J'(JJ')^-1 exists at the posture q0)."""
    from ricl.ocp.urdf import load

    arm = load(g["arm"], g["base"], g["tip"], field="gains.arm")
    q0 = np.zeros(arm.n) if g["q0"] is None else validate.vector("gains.q0", g["q0"], arm.n)
    conds, extra = _impedance_target(g, 3)
    conds[1:1] = [_pd("K_q-positive-definite", "joint-space (3.34)", "K_q", g["K_q"], arm.n),
                  _pd("Gamma_psi-positive-definite", "(3.35)", "Gamma_psi", g["Gamma_psi"], arm.psi.size)]
    from ricl.controllers.redundant_impedance import task_rank_margin, task_singular_values

    sv = task_singular_values(arm, q0)
    conds.append(_cond("task-rank", "J+ = J'(JJ')^-1", task_rank_margin(sv), f"the tip's Jacobian at q0 ({arm.n} "
                       "joints) has singular values "
                       f"{np.round(sv, 6).tolist()} (needs 3 above 1e-9 of the largest)"))
    return conds, extra


def _reference(g: dict, state: dict) -> tuple[list, dict]:
    conds, extra = [], {}
    learner = g.get("learner", "algorithm1")
    if learner not in ALL_LEARNERS:
        raise InputError("gains.learner", f"must be one of {', '.join(ALL_LEARNERS)}; got {learner!r}")
    if learner != "algorithm1" and "sigma" not in g:
        extra["note"] = (f"no closed-form condition applies to the {learner} learner: it chooses each run from "
                         "the runs measured so far; (3.21)-(3.22) bound Algorithm 1's rate sigma")
    if learner == "algorithm1":
        eta = float(g.get("eta", 1.0))
        conds.append(_cond("rate-algorithm1", "(3.21)-(3.22)", 1.0 - abs(1.0 - eta),
                           f"Algorithm 1 picks sigma_k = eta s_k/(m |g_k|), so |1 - g sigma| = |1 - eta| = "
                           f"{abs(1 - eta):.4g} (needs < 1 when the signs are right: 0 < eta < 2)"))
    if "sigma" in g:
        sig = np.atleast_1d(np.asarray(g["sigma"], float))
        lo = np.atleast_1d(np.asarray(g.get("gradient_lower"), float)) if "gradient_lower" in g else None
        hi = np.atleast_1d(np.asarray(g.get("gradient_upper"), float)) if "gradient_upper" in g else None
        if lo is None or hi is None:
            raise InputError("gains.gradient_lower", "a rate sigma is checked against gradient bounds: give "
                             "gradient_lower and gradient_upper (alpha_k, beta_k of (3.22))")
        if not (sig.size == lo.size == hi.size):
            raise InputError("gains.sigma", "sigma, gradient_lower and gradient_upper must have one entry per theta_k")
        if np.any(lo * hi <= 0):
            conds.append(_cond("rate-3.22", "(3.22)", -1.0, "a gradient component's sign is unknown (its bounds "
                               "straddle 0): no fixed sigma satisfies |1 - g sigma| < 1; use Algorithm 1's 2^m sign "
                               "trials"))
        else:
            s = sig * np.sign(lo)
            a, b = np.abs(np.minimum(np.abs(lo), np.abs(hi))), np.maximum(np.abs(lo), np.abs(hi))
            low, high = float(a @ s), float(b @ s)
            thesis = np.sign(lo) / (sig.size * b)
            conds.append(_cond("rate-3.22", "(3.20)-(3.22)", min(low, 2.0 - high),
                               f"g sigma ranges over [{low:.4g}, {high:.4g}] for g within the bounds (needs inside "
                               f"(0, 2)); the thesis's choice sigma_k = 1/(m beta_k) = {thesis.round(6).tolist()}"))
            extra["sigma_thesis"] = thesis.tolist()
    return conds, extra


def _adp(g: dict, state: dict, tables: dict) -> tuple[list, dict]:
    from ricl.verify import config, interaction_input

    lti = "system" in tables
    if lti:   # a user's LTI plant (`ricl adp`'s [system] and [weights] tables)
        clash = sorted({"environment", "reference", "environment_range"} & set(tables))
        if clash:
            raise InputError(clash[0], "a [system] (your LTI plant) replaces [environment] and [reference]")
        prob = interaction_input.system(config.merge({k: interaction_input.SYSTEM_SCHEMA[k] for k in (
            "system", "weights")}, {k: tables[k] for k in ("system", "weights") if k in tables}))
    else:
        if "environment" not in tables:
            raise InputError("environment", "impedance adaptation is checked on a nominal environment: give the "
                             "[environment] table of `ricl adp` (its [reference] and [weights] as `ricl adp` takes "
                             "them, defaults where absent), or a [system]")
        prob = interaction_input.problem(config.merge(interaction_input.SCHEMA, {k: tables[k] for k in (
            "environment", "reference", "weights") if k in tables}))
    A, B = np.asarray(prob.A), np.asarray(prob.B)
    p, q = A.shape[0], B.shape[1]
    if g.get("K0") is not None:
        K0 = np.atleast_2d(validate.numbers("gains.K0", g["K0"]))
    else:
        with config.within("gains", ("K0",)):
            try:
                K0 = prob.default_K0()
            except InputError as exc:   # the LTI plant's: A not Hurwitz
                raise InputError("gains.K0", exc.message) from None
    if not np.isfinite(K0).all():
        raise InputError("gains.K0", f"entries must be finite; got {K0.tolist()}")
    if K0.shape != (q, p):
        raise InputError("gains.K0", f"must be {q}x{p} (inputs x states, f = -K0 xi); got {K0.shape}")
    lam = np.linalg.eigvals(A - B @ K0)
    conds = [_cond("K0-stabilising", "(2.8), Algorithm step 1", -float(lam.real.max()),
                   f"max Re eig(A - B K0) = {lam.real.max():.4g} on the nominal {'plant' if lti else 'environment'} "
                   f"(needs < 0; {'given K0' if g.get('K0') is not None else _default_K0_text(lti)})")]
    if "environment_range" in tables:
        conds.append(_adp_range(tables, K0))
    need = p * (p + 1) // 2 + p * q
    explore, interval = float(g.get("explore_time", 2.0)), float(g.get("interval", 0.1))
    have = int(np.floor(explore / interval + 1e-9))
    conds.append(_cond("rank-intervals", "(2.11)", have - need, strict=False, detail=
                       f"{have} intervals planned (explore_time / interval) for {need} unknowns (p(p+1)/2 + pq with "
                       f"p = {p}, q = {q}); the recorded data's rank is tested again by `ricl adp`"))
    return conds, {"closed_loop_eigenvalues": [[float(v.real), float(v.imag)] for v in lam]}


def _default_K0_text(lti: bool) -> str:
    return "default K0 = 0, A being Hurwitz" if lti else "default K0: unit damping and stiffness"


def _adp_table(doc: dict) -> dict:
    """A plant file's ``[adp]`` table (``ricl adp``'s) in a check of ``impedance-adaptation``: checked whole, its
    learner parameters (:data:`ricl.verify.interaction_input.ADP_GAINS`) taken as ``[gains]`` (a key in both
    refused)."""
    from ricl.verify import config, interaction_input

    if doc["controller"] != "impedance-adaptation":
        raise InputError("adp", f"is the ADP learner's table; this file checks {doc['controller']!r}")
    adp = doc["adp"]
    if not isinstance(adp, dict):
        raise InputError("adp", "must be a table")
    interaction_input.adp_settings({"adp": config.merge(interaction_input.SCHEMA["adp"], adp, "adp.")})
    gains = dict(doc.get("gains", {})) if isinstance(doc.get("gains", {}), dict) else doc.get("gains")
    if isinstance(gains, dict):
        for k in interaction_input.ADP_GAINS:
            if adp.get(k) is not None:
                if k in gains:
                    raise InputError(f"gains.{k}", "given in [gains] and in [adp]: give it once")
                gains[k] = adp[k]
    return {**{k: v for k, v in doc.items() if k != "adp"}, "gains": gains}


def _adp_range(tables: dict, K0: np.ndarray, points: int = 5) -> Condition:
    """K0 stabilising over an interval of environments: ``[environment_range]`` gives factors
    [lo, hi] on M, C and/or G (M in [lo M, hi M], ...), checked on a grid of ``points`` per factor
    (the vertices included; stability over a box is not decided by its vertices alone)."""
    import itertools

    from ricl.verify import config, interaction_input

    axes = {k: np.linspace(lo, hi, points) for k, (lo, hi) in
            interaction_input.environment_range(tables["environment_range"]).items()}
    worst, where = -np.inf, None
    for combo in itertools.product(*axes.values()):
        env = dict(tables["environment"])
        for k, f in zip(axes, combo, strict=True):
            if env.get(k) is not None:
                env[k] = (np.asarray(env[k], float) * f).tolist()
        prob = interaction_input.problem(config.merge(interaction_input.SCHEMA, {
            "environment": env, **{k: tables[k] for k in ("reference", "weights") if k in tables}}))
        m = float(np.linalg.eigvals(np.asarray(prob.A) - np.asarray(prob.B) @ K0).real.max())
        if m > worst:
            worst, where = m, dict(zip(axes, map(float, combo), strict=True))
    return _cond("K0-stabilising-range", "(2.8) over an interval", -worst,
                 f"max Re eig(A - B K0) = {worst:.4g} over {points ** len(axes)} environments (factors {where} at the "
                 "worst); needs < 0 everywhere")


def _robust(g: dict, state: dict) -> tuple[list, dict]:
    return [_pd("K-positive-definite", "(4.39)", "K", g["K"], 2), _positive("b-positive", "(4.40)", "b", g["b"]),
            _positive("a0-positive", "(4.40), 4.4", "a0", g["a0"]),
            _positive("decay-positive", "4.4", "decay", g["decay"],
                      "> 0: a_j, sigma_j must decay for the robust terms to vanish")], {}


def _neural(g: dict, state: dict) -> tuple[list, dict]:
    L = np.broadcast_to(np.asarray(g["L_ez"], float), (2,))
    conds = [_positive(f"{k}-positive", eq, k, g[k]) for k, eq in
             (("L_ez", "(5.43)"), ("Gamma", "(5.52)"), ("Lambda", "(5.52)"), ("gamma", "(5.52)"), ("beta", "(5.52)"),
              ("k_a", "(5.28)"))]
    rho2 = float(min(2 * L.min(), g["beta"] * g["Lambda"], g["gamma"] * g["Gamma"]))
    conds.append(_cond("rho2-positive", "(5.58)", rho2, f"rho_2 = min(2 L_ez, beta Lambda, gamma Gamma) = {rho2:.4g}"))
    extra = {"rho2": rho2}
    if "W_star_bound" in g:
        B = validate.positive("gains.W_star_bound", g["W_star_bound"], allow_zero=True)
        vs2 = 4 * g["gamma"] / 2 * B**2 + 2 * g["beta"] / 2 * B**2
        extra.update({"varsigma2": vs2, "varsigma2_over_rho2": vs2 / rho2 if rho2 > 0 else None})
    if "z0" in state:
        z0, ka = np.abs(np.asarray(state["z0"], float)), np.asarray(g["k_a"], float)
        conds.append(_cond("precondition-z0", "(5.28), Theorem 5", float((ka - z0).min()),
                           f"|z(0)| = {z0.tolist()} against k_a = {ka.tolist()} (needs |z_i(0)| < k_a,i)"))
    return conds, extra


def _cbf_unicycle(g: dict, state: dict) -> tuple[list, dict]:
    conds = [_positive("gamma-positive", "class-K", "gamma", g["gamma"]),
             _positive("lookahead-positive", "ricl look-ahead", "lookahead", g["lookahead"]),
             _positive("box-positive", "command box", "[v_max, omega_max]", [g["v_max"], g["omega_max"]])]
    humans = _humans(g)
    if "initial_pose" in state and humans:
        from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter

        f = UnicycleSafetyFilter(humans, v_max=g["v_max"], omega_max=g["omega_max"], lookahead=g["lookahead"],
                                 gamma=g["gamma"])
        h = f.qp.constraints(np.asarray(state["initial_pose"], float), 0.0, f.parameters(0.0))[0]
        conds += [_cond(f"precondition-h0-human{i}", "CBF forward invariance", float(hi),
                        f"h(x(0)) = {hi:.4g} m for human {i} (needs >= 0: the look-ahead point outside the inflated "
                        "zone)", strict=False) for i, hi in enumerate(h)]
    return conds, {}


def _cbf_feasibility(g: dict, opts: dict) -> list[dict]:
    """Per zone: the QP needs no relaxation over the band of ``opts`` (:mod:`ricl.verify.certify.feasibility`),
    certified, refuted at a state, or undecided; several zones' joint feasibility is only sampled."""
    from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
    from ricl.verify.certify.feasibility import BAND_STATE, best_command_margin, certify_band

    humans = _humans(g)
    if not humans:
        return []
    f = UnicycleSafetyFilter(humans, v_max=g["v_max"], omega_max=g["omega_max"], lookahead=g["lookahead"],
                             gamma=g["gamma"])
    out = []
    for i in range(len(humans)):
        c = certify_band(f, opts["band"], human=i, time_limit=float(opts["time_limit"]))
        what = (f"human {i}: the best command in the box meets h' + gamma h >= 0 (no slack) wherever h in "
                f"[{opts['band'][0]:g}, {opts['band'][1]:g}] m, any heading and bearing")
        at = ""
        if c.counterexample is not None:
            pose = np.asarray(best_command_margin(f, i)[3](c.counterexample)).ravel()
            at = f"; the robot there: pose {np.round(pose, 4).tolist()} (the QP must relax)"
        several = "; with several zones, one command for all rows is only sampled (cbf.solver)" if len(humans) > 1 \
            else ""
        out.append(region.certificate_entry(c, BAND_STATE, what, at + several))
    return out


def _positives_only(names):
    def check(g, state):
        return [_positive(f"{k}-positive", "", k, g[k]) for k in names if g.get(k) is not None], {}
    return check


CHECKS = {
    "saturated-kinematic": lambda g, s: _kinematic(g, s, blf=False),
    "blf-kinematic": lambda g, s: _kinematic(g, s, blf=True),
    "adaptive-impedance": _impedance,
    "redundant-impedance": _redundant,
    "reference-adaptation": _reference,
    "robust-dynamic": _robust,
    "neural-dynamic": _neural,
    "cbf-unicycle": _cbf_unicycle,
    "kanayama": _positives_only(("k_x", "k_y", "k_theta")),
    "slotine-li": lambda g, s: ([_pd(f"{k}-positive-definite", "2.3.1", k, g[k], 2 if k != "Gamma" else 5)
                                 for k in ("Lambda_q", "K_D", "Gamma")], {}),
    "cbf-arm": _positives_only(("alpha1", "alpha2", "tau_max")),
}
EXTRA_GAINS = {"reference-adaptation": ("sigma", "gradient_lower", "gradient_upper"),
               "neural-dynamic": ("W_star_bound",)}


def _constructible(name: str, given: dict) -> None:
    """The controller built from the given gains, so that gains every condition passes are gains ``ricl.make``
    takes: its constructor is the one place that knows each field's kind, size and limit (``k_x = [1, 2]``, 2.5
    nodes), refused by ``gains.KEY``.  Humans given as tables are built as the law reads them."""
    plain = {k: v for k, v in given.items() if k not in EXTRA_GAINS.get(name, ())}
    if name == "impedance-adaptation" or not plain:   # an LTI plant's learner: its fields are read with the plant
        return
    if isinstance(plain.get("humans"), list):
        plain["humans"] = _humans(plain)
    with config.within("gains", plain):
        controllers.make(name, **plain)


def label(condition: dict) -> str:
    """How a condition of :func:`check` reads: ``pass``, ``finding`` (the thesis's printed form fails where its
    proof's holds: reported only) or ``FAIL``."""
    return "pass" if condition["holds"] else ("finding" if condition["kind"] == "finding" else "FAIL")


def check(doc: dict, *, build: bool = True) -> dict:
    """Evaluate every gain condition of a controller.

    Parameters
    ----------
    doc : the document a gain file holds: ``controller`` (a name of :func:`ricl.controllers.available`)
        and ``gains`` (its parameters, in the units its class docstring states); see the module docstring.
    build : when every required condition holds, also build the controller from the gains (refusing, by
        ``gains.KEY``, what its constructor refuses); a search over many candidates (``ricl tune``) builds only
        its answer.

    Returns
    -------
    dict : ``controller``, ``conditions`` (list of {id, equations, holds, margin, detail, kind}),
        ``not_checked`` (what the proofs also need that this check did not evaluate: the region inequality
        without a ``region`` table) and, for the kinematic laws, ``sigma_interval``, ``sigma_best``, ``rho``
        [1/s].  Bad input raises
        :class:`ricl.InputError`.
    """
    doc = config.plain(doc)
    if isinstance(doc, dict) and "controller" not in doc and {"environment", "system", "adp"} & set(doc):
        doc = {**doc, "controller": "impedance-adaptation"}   # a plant file of ricl lqr / ricl adp
    if not isinstance(doc, dict) or "controller" not in doc:
        raise InputError("controller", f"missing: name one of {', '.join(controllers.available())}")
    if "adp" in doc:
        doc = _adp_table(doc)
    name = doc["controller"]
    if name not in controllers.available():
        raise InputError("controller", f"unknown controller {name!r}; available: {', '.join(controllers.available())}")
    unknown_tables = set(doc) - {"controller", "gains", "state", "environment", "environment_range", "reference",
                                 "weights", "region", "system", "certify"}
    if unknown_tables:
        raise InputError(sorted(unknown_tables)[0], "unknown table; allowed: gains, state, environment, "
                         "environment_range, reference, weights, region, system, certify")
    for table in ("gains", "state", "environment", "environment_range", "reference", "weights", "system"):
        if table in doc and not isinstance(doc[table], dict):
            raise InputError(table, f"must be a table ([{table}] in a file), got {type(doc[table]).__name__} "
                                    f"{doc[table]!r:.40}")
    if "system" in doc and name != "impedance-adaptation":
        raise InputError("system", f"an LTI plant is checked for impedance-adaptation (the ADP learner), not {name}")
    if "region" in doc and name not in REGIONS:
        raise InputError("region", f"region checks exist for {', '.join(REGIONS)}, not for {name}")
    reg = None
    if "region" in doc:
        spec = REGIONS[name]
        defaults, fields = _defaults(spec[0]) if isinstance(spec[0], str) else spec[:2]
        reg = region.parse_table(doc["region"], defaults, fields)
    defaults = controllers.factory.parameters(name)
    given = doc.get("gains", {})
    unknown = sorted(set(given) - set(defaults) - set(EXTRA_GAINS.get(name, ())))
    if unknown:
        raise InputError(f"gains.{unknown[0]}", f"unknown parameter of {name}; allowed: "
                         f"{', '.join(list(defaults) + list(EXTRA_GAINS.get(name, ())))}")
    gains = {**defaults, **{k: config.conform(f"gains.{k}", defaults.get(k), v) for k, v in given.items()}}
    state = doc.get("state", {})
    if not isinstance(state, dict):
        raise InputError("state", "must be a table")
    if set(state) - {"initial_pose", "z0"}:
        raise InputError(f"state.{sorted(set(state) - {'initial_pose', 'z0'})[0]}",
                         "unknown key; allowed: initial_pose ([x, y, theta], BLF/CBF preconditions), z0 ([v, omega], "
                         "neural)")
    for key, size in (("initial_pose", 3), ("z0", 2)):
        if key in state:
            state = {**state, key: validate.vector(f"state.{key}", state[key], size)}
    if name != "impedance-adaptation" and name not in CHECKS:
        raise InputError("controller", f"no closed-form conditions are known for {name!r}")
    try:
        conds, extra = _adp(gains, state, doc) if name == "impedance-adaptation" else CHECKS[name](gains, state)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:   # gains of the right kinds whose shapes do not fit together
        raise InputError("gains", f"values that do not fit together: {exc}") from None
    if build and all(c.holds for c in conds if c.kind == "required"):
        _constructible(name, given)
    if "certify" in doc:
        if reg is None and name != "cbf-unicycle":
            raise InputError("certify", "certifies the region inequality: give a [region] table too (or ricl check "
                                        "--certify, which implies --region)")
        extra["certify"] = region.parse_table(doc["certify"], region.CERTIFY, CERTIFY_FIELDS, "certify")
        if name == "cbf-unicycle":
            extra["certificates"] = _cbf_feasibility(gains, extra["certify"])
    if reg is not None:
        conds.append(REGIONS[name][-1](gains, reg, extra))
    if "certify" in extra:
        extra.pop("certify")
        extra.setdefault("certificates", [{
            "inequality": f"{SPECS[name].region}'s inequality", "status": "not attempted",
            "detail": f"{SPECS[name].region}'s inequality: not attempted (the region check above found no "
                      "inequality to search)"}])
    not_checked = [] if reg is not None or name not in REGIONS else [
        f"{SPECS[name].region}'s inequality over a region of states (ricl check --region, or a [region] table)"]
    return {"controller": name, "holds": all(c.holds for c in conds if c.kind == "required"),
            "conditions": [c.as_dict() for c in conds], "not_checked": not_checked, **extra}
