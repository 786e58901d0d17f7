"""Issue 26, item 7: ADP's gain error under measurement noise (``python benchmarks/bench_adp_noise.py``).

An accuracy figure, not a speed one: noise 1e-3 on x, x' and f, 10 s of data, intervals of 0.5 s,
20 seeds (0-19), on the mass-damping-stiffness and damping-stiffness environments of the tests
(tests/conftest.py's defaults).  For each estimator, the relative error ||K - K*|| / ||K*|| per seed
(median, min-max), its bias (the norm of the mean error over the seeds, relative) and its spread (the
norm of the per-component standard deviation, relative).  Goal: "overlap" median <= 2e-3.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import timing

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

SEEDS = range(20)


def errors(kind: str, estimator: str) -> np.ndarray:
    from conftest import make_problem

    from ricl.controllers import adp
    from ricl.ocp.riccati import solve_care
    from ricl.verify import adp_world

    pr = make_problem(kind=kind)
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    out = []
    for seed in SEEDS:
        st = adp.AdpSettings(noise_std=1e-3, explore_time=10.0, interval=0.5, seed=seed, estimator=estimator)
        res = adp.learn(adp_world.collect(pr, st), pr.Q, pr.R, adp_world.initial_gain(pr, st), st)
        out.append((res.K - K_star).ravel() / np.linalg.norm(K_star))
    return np.array(out)


def main() -> dict:
    rows, stats = [], {}
    for kind in ("mass-damping-stiffness", "damping-stiffness"):
        E = {est: errors(kind, est) for est in ("lstsq", "window", "overlap")}
        for est, e in E.items():
            rel = np.linalg.norm(e, axis=1)
            stats[f"{kind} {est}"] = {"median": float(np.median(rel)), "min": float(rel.min()),
                                      "max": float(rel.max()), "bias": float(np.linalg.norm(e.mean(0))),
                                      "spread": float(np.linalg.norm(e.std(0))), "seeds": len(rel)}
            print(f"{kind:24s} {est:8s} median {np.median(rel):.2e} ({rel.min():.1e}-{rel.max():.1e}), "
                  f"bias {stats[f'{kind} {est}']['bias']:.1e}, spread {stats[f'{kind} {est}']['spread']:.1e}")
        rel = {est: list(np.linalg.norm(e, axis=1)) for est, e in E.items()}
        rows.append(timing.row("7", f"ADP relative error, {kind}", rel["overlap"], rel["window"],
                               "window estimator", unit="", scale=1.0, goal="overlap median <= 2e-3"))
    return timing.emit("adp_noise", rows, {"estimators": stats})


if __name__ == "__main__":
    main()
