"""The qualitative results of 3.4.2-3.4.3 as measurable statements on the optimum theta*.

For each field stiffness K_E (Q = R = 1), each Q (K_E = 110, R = 1) and each R (K_E = 110,
Q = 1) the known-environment optimum theta* is computed (:mod:`ricl.ocp.trial_optimum`) and the
closed loop at theta* measured: penetration of the actual and reference paths into the field, at
its deepest (max_t (r0 - |x - c|)_+) and over the run (int (r0 - |x - c|)_+ dt), tracking error
int |x - x_t|^2 dt, force energy int |f|^2 dt, and the largest distance of x_r and x from the task,
time by time (|x - x_t(t)|) and as paths (from each point to the task's segment). Figs. 3.2-3.8
show paths in the x-y plane, so the thesis's claims are read on the path quantities; the stricter
time-parametrised and deepest-point readings are kept as findings.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from ricl.ocp import validate
from ricl.ocp.trial_optimum import minimise
from ricl.verify import region, schema
from ricl.verify.claims import Check, Claim
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import ArmTrial
from ricl.verify.schema import Field, pick, values

#: the trial's parameters less those the sweep sets itself (K_E, Q, R) and those that would leave section 3.4's
#: setting (the field environment and the quadratic reference (3.45)/(3.46)), with the ground truth's box and
#: Theorem 1's region
_FIXED = {"environment": "field", "parametrisation": "quadratic", "wall": arm_trial.TRIAL_SCHEMA["wall"]}
SCHEMA = {**{k: v for k, v in arm_trial.TRIAL_SCHEMA.items() if k not in (*_FIXED, "weights", "dt", "seed")},
          "field": {k: v for k, v in arm_trial.TRIAL_SCHEMA["field"].items() if k != "stiffness"},
          "ground_truth": dict(arm_trial.GROUND_TRUTH_SCHEMA), "region": dict(region.THEOREM1),
          "dt": arm_trial.TRIAL_SCHEMA["dt"], "seed": arm_trial.TRIAL_SCHEMA["seed"],
          "stiffness_values": [0.0, 10.0, 110.0, 300.0], "Q_values": [1.0, 100.0], "R_values": [1.0, 100.0]}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **pick({**arm_trial.TRIAL_FIELDS, **arm_trial.GROUND_TRUTH_FIELDS, **region.THEOREM1_FIELDS}, SCHEMA),
    "stiffness_values": Field("N/m", "the field stiffnesses K_E of the stiffness trend (3.4.2), at most 20",
                              values(20)),
    "Q_values": Field("1", "the weights Q of the weight trend (3.4.3), at most 20", values(20)),
    "R_values": Field("1", "the weights R of the weight trend (3.4.3), at most 20", values(20)),
}


@dataclass
class Variant:
    label: str
    K_E: float
    Q: float
    R: float
    theta: np.ndarray
    V: float
    metrics: dict
    trace: object


@dataclass
class TrendsRun:
    cfg: dict
    variants: list
    wall_time_s: float

    def get(self, K_E, Q, R) -> Variant:
        return next(v for v in self.variants if (v.K_E, v.Q, v.R) == (K_E, Q, R))


def _metrics(tr, field) -> dict:
    c, r0 = np.asarray(field["center"], float), float(field["radius"])
    x, xr, xt, f = (tr.signals[k] for k in ("x", "x_r", "x_t", "f"))
    dt = np.diff(tr.t)

    def integral(v):
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * dt))

    a, b = xt[0], xt[-1]
    seg = b - a

    def to_task(p):   # distance of each point to the task's segment
        s = np.clip((p - a) @ seg / max(seg @ seg, 1e-300), 0.0, 1.0)
        return np.linalg.norm(p - (a + s[:, None] * seg), axis=1)

    depth_x, depth_r = (np.maximum(0.0, r0 - np.linalg.norm(p - c, axis=1)) for p in (x, xr))
    return {"penetration_actual": float(np.max(depth_x)), "penetration_reference": float(np.max(depth_r)),
            "penetration_integral_actual": integral(depth_x), "penetration_integral_reference": integral(depth_r),
            "path_deviation_reference": float(to_task(xr).max()), "path_deviation_actual": float(to_task(x).max()),
            "tracking": integral(np.sum((x - xt) ** 2, axis=1)), "force_energy": integral(np.sum(f**2, axis=1)),
            "max_reference_deviation": float(np.max(np.linalg.norm(xr - xt, axis=1))),
            "max_actual_deviation": float(np.max(np.linalg.norm(x - xt, axis=1)))}


def _values(cfg: dict, key: str, allow_zero: bool) -> list[float]:
    """The list ``cfg[key]`` (a number stands for a list of one), each entry checked."""
    vals = validate.vector(key, cfg[key]).tolist()
    return [validate.positive(f"{key}.{i}", v, allow_zero=allow_zero) for i, v in enumerate(vals)]


def run(cfg: dict) -> TrendsRun:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    ks, qs, rs = (_values(cfg, key, zero) for key, zero in (("stiffness_values", True), ("Q_values", True),
                                                            ("R_values", False)))
    cfg = {**cfg, "stiffness_values": ks, "Q_values": qs, "R_values": rs}   # (the claims read these lists)
    combos = {(k, 1.0, 1.0) for k in ks} | {(110.0, q, 1.0) for q in qs} | {(110.0, 1.0, r) for r in rs}
    gt = cfg["ground_truth"]
    lower, upper = arm_trial.ground_truth_box(gt, 2)
    grid = int(gt["grid"])
    variants = []
    for K_E, Q, R in sorted(combos):
        c = {**copy.deepcopy(cfg), **copy.deepcopy(_FIXED)}
        c["field"]["stiffness"], c["weights"] = K_E, {"Q": Q, "R": R}
        trial = ArmTrial(arm_trial.setup(c))
        opt = minimise(trial.cost, trial.cost_and_gradient, lower, upper, grid=grid, starts=2)
        tr = trial.run(opt.theta)
        variants.append(Variant(f"K_E={K_E:g}, Q={Q:g}, R={R:g}", K_E, Q, R, opt.theta, opt.V,
                                _metrics(tr, c["field"]), tr))
    return TrendsRun(cfg, variants, time.perf_counter() - t0)


def summary(r: TrendsRun) -> dict:
    return {"variants": [{"label": v.label, "K_E": v.K_E, "Q": v.Q, "R": v.R, "theta_star": v.theta.tolist(),
                          "V_star": v.V, **v.metrics} for v in r.variants],
            "dt": r.cfg["dt"], "seed": r.cfg["seed"], "wall_time_s": r.wall_time_s}


def trace(r: TrendsRun):
    return r.variants[0].trace


def _stiffness_trend(metric: str, words: str):
    """Both paths' ``metric`` (``penetration`` or ``penetration_integral``) over K_E > 0, strictly decreasing."""
    def check(r: TrendsRun) -> Check:
        ks = sorted(k for k in {float(k) for k in r.cfg["stiffness_values"]} if k > 0)
        pen = [r.get(k, 1.0, 1.0).metrics[f"{metric}_actual"] for k in ks]
        ref = [r.get(k, 1.0, 1.0).metrics[f"{metric}_reference"] for k in ks]
        steps = [a - b for seq in (pen, ref) for a, b in zip(seq[:-1], seq[1:], strict=True)]
        return Check(min(steps), f"K_E = {ks}: {words} of the actual path {np.round(pen, 5).tolist()}, of the "
                     f"reference {np.round(ref, 5).tolist()} (must decrease as K_E grows)",
                     {"K_E": ks, f"{metric}_actual": pen, f"{metric}_reference": ref})
    return check


def _weight_trend(key: str, metric: str, words: str):
    def check(r: TrendsRun) -> Check:
        vals = sorted(float(v) for v in r.cfg[f"{key}_values"])
        get = (lambda w: r.get(110.0, w, 1.0)) if key == "Q" else (lambda w: r.get(110.0, 1.0, w))
        m = [get(w).metrics[metric] for w in vals]
        steps = [a - b for a, b in zip(m[:-1], m[1:], strict=True)]
        return Check(min(steps) / max(abs(m[0]), 1e-300), f"{key} = {vals}: {metric} {np.round(m, 5).tolist()} "
                     f"(must decrease as {key} grows: {words})", {key: vals, metric: m})
    return check


def _at_least_two(key: str, positive: bool = False):
    def pre(r: TrendsRun) -> str | None:
        vals = {float(v) for v in r.cfg[key]}
        vals = {v for v in vals if v > 0} if positive else vals
        return None if len(vals) >= 2 else f"{key} needs at least two {'positive ' if positive else ''}values"
    return pre


def _no_field(r: TrendsRun) -> str | None:
    return None if 0.0 in {float(k) for k in r.cfg["stiffness_values"]} else "K_E = 0 is not among stiffness_values"


def _coincide(kind: str, tolerance: float, words: str):
    """With K_E = 0, the largest distance of x_r and x from the task, ``kind`` = ``path`` (to the task's
    segment) or ``reference`` (to x_t at the same time), within ``tolerance`` [m]."""
    def check(r: TrendsRun) -> Check:
        v = r.get(0.0, 1.0, 1.0)
        keys = ("path_deviation_reference", "path_deviation_actual") if kind == "path" else (
            "max_reference_deviation", "max_actual_deviation")
        d_r, d_x = (v.metrics[k] for k in keys)
        return Check(tolerance - max(d_r, d_x), f"K_E = 0: theta* = {np.round(v.theta, 4).tolist()}; {words}: x_r "
                     f"{1e3 * d_r:.3g} mm, x {1e3 * d_x:.3g} mm (tolerance {1e3 * tolerance:g} mm)",
                     {"reference": d_r, "actual": d_x})
    return check


def gain_documents(cfg: dict) -> list[dict]:
    """The adaptive impedance controller's document (the trends use no learner)."""
    return [arm_trial.impedance_gain_document(cfg)]


CLAIMS = [
    Claim("ch3.trend-stiffness", "3.4.2", "the equilibrium paths move toward the field boundary as K_E grows",
          "strict decrease of the penetration over the run", _stiffness_trend(
              "penetration_integral", "penetration over the run int (r0 - |x - c|)_+ dt [m s]"),
          _at_least_two("stiffness_values", positive=True), strict=True),
    Claim("ch3.trend-stiffness-deepest", "3.4.2", "read at the deepest point: both paths' deepest penetration "
          "decreases as K_E grows", "strict decrease", _stiffness_trend("penetration", "deepest penetration [m]"),
          _at_least_two("stiffness_values", positive=True), kind="finding", strict=True),
    Claim("ch3.trend-Q", "3.4.3", "the equilibrium actual path moves toward the task path as Q grows",
          "strict decrease", _weight_trend("Q", "tracking", "smaller tracking error"), _at_least_two("Q_values"),
          strict=True),
    Claim("ch3.trend-R", "3.4.3", "the equilibrium paths move toward the field boundary as R grows",
          "strict decrease", _weight_trend("R", "penetration_actual", "less penetration"), _at_least_two("R_values"),
          strict=True),
    Claim("ch3.no-field", "3.4.2", "with K_E = 0 the equilibrium reference and actual paths coincide with the task",
          "5 mm (1 % of the task's 0.5 m) from the task's segment",
          _coincide("path", 5e-3, "largest distance of the paths from the task's segment"), _no_field),
    Claim("ch3.no-field-timed", "3.4.2", "read time by time: with K_E = 0, x_r(t) and x(t) coincide with x_t(t)",
          "1 mm", _coincide("time", 1e-3, "largest |x_r - x_t| and |x - x_t| at the same time"), _no_field,
          kind="finding"),
]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch3:TREND_FIGURES",)
