"""Issue 26, item 5: the cost of ricl's Riccati ground truth and of ADP's diagnostics.

``python benchmarks/bench_care.py`` times, interleaved, on seeded random problems of 3×1, 6×2 and
12×4 (n states × m inputs, Q = I, R = I):
- ``solve_care`` with its default certificates (PBH tests, residual, Kleinman cross-check) against
  ``control.lqr`` (which uses slycot when installed, else scipy) and scipy's CARE alone;
- ``adp.learn`` on ch2-mds-2d with its diagnostics (rank test, jackknife) against its policy
  iteration alone, from the same collected data.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny dense algebra is steadier on one BLAS thread

import warnings

import numpy as np
import timing

REPEATS = 200


def problem(n: int, m: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, n)), rng.standard_normal((n, m)), np.eye(n), np.eye(m)


def care_rows() -> list[dict]:
    import control
    from scipy.linalg import solve_continuous_are

    from ricl.ocp.riccati import solve_care

    def scipy_lqr(A, B, Q, R):
        P = solve_continuous_are(A, B, Q, R)
        return np.linalg.solve(R, B.T @ P)

    rows = []
    for n, m in ((3, 1), (6, 2), (12, 4)):
        A, B, Q, R = problem(n, m)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = timing.interleaved({"ricl": lambda: solve_care(A, B, Q, R),  # noqa: B023
                                    "control": lambda: control.lqr(A, B, Q, R),  # noqa: B023
                                    "scipy": lambda: scipy_lqr(A, B, Q, R)}, REPEATS)  # noqa: B023
        rows.append(timing.row("5", f"solve_care {n}x{m}", s["ricl"], s["control"], "control.lqr",
                               unit="µs", scale=1e6, goal="certificates kept, close to control.lqr"))
        rows.append(timing.row("5", f"solve_care {n}x{m}", s["ricl"], s["scipy"], "scipy CARE alone",
                               unit="µs", scale=1e6))
    return rows


def adp_rows() -> list[dict]:
    from ricl.controllers import adp
    from ricl.verify import adp_world, interaction_input, scenarios

    cfg = scenarios.get("ch2-mds-2d").parameters()
    pr = interaction_input.problem(cfg)
    data = adp_world.collect(pr, interaction_input.adp_settings(cfg))
    K0, st = pr.default_K0(), adp.AdpSettings()

    def policy_iteration():
        adp._iterate(adp._Evaluator(data, pr.Q, pr.R), K0, st.tol, st.max_iter, st.P0_scale * np.eye(pr.Q.shape[0]))

    s = timing.interleaved({"ricl": lambda: adp.learn(data, pr.Q, pr.R, K0), "pi": policy_iteration}, 50)
    return [timing.row("5", "adp.learn ch2-mds-2d", s["ricl"], s["pi"], "policy iteration alone",
                       goal="ratio <= 2 (diagnostics cost at most the learning)")]


def main() -> dict:
    return timing.emit("care", care_rows() + adp_rows())


if __name__ == "__main__":
    main()
