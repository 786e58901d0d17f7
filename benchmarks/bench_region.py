"""Region-check speed figures (medians of 3): run ``python benchmarks/bench_region.py``.

Target (issue 22): a region check of one theorem in under 10 s on 2 cores.  For each theorem: the wall
time of the whole check on its default scenario (Sobol samples, IPOPT searches and, where it fails, the
bisection of the largest region), and the samples per second of the sampling stage alone (the inequality
evaluated by one ``Function.map`` over 2^14 states).
"""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
from bench_ch3 import median_time  # the sibling script's timer (benchmarks run from this folder)

from ricl.verify import scenarios


def _median(fn, repeats: int = 3) -> float:
    return median_time(fn, repeats)


def _rate(h, z, lower, upper, n: int = 2**14) -> float:
    """States per second of h evaluated by one Function.map over ``n`` uniform states of the box."""
    f = ca.Function("h", [z], [h]).map(n)
    Z = (np.asarray(lower) + np.random.default_rng(0).random((n, z.numel())) * (np.asarray(upper) - lower)).T
    f(Z)
    return n / _median(lambda: f(Z))


def main() -> dict:
    from ricl.controllers import kinematic
    from ricl.verify import region
    from ricl.verify.parts import neural_region
    from ricl.verify.scenarios import ch4, ch5_dynamic, ch5_kinematic

    out = {}
    # Theorem 1 (ch3-ke110): the check of the claim on its trial
    sc = scenarios.get("ch3-ke110")
    r = sc.run(sc.resolve(["compare=[]", "trials=2", "ground_truth.grid=2"]))
    lo, hi = region.theorem1_box(r.cfg["region"], r.trial.setup.q0, r.trial.setup.arm.psi)
    W_dot, z, W, _, _ = r.trial.theorem1_terms()
    out["theorem1_check_s"] = _median(lambda: region.theorem1(r.trial.theorem1_terms(), lo, hi))
    out["theorem1_samples_per_s"] = _rate(W_dot / (W + 1e-12), z, lo, hi)
    # Theorem 2 (ch4-tracking) and Theorem 3 (its dynamic loop)
    cfg = scenarios.get("ch4-tracking").resolve([])
    gk = cfg["gains"]
    kg = kinematic.SaturatedGains.make(gk["L1"], gk["L2"], gk["L3"], gk["chi"], cfg["v_max"], cfg["omega_max"])
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)["rho"]
    ew = np.asarray(cfg["region"]["e"], float)
    out["theorem2_check_s"] = _median(lambda: region.theorem2(kg, rho, ew, 0.5, (0.1, 0.1414), (-0.1, 0.1)))
    h, z, _ = region.theorem2_inequality(kg, rho, True, 1e-12)
    out["theorem2_samples_per_s"] = _rate(h, z, np.r_[-ew, [-0.5] * 3, 0.1, -0.1], np.r_[ew, [0.5] * 3, 0.1414, 0.1])
    out["theorem3_check_s"] = _median(lambda: ch4.theorem3_check(cfg))
    g, z, scale = ch4.theorem3_terms(cfg, [2.0, 0.0, 0.0, 0.0])
    lo3 = np.r_[0, -np.pi, -ew, [-0.5] * 3, -1, -1, [0] * 4, 0.1, -0.1, -0.004, -0.009]
    hi3 = np.r_[60, np.pi, ew, [0.5] * 3, 1, 1, [1] * 4, 0.1414, 0.1, 0.004, 0.009]
    out["theorem3_samples_per_s"] = _rate(g / scale, z, lo3, hi3)
    # Theorem 4 (ch5-kobuki)
    cfg5 = scenarios.get("ch5-kobuki").resolve([])
    out["theorem4_check_s"] = _median(lambda: ch5_kinematic.region_check(cfg5))
    # Theorem 5 (ch5-sim, 250 nodes)
    cfgd = scenarios.get("ch5-sim").resolve([])
    out["theorem5_check_s"] = _median(lambda: ch5_dynamic.region_check(cfgd))
    st = neural_region.theorem5_setup(cfgd)
    g, z, scale = neural_region.theorem5_terms(cfgd, st["W_M"], st["W_P"], st["D"] * st["radius"])
    out["theorem5_samples_per_s"] = _rate(g / scale, z, st["lower"], st["upper"])
    print(json.dumps({k: round(v) if k.endswith("per_s") else round(v, 3) for k, v in out.items()}, indent=2))
    return out


if __name__ == "__main__":
    main()
