"""The three phases of 2.3.1 on the ideal inner loop (x follows the impedance model exactly): exploration
f = -K0 xi + nu on [0, explore_time] (Step 1), learning from the recorded data (Steps 2-3), then f = -K xi with
the learned K until ``horizon``; the LQR loop f = -K* xi from t = 0 beside it (Figs. 2.3-2.5).  The run of the
chapter-2 scenarios (:mod:`ricl.verify.scenarios.ch2`, and the ideal loop beside the arm's in
:mod:`ricl.verify.scenarios.ch2_arm`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ricl.controllers import adp
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.interaction import InteractionProblem
from ricl.ocp.riccati import CareSolution, kleinman, solve_problem
from ricl.ocp.simulate import Trace
from ricl.verify import adp_world, interaction_input, schema
from ricl.verify.schema import RUN

SCHEMA = {**interaction_input.SCHEMA, "horizon": 20.0}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {**interaction_input.FIELDS, "horizon": RUN["horizon"]}


@dataclass
class Ch2Run:
    """Everything a chapter-2 run produced."""

    problem: InteractionProblem
    settings: adp.AdpSettings
    dt: float
    K0: np.ndarray
    lqr: CareSolution
    data: adp.AdpData
    result: adp.AdpResult
    kleinman_K: list
    kleinman_P: list
    explore: Trace
    learned: Trace
    optimal: Trace
    horizon: float
    explore_time: float
    wall_time_s: float

    def gain_errors(self) -> list[float]:
        """||K_k - K*|| / ||K*|| for k = 0 .. final (K_0 is the initial gain)."""
        Ks = [it.K for it in self.result.iterations] + [self.result.K]
        return [rel_error(K, self.lqr.K) for K in Ks]


def rel_error(K, K_star) -> float:
    """||K - K*|| / ||K*||, the gain's error relative to the LQR gain; where K* = 0 (a problem whose optimal gain
    is zero, e.g. a zero state weight: nothing to scale by) the absolute error ||K - K*||."""
    d, scale = float(np.linalg.norm(K - K_star)), float(np.linalg.norm(K_star))
    return d / scale if scale > 0 else d


def run(cfg: dict) -> Ch2Run:
    """Run the three phases of section 2.3.1 on the configuration ``cfg`` (see SCHEMA)."""
    t_start = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    pr = interaction_input.problem(cfg)   # the environment, reference and weights as typed objects
    settings = interaction_input.adp_settings(cfg)
    horizon = float(cfg["horizon"])
    t_explore = adp_world.explore_time(pr, settings)
    if horizon <= t_explore:
        raise InputError("horizon", f"must be > the exploration time {t_explore:g} s, got {cfg['horizon']}")
    lqr = solve_problem(pr)
    K0 = adp_world.initial_gain(pr, settings)
    validate.steps("horizon", horizon, adp_world.resolve_dt(pr, K0, settings))   # a run that fits, before any runs
    data, result, loop = adp_world.adapt(pr, settings)
    dt = loop.sim.dt
    n_total = settings.steps(round(horizon / dt) * dt, "horizon", dt)
    n_explore = data.trace.t.size - 1
    xi_T = data.trace.x[-1, :pr.p]
    learned = loop.run(result.K, max(n_total - n_explore, 1), xi0=xi_T, t0=data.trace.t[-1])
    optimal = loop.run(lqr.K, n_total)
    kP, kK = kleinman(pr.A, pr.B, pr.Q, pr.R, K0, tol=0.0, max_iter=len(result.iterations))
    return Ch2Run(pr, settings, dt, K0, lqr, data, result, kK, kP, data.trace, learned, optimal,
                  horizon, t_explore, time.perf_counter() - t_start)


def gain_documents(cfg: dict) -> list[dict]:
    """The ``ricl check`` document of the learner: K0 stabilising and the excitation (2.11)."""
    a = cfg["adp"]
    return [{"controller": "impedance-adaptation",
             "gains": {k: a[k] for k in ("K0", "explore_time", "interval") if a.get(k) is not None},
             **{k: cfg[k] for k in ("environment", "reference", "weights")}}]
