"""Sensitivity of Algorithm 1 to its sigma reset (3.5.2): ``python benchmarks/study_sigma_reset.py``.

Section 3.5.2 resets sigma "as a constant when the difference of V at two adjacent iterations is
smaller than a prescribed threshold", and gives no numbers. This study runs Algorithm 1 on the six
chapter-3 scenarios for a grid of thresholds (|V^j - V^j-1| < threshold V^j) and reset steps (the
constant sigma_k = s_k step / V(theta^0), so that the reset moves theta by about ``step`` times
V(theta^j) / V(theta^0) in theta's units), and prints, per setting, what Lemma 1 asks (the largest
increase of V over the iterates from theta^1 on, <= 0 when V is non-increasing) and the final gap to
V(theta*). An accuracy study, not a speed figure; it takes a few minutes.
"""

from __future__ import annotations

import sys

import numpy as np

from ricl.controllers import reference_adaptation as ra
from ricl.verify import scenarios
from ricl.verify.scenarios import ch3

SCENARIOS = ("ch3-ke110", "ch3-ke300", "ch3-ke10", "ch3-q100", "ch3-r100", "ch3-experiment")
THRESHOLDS = (1e-6, 1e-2, 0.1, 0.3)
STEPS = (None, 0.01, 0.02)   # None: sigma_k = 0.01 s_k, not scaled by V(theta^0)


def _lemma1(res: ra.LearningResult) -> float:
    V = [res.V[i] for i in res.accepted]
    inc = [V[j + 1] - V[j] for j in range(1, len(V) - 1)]
    return max(inc) if inc else float("nan")


def main(names=SCENARIOS) -> list[dict]:
    rows = []
    for name in names:
        sc = scenarios.get(name)
        cfg = sc.resolve(["compare=[]"])
        r = sc.run(cfg)
        V_star = r.optimum.V
        theta0 = np.asarray(cfg["theta0"], float)
        runs = ch3._algorithm1_runs(int(cfg["trials"]), theta0.size)
        V0 = abs(r.primary.result.V[0])
        for threshold in THRESHOLDS:
            for step in STEPS:
                reset_step = 0.01 * V0 if step is None else step
                res = ra.algorithm1(r.trial.cost, theta0, runs, reset_threshold=threshold, reset_step=reset_step)
                resets = sum("sigma reset" in n for n in res.notes)
                row = {"scenario": name, "threshold": threshold, "step": step, "resets": resets,
                       "max_increase": _lemma1(res), "gap": (res.V_final - V_star) / V_star}
                rows.append(row)
                print(f"{name:<15} threshold {threshold:<6g} step {'0.01 (const)' if step is None else step:<12} "
                      f"resets {resets:>2}  max increase {row['max_increase']:>10.3g}  gap {100 * row['gap']:8.3f} %",
                      flush=True)
    return rows


if __name__ == "__main__":
    main(sys.argv[1:] or SCENARIOS)
