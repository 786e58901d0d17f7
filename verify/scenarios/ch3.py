"""Chapter 3 end to end: reference adaptation of a 2-link arm under adaptive impedance control
in a (learner-unknown) force field, against the known-environment optimum theta*.

A *trial* is one closed-loop run of the arm (4 s, section 3.4.1).  ``trials`` counts the
learner's iterates as the thesis's figures do: Algorithm 1 runs theta^0, theta^1 and then
2^m sign trials per iterate (reported as ``runs``); COBYQA gets ``trials`` runs in all, a
stricter budget.  Psi_hat restarts from ``psi_hat0_scale`` Psi at every trial, so that V is
a function of theta (the thesis does not say).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ricl.controllers import reference_adaptation as ra
from ricl.ocp import validate
from ricl.ocp.errors import InputError, NumericalError
from ricl.ocp.simulate import Trace
from ricl.ocp.trial_optimum import Optimum, minimise
from ricl.verify import progress, region, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import SINGULAR, TRIAL_SCHEMA, ArmTrial, TrialSetup, setup
from ricl.verify.parts.trial_model import TrialModel
from ricl.verify.progress import Progress
from ricl.verify.properties import arm as arm_properties
from ricl.verify.schema import Field, choice, integer, names_among, numeric, optional, positive

LEARNERS = ra.ALL_LEARNERS

SCHEMA = {
    **{k: v for k, v in TRIAL_SCHEMA.items() if k not in ("dt", "seed")},
    "theta0": [0.2, 0.3],
    "trials": 10,
    "learner": "algorithm1",
    "learner_radius": None,
    "compare": ["quadratic-model", "cobyqa", "bayesian", "identified-model"],
    "ground_truth": dict(arm_trial.GROUND_TRUTH_SCHEMA),
    "region": dict(region.THEOREM1),
    "dt": TRIAL_SCHEMA["dt"],
    "seed": TRIAL_SCHEMA["seed"],
}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **arm_trial.TRIAL_FIELDS,
    "theta0": Field(None, "the first trial's reference parameter theta: the control point [m] of (3.45), or the "
                          "scale [1] of (3.50)", numeric),
    "trials": Field("1", "closed-loop runs of the learners (Algorithm 1: iterates), at most 1000", integer(2, 1000)),
    "learner": Field(None, "the primary learner: 'algorithm1' (the thesis's) or one of ricl's", choice(*LEARNERS)),
    "learner_radius": Field(None, "the model-based learners' initial trust radius, in theta's units (default 40 % of "
                                  "the task's span)", optional(positive)),
    "compare": Field(None, "the other learners run against theta* (a name or a list)", names_among(*LEARNERS)),
    **arm_trial.GROUND_TRUTH_FIELDS,
    **region.THEOREM1_FIELDS,
}


@dataclass
class LearnerRun:
    name: str
    result: ra.LearningResult
    runs: int
    wall_time_s: float


@dataclass
class Ch3Run:
    cfg: dict
    trial: ArmTrial
    primary: LearnerRun
    others: list
    optimum: Optimum
    traces: dict          # accepted trial index -> Trace (first and last three)
    optimum_trace: Trace
    properties: dict
    reset_sensitivity: list   # Algorithm 1 under the sigma resets of RESET_GRID (empty when it is not the learner)
    wall_time_s: float
    controller: str | None = None   # the user's controller that ran the trials (None: the scenario's own law)
    skipped: dict = dataclasses.field(default_factory=dict)   # learner -> why it did not run

    @property
    def gap(self) -> float:
        return gap(self.primary.result.V_final, self.optimum.V)


def _radius(cfg: dict, setup: TrialSetup) -> float:
    """The model-based learners' initial trust radius: ``learner_radius``, else 40 % of the task's span
    for a Bezier control point in metres (0.2 m for 3.4.1), 0.2 for the dimensionless minimum-jerk scale."""
    if cfg["learner_radius"] is not None:
        return float(cfg["learner_radius"])
    if setup.parametrisation != "quadratic":
        return 0.2
    span = float(np.linalg.norm(setup.x_end - setup.x_start))
    if span == 0:
        raise InputError("learner_radius", "has no default for a task of zero length (task.start = task.end); "
                         "set it, in metres")
    return 0.4 * span


def _algorithm1_runs(iterates: int, m: int) -> int:
    """Closed-loop runs of Algorithm 1 for ``iterates``: theta^0, the probe theta^1, then 2^m sign trials each."""
    return 2 + (iterates - 2) * 2**m


def _trials_fit(trials, names: set, m: int) -> int:
    """``trials`` (Algorithm 1's iterates; the others' runs, at least 15), checked before any run
    against the learners' budgets: Algorithm 1's 2 + (trials - 2) 2^m runs and the Bayesian
    and identified-model learners' runs within their limits (:data:`ra.MAX_TRIALS`, :data:`ra.BAYESIAN_MAX_TRIALS`)."""
    trials = int(trials)
    limits = {}   # learner -> (most trials, why)
    if "algorithm1" in names:   # the largest with _algorithm1_runs <= MAX_TRIALS
        limits["algorithm1"] = ((ra.MAX_TRIALS - 2) // 2**m + 2, f"Algorithm 1 runs 2^m = {2**m} trials an iterate, "
                                f"at most {ra.MAX_TRIALS} runs")
    for name, does in (("bayesian", "refits its kriging model"), ("identified-model", "fits and searches its model")):
        if name in names:
            limits[name] = (ra.BAYESIAN_MAX_TRIALS, f"the {name} learner {does} again after every run, at most "
                            f"{ra.BAYESIAN_MAX_TRIALS}")
    most = min([ra.MAX_TRIALS, *(n for n, _ in limits.values())])
    if trials > most:
        why = "; ".join(w for n, w in limits.values() if n == most) or f"at most {ra.MAX_TRIALS} runs"
        raise InputError("trials", f"at most {most} with the learners {', '.join(sorted(names))} ({why}); "
                         f"got {trials}")
    return trials


def _learn(name: str, trial: ArmTrial, cfg: dict, radius: float | None, seed: int) -> LearnerRun:
    """Algorithm 1 gets 2^m runs per iterate; the model-based learners max(trials, 15) runs in all."""
    t0 = time.perf_counter()
    theta0 = np.asarray(cfg["theta0"], float).ravel()   # sized by run()
    trials = int(cfg["trials"])
    if name == "algorithm1":
        res = ra.learn(name, trial.cost, theta0, _algorithm1_runs(trials, theta0.size))
    elif name == "identified-model":
        res = ra.learn(name, trial.measure, theta0, max(trials, 15), model=TrialModel(trial), radius=radius)
    else:
        seeded = {"seed": seed} if name == "bayesian" else {}
        res = ra.learn(name, trial.cost, theta0, max(trials, 15), radius=radius, **seeded)
    return LearnerRun(name, res, len(res.V), time.perf_counter() - t0)


def run(cfg: dict, controller=None) -> Ch3Run:
    """The learners over the trials of ``cfg`` against theta*; ``controller``: a user's arm controller
    (``step(t, q, qd, f, x_r, dt) -> tau`` and ``reset()``) runs every trial in place of the scenario's law, on
    ricl's arm model (:class:`ricl.verify.parts.plant_trial.PlantTrial`), theta* its own optimum."""
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    compare = cfg["compare"] if isinstance(cfg["compare"], list) else [cfg["compare"]]
    skipped, who = {}, None
    if controller is None:
        trial = ArmTrial(setup(cfg))
    else:
        from ricl.verify.parts.plant_trial import MODELS_THE_LAW, PlantTrial, arm_controller

        who = arm_controller(controller)
        if cfg["learner"] == "identified-model":
            raise InputError("learner", f"identified-model {MODELS_THE_LAW}; choose another with a user's controller")
        if "identified-model" in compare:
            skipped["identified-model"] = MODELS_THE_LAW
            compare = [n for n in compare if n != "identified-model"]
        trial = PlantTrial(setup(cfg), controller)
    m = trial.setup.n_theta
    try:   # the sizes first: they follow the parametrisation, which a user may just have changed
        validate.vector("theta0", cfg["theta0"], m)
        lower, upper = arm_trial.ground_truth_box(cfg["ground_truth"], m)
    except InputError as exc:
        raise InputError(exc.field, f"{exc.message} (theta has {m} component{'s' * (m > 1)} with the "
                         f"{trial.setup.parametrisation} parametrisation)") from None
    grid = int(cfg["ground_truth"]["grid"])
    if grid**m > ra.MAX_TRIALS:
        raise InputError("ground_truth.grid", f"{grid} points per axis of the {m}-component theta are {grid**m:.3g} "
                         f"closed-loop runs before BFGS; at most {ra.MAX_TRIALS}")
    _trials_fit(cfg["trials"], {cfg["learner"], *compare}, m)
    models = {cfg["learner"], *compare} - {"algorithm1"}
    radius = _radius(cfg, trial.setup) if models else None   # (Algorithm 1 has no trust radius)
    seed = int(cfg["seed"])
    primary = _learn(cfg["learner"], trial, cfg, radius, seed)
    others = [_learn(n, trial, cfg, radius, seed) for n in compare if n != cfg["learner"]]
    finals = [lr.result.theta for lr in [primary, *others] if np.isfinite(lr.result.V_final)]
    try:
        pace = Progress(grid**m, "ground-truth grid runs", progress.stream(), every=5.0)
        opt = minimise(trial.cost, trial.cost_and_gradient, lower, upper, grid=grid, extra_starts=finals,
                       progress=pace.update)
    except NumericalError as exc:
        if controller is not None:
            raise
        raise NumericalError(f"{exc}; {_divergence(trial, primary.result.thetas[0])}") from None
    acc = primary.result.accepted
    keep = sorted(set(acc[:3]) | set(acc[-3:]))
    traces = {i: _run_tagged(trial, primary.result.thetas[i]) for i in keep}
    props = arm_properties.evaluate(trial.setup.arm)
    sens = _reset_sensitivity(trial, cfg, opt.V) if cfg["learner"] == "algorithm1" else []
    return Ch3Run(cfg, trial, primary, others, opt, traces, _run_tagged(trial, opt.theta), props, sens,
                  time.perf_counter() - t0, who, skipped)



def _blowup(trial: ArmTrial, theta) -> tuple[Trace, int | None, float]:
    """The run at ``theta``, the first step whose state is non-finite (None if none), and max |f| before it."""
    tr = trial.run(theta)
    bad = np.flatnonzero(~np.isfinite(tr.x).all(axis=1))
    k = int(bad[0]) if bad.size else None
    return tr, k, float(np.nanmax(np.linalg.norm(tr.signals["f"][:k], axis=1)))


def _divergence(trial: ArmTrial, theta) -> str:
    """Why the run at ``theta`` fails: when the state first becomes non-finite, and the force before."""
    tr, k, f = _blowup(trial, theta)
    where = f"the run at theta0 = {np.round(theta, 4).tolist()}"
    if k is None:
        return f"{where} is finite"
    if k <= 20:
        # so early that the step, not the arm, is the likely cause: the same run at dt/2 says which
        half = ArmTrial(dataclasses.replace(trial.setup, dt=trial.setup.dt / 2))
        tr2, k2, f2 = _blowup(half, theta)
        if k2 is None:
            return (f"{where} diverges after {k} RK4 steps (|f| up to {f:.3g} N): dt = {trial.setup.dt:g} s is "
                    f"unstable at this force; the same run at dt = {half.setup.dt:g} s completes, so set "
                    f"dt={half.setup.dt:g} (or smaller)")
        if tr2.t[k2] <= 2 * tr.t[k]:
            return (f"{where} diverges after {k} RK4 steps at dt = {trial.setup.dt:g} s and after {k2} "
                    f"at dt = {half.setup.dt:g} s (|f| up to {f:.3g} N): the step is unstable at this force; a much "
                    "smaller dt may run, though an environment this strong can still push the arm out of its workspace")
        tr, k, f, where = tr2, k2, f2, f"{where} at dt = {half.setup.dt:g} s"
    return (f"{where} diverges at t = {tr.t[k]:.3f} s (|f| up to {f:.3g} N): the environment drives the arm "
            "out of its workspace; try a softer or more distant environment")


def _run_tagged(trial: ArmTrial, theta) -> Trace:
    tr = trial.run(theta)
    tr.signals["theta"] = np.atleast_1d(np.asarray(theta, float))
    return tr


#: the sigma-reset settings (threshold, step) of the sensitivity table in Algorithm 1's summary
RESET_GRID = ((1e-6, 0.01), (0.1, 0.01), (0.1, 0.02), (0.3, 0.01))


def _reset_sensitivity(trial: ArmTrial, cfg, V_star: float) -> list[dict]:
    """Algorithm 1 rerun for each sigma reset of RESET_GRID (3.5.2 gives no numbers): its resets, the largest
    increase of V over the iterates from theta^1 on (Lemma 1 asks <= 0) and its final gap to V*."""
    theta0 = np.asarray(cfg["theta0"], float).ravel()
    runs = _algorithm1_runs(int(cfg["trials"]), theta0.size)
    rows = []
    for threshold, step in RESET_GRID:
        res = ra.algorithm1(trial.cost, theta0, runs, reset_threshold=threshold, reset_step=step)
        V = [res.V[i] for i in res.accepted]
        inc = [V[j + 1] - V[j] for j in range(1, len(V) - 1)]
        rows.append({"threshold": threshold, "step": step, "resets": sum("sigma reset" in n for n in res.notes),
                     "max_increase": max(inc) if inc else None, "gap": gap(res.V_final, V_star)})
    return rows


def _learner_summary(lr: LearnerRun, V_star: float) -> dict:
    r = lr.result
    return {"theta": r.theta.tolist(), "V_final": r.V_final, "gap": gap(r.V_final, V_star),
            "runs": lr.runs, "V": [r.V[i] for i in r.accepted], "notes": list(r.notes), "wall_time_s": lr.wall_time_s}


def gap(V: float, V_star: float) -> float:
    """(V - V*) / V* of (3.11); absolute, V - V*, where V* = 0 (the weighted tracking error and the
    force both vanish at theta*, e.g. Q = 0 and a path that never meets the field: no scale to be
    relative to); inf for a failed run."""
    if not np.isfinite(V):
        return np.inf
    return (V - V_star) / V_star if V_star != 0 else V - V_star


def summary(r: Ch3Run) -> dict:
    """Summary of ``ricl simulate`` (the chapter-3 fields of README, "JSON fields", and every learner's result)."""
    res = r.primary.result
    out = {
        "learner": r.primary.name, "theta": res.theta.tolist(), "V": [res.V[i] for i in res.accepted],
        "theta_star": r.optimum.theta.tolist(), "V_star": r.optimum.V, "gap": r.gap,
        "runs": r.primary.runs, "gradient_norm_at_theta_star": r.optimum.gradient_norm,
        "theta_star_spread": r.optimum.spread,
        "learners": {lr.name: _learner_summary(lr, r.optimum.V) for lr in [r.primary, *r.others]},
        "best_learner": min([r.primary, *r.others], key=lambda lr: gap(lr.result.V_final, r.optimum.V)).name,
        "algorithm1_reset_sensitivity": r.reset_sensitivity,
        "notes": list(res.notes), "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s,
    }
    if r.skipped:
        out["learners_not_run"] = dict(r.skipped)
    return out


def trace(r: Ch3Run) -> Trace:
    """The closed loop at the final parameter."""
    return r.trial.run(r.primary.result.theta)


# -- claims ------------------------------------------------------------------------------------


def _regular(tr: Trace, r: Ch3Run) -> bool:
    p = r.trial.setup.arm.params
    return bool(np.all(np.isfinite(tr.x)) and tr.signals["sigma_min_J"].min() >= SINGULAR * (p.l1 + p.l2))


def _all_traces(r: Ch3Run):
    """Trials on which Theorem 1's assumption (J nonsingular, 2.1) holds."""
    return [tr for tr in list(r.traces.values()) + [r.optimum_trace] if _regular(tr, r)]


def _nonsingular(r: Ch3Run) -> str | None:
    bad = [tr for tr in list(r.traces.values()) + [r.optimum_trace] if not _regular(tr, r)]
    if len(bad) == len(r.traces) + 1:
        return "every recorded trial left the regular workspace (J near-singular or the run diverged)"
    return None


def _W_monotone(r: Ch3Run) -> Check:
    worst, W0 = -np.inf, 0.0
    for tr in _all_traces(r):
        W = tr.signals["W"]
        worst = max(worst, float(np.max(np.diff(W)) / W[0]))
        W0 = max(W0, W[0])
    return Check(1e-9 - worst, f"max_k (W(t_k+1) - W(t_k)) / W(0) = {worst:.3g} over {len(_all_traces(r))} trials "
                 "(tolerance 1e-9: RK4 round-off)", {"max_relative_increase": worst})


def _identity_residual(tr: Trace) -> float:
    W = tr.signals["W"]
    return float(np.max(np.abs(W - W[0] + tr.state("Zint"))) / W[0])


def _W_identity(r: Ch3Run) -> Check:
    """|W(t) - W(0) + int z'Kz| / W(0) <= 1e-8, or, where a fast trial exceeds it, the residual
    is integration error: rerun at dt/2 it shrinks by >= 8 (RK4: 16)."""
    import dataclasses

    worst, worst_ratio, rerun = 0.0, np.inf, 0
    half = None
    for tr in _all_traces(r):
        res = _identity_residual(tr)
        worst = max(worst, res)
        if res > 1e-8:
            half = half or ArmTrial(dataclasses.replace(r.trial.setup, dt=r.trial.setup.dt / 2))
            theta = tr.signals["theta"] if "theta" in tr.signals else None
            res2 = _identity_residual(half.run(theta))
            worst_ratio = min(worst_ratio, res / max(res2, 1e-300))
            rerun += 1
    margin = (1e-8 - worst) if rerun == 0 else (worst_ratio / 8 - 1)
    detail = f"max_t |W(t) - W(0) + int z'Kz| / W(0) = {worst:.3g}"
    detail += (" (tolerance 1e-8)" if rerun == 0 else
               f"; {rerun} trial(s) above 1e-8 rerun at dt/2: residual shrinks by >= {worst_ratio:.3g} "
               "(RK4 needs >= 8)")
    return Check(margin, detail, {"max_relative_residual": worst, "dt_halving_ratio": worst_ratio})


def _L2(r: Ch3Run) -> Check:
    K = r.trial.setup.gains.K
    lam = float(np.linalg.eigvalsh(K).min())
    worst = -np.inf
    for tr in _all_traces(r):
        z = tr.signals["z"]
        z2 = np.sum(z**2, axis=1)
        integral = float(np.sum(0.5 * (z2[1:] + z2[:-1]) * np.diff(tr.t)))
        worst = max(worst, lam * integral / tr.signals["W"][0])
    return Check(1.0 - worst, f"max over trials of lambda_min(K) int |z|^2 dt / W(0) = {worst:.4g} (must be <= 1)",
                 {"ratio": worst})


def _bounded(r: Ch3Run) -> Check:
    G = r.trial.setup.gains.Gamma_psi
    psi = r.trial.setup.arm.psi
    worst = -np.inf
    for tr in _all_traces(r):
        pt = tr.x[:, 6:11] - psi
        e = 0.5 * np.einsum("ti,ij,tj->t", pt, G, pt)
        worst = max(worst, float(np.max(e / tr.signals["W"][0])))
    return Check(1.0 + 1e-12 - worst, f"max_t 1/2 Psi~' Gamma_psi Psi~ / W(0) = {worst:.4g} (must be <= 1: "
                 "Psi_hat bounded; equality at t = 0 where z(0) = 0)", {"ratio": worst})


def _region(r: Ch3Run) -> Check:
    """W' <= 0 over Theorem 1's region (:func:`ricl.verify.region.theorem1`), in this scenario's arm, gains and
    environment, the box of ``region`` about the start q0."""
    st, reg = r.trial.setup, r.cfg["region"]
    lo, hi = region.theorem1_box(reg, st.q0, st.arm.psi)
    return region.theorem1(r.trial.theorem1_terms(), lo, hi, samples=int(reg["samples"]),
                           searches=int(reg["searches"]), seed=int(r.cfg["seed"]))


def _certify_region(r: Ch3Run, options: dict, worst: dict) -> list[dict]:
    """Theorem 1's identity over the box of :func:`_region` put to the certifier
    (:func:`ricl.verify.region.certify_theorem1`: two inequalities)."""
    st = r.trial.setup
    return region.certify_theorem1(r.trial.theorem1_terms(), *region.theorem1_box(r.cfg["region"], st.q0, st.arm.psi),
                                   options=options)


def _is_algorithm1(r: Ch3Run) -> bool:
    """Lemma 1 is about Algorithm 1's iterates: it applies when Algorithm 1 is the primary learner."""
    return r.primary.name == "algorithm1"


def _three_iterates(r: Ch3Run) -> str | None:
    """Lemma 1 compares iterates from theta^1 on (theta^1 is a probe): it needs three."""
    V = [r.primary.result.V[i] for i in r.primary.result.accepted]
    if len(V) < 3:
        notes = "; ".join(r.primary.result.notes[-1:])
        return f"fewer than three iterates (V = {[float(f'{v:.4g}') for v in V]}): nothing to compare" + (
            f" ({notes})" if notes else "")
    return None


def _V_monotone(r: Ch3Run) -> Check:
    V = [r.primary.result.V[i] for i in r.primary.result.accepted]
    inc = [V[j + 1] - V[j] for j in range(1, len(V) - 1)]  # from theta^1 on: theta^1 is a probe
    j = int(np.argmax(inc)) + 1   # inc[k] = V(theta^(k+2)) - V(theta^(k+1))
    return Check(-inc[j - 1], f"max_j V(theta^j+1) - V(theta^j) = {inc[j - 1]:.4g} at j = {j} (V(theta^{j}) = "
                 f"{V[j]:.4g}, V(theta^{j + 1}) = {V[j + 1]:.4g}); over the {len(V)} iterates V went from {V[0]:.4g} "
                 f"to {V[-1]:.4g}", {"max_increase": inc[j - 1], "V": V})


def _gap_of(name: str):
    def check(r: Ch3Run) -> Check:
        lr = next(x for x in [r.primary, *r.others] if x.name == name)
        g = gap(lr.result.V_final, r.optimum.V)
        return Check(0.01 - g, f"(V_final - V*) / V* = {g:.4g} with {name} after {lr.runs} runs; "
                     f"V* = {r.optimum.V:.6g} at theta* = {np.round(r.optimum.theta, 4).tolist()} "
                     f"(|grad V| = {r.optimum.gradient_norm:.1e}){_fragile(r.optimum)}; tolerance 1 %",
                     {"gap": g, "runs": lr.runs})
    return check


def _fragile(opt: Optimum) -> str:
    """A note when V* is fragile: V changes by more than the 1 % tolerance that close to theta*."""
    if opt.spread <= 0.01:
        return ""
    return f"; V* is fragile: V differs by up to {100 * opt.spread:.3g} % at {opt.spread_step:.1e} from theta*"


def _ran(name: str):
    """A learner's gap applies where the learner ran."""
    return lambda r: name in [x.name for x in [r.primary, *r.others]]


def _gap_defined(r: Ch3Run) -> str | None:
    if r.optimum.V == 0:
        return "V* = 0 (no weighted tracking error and no force at theta*): a gap relative to V* is undefined"
    return None


def gain_documents(cfg: dict) -> list[dict]:
    """The adaptive impedance controller's document and the learner's (Algorithm 1's step rule)."""
    return [arm_trial.impedance_gain_document(cfg),
            {"controller": "reference-adaptation", "gains": {"learner": cfg["learner"]}}]


CLAIMS = [
    *arm_properties.CLAIMS,
    Claim("ch3.theorem1-W", "(3.36), (3.42)", "W is non-increasing along every trial", "1e-9 W(0)",
          _W_monotone, _nonsingular, law=True),
    Claim("ch3.theorem1-identity", "(3.42)-(3.43)", "W(t) - W(0) = -int_0^t z'Kz", "1e-8 W(0) or RK4 convergence",
          _W_identity, _nonsingular, law=True),
    Claim("ch3.theorem1-L2", "(3.44)", "lambda_min(K) int |z|^2 <= W(0) (z in L2)", "exact", _L2, _nonsingular,
          law=True),
    Claim("ch3.theorem1-bounded", "(3.36)", "Psi_hat stays bounded: 1/2 Psi~'Gamma Psi~ <= W(0)", "exact",
          _bounded, _nonsingular, law=True),
    Claim("ch3.theorem1-region", "(3.36)-(3.42), Theorem 1", "W' <= 0 at every state of the region (not only "
          "along the trials)", "1e-9 of the fastest decay z'Kz / W (sampled region + local search)", _region,
          law=True, certify=_certify_region),
    Claim("ch3.lemma1", "(3.14), (3.20)", "V(theta^j) is non-increasing over Algorithm 1's iterates", "exact",
          _V_monotone, _three_iterates, applies=_is_algorithm1),
    Claim("ch3.gap", "(3.11), Algorithm 1", "Algorithm 1's final V is within 1 % of V(theta*)", "1 %",
          _gap_of("algorithm1"), _gap_defined, applies=_ran("algorithm1")),
    *[Claim(f"ricl.gap-{n}", "(3.11)", f"{n}'s final V is within 1 % of V(theta*) in 15 runs", "1 %",
            _gap_of(n), _gap_defined, kind="ricl", applies=_ran(n)) for n in LEARNERS[1:]],
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch3:FIGURES",)
