r"""The simulated world that feeds the ADP learner of :mod:`ricl.controllers.adp` (Step 1 of 2.2).

The world knows the environment (A, B of the interaction problem (2.18)/(2.26)); the learner does
not.  :class:`Loop` is the interaction loop f = -K xi + scale nu(t) compiled once (the environment,
the noisy measurements the robot integrates (2.13), the running cost); :func:`collect` runs Step 1
and hands the learner only what a robot measures; :func:`adapt` is Steps 1-3, the Python form of
``ricl adp``.  The world also picks the RK4 step from the loop's fastest mode (:func:`resolve_dt`),
which needs the Riccati solution of the true A, B: a harness's choice, never the learner's.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.controllers.adp import (
    AdpData,
    AdpResult,
    AdpSettings,
    data_from_samples,
    learn,
    measurement_integrands,
    unknowns,
)
from ricl.controllers.exploration import exploration
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.interaction import InteractionProblem
from ricl.ocp.lti import LinearPlant
from ricl.ocp.simulate import Simulator, Trace

#: what the world simulates: an interaction problem of chapter 2 or a user's LTI plant (the same interface)
Problem = InteractionProblem | LinearPlant


def explore_time(problem: Problem, settings: AdpSettings) -> float:
    """Length of Step 1: ``settings.explore_time`` or the automatic default (see AdpSettings)."""
    if settings.explore_time is not None:
        return settings.explore_time
    need = unknowns(problem.p, problem.q)
    return round(max(2.0, 2 * need * settings.interval), 12)


def resolve_dt(problem: Problem, K0: np.ndarray, settings: AdpSettings) -> float:
    """The world's RK4 step: ``settings.dt`` or an automatic one resolving the fastest mode."""
    if settings.dt is not None:
        return settings.dt
    from ricl.ocp.riccati import solve_problem

    K_star = solve_problem(problem, crosscheck=()).K
    fastest = max(np.abs(np.linalg.eigvals(problem.A - problem.B @ K)).max() for K in (K0, K_star))
    dt_max = min(1e-3, 0.05 / max(fastest, 1e-12))
    per = settings.interval / dt_max
    if not per <= validate.MAX_STEPS:
        raise InputError("adp.dt", f"the automatic step resolving the fastest closed-loop mode (|lambda| = "
                         f"{fastest:.3g} 1/s) would be {dt_max:.3g} s, {per:.3g} steps per interval: the environment "
                         "is too stiff for a simulated exploration; set adp.dt or soften the environment")
    return settings.interval / max(np.ceil(per - 1e-9), 1.0)   # at least one step per interval


def initial_gain(problem: Problem, settings: AdpSettings) -> np.ndarray:
    """K0 of ``settings`` (validated), or the default unit damping/stiffness about x_d."""
    if settings.K0 is None:
        return problem.default_K0()
    return validate.matrix("adp.K0", settings.K0, (problem.q, problem.p))


def state_size(p: int, q: int) -> int:
    """Size of the loop state of :func:`loop_functions`."""
    return p + p * p + p * q + q + 1


def loop_functions(problem: Problem) -> tuple[ca.Function, ca.Function]:
    """ODE and named signals of the exploration/learned loop, from one set of expressions.

    ODE ``(t, s, w, p) -> sdot``.  State s = [xi, cum int xi_m (x) xi_m, cum int xi_m (x) f_m,
    cum int f_m^2, cum cost]; held input w: measurement noise [n_e, n_f]; parameter p:
    [vec(K), exploration scale].  f = -K xi + scale nu(t) acts on the environment; xi_m, f_m are
    the noisy measurements the learner integrates.  Signals: the applied force f and x_d.
    """
    p, q = problem.p, problem.q
    ne = problem.noisy_states
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", state_size(p, q))
    w = ca.SX.sym("w", ne + q)
    par = ca.SX.sym("par", p * q + 1)
    xi = s[:p]
    K = ca.reshape(par[:p * q], q, p)
    f = -ca.mtimes(K, xi) + exploration(t, q, par[-1])
    xi_m = xi + ca.vertcat(w[:ne], ca.SX.zeros(p - ne))
    f_m = f + w[ne:]
    rhs = ca.vertcat(problem.ode(xi, f), measurement_integrands(xi_m, f_m), problem.running_cost(xi, f))
    extra = problem.outputs(xi, f)
    names = ["t", "s", "w", "p"]
    return (ca.Function("adp_loop", [t, s, w, par], [rhs], names, ["sdot"]),
            ca.Function("adp_signals", [t, s, w, par], [f, *extra.values()], names, ["f", *extra]))


class Loop:
    """The interaction loop of one problem, compiled once and reused for every phase."""

    def __init__(self, problem: Problem, dt: float = 1e-3):
        self.problem = problem
        p, q = problem.p, problem.q
        names = problem.state_names + [f"Ixx{i}" for i in range(p * p)] + \
            [f"Ixu{i}" for i in range(p * q)] + [f"Iff{i}" for i in range(q)] + ["cost"]
        ode, self.signals = loop_functions(problem)
        self.sim = Simulator(ode, dt, names)

    def run(self, K, duration_steps: int, *, xi0=None, t0: float = 0.0, scale: float = 0.0,
            noise: np.ndarray | None = None) -> Trace:
        """Simulate f = -K xi + scale nu for ``duration_steps`` steps from ``xi0``."""
        from ricl.ocp.simulate import evaluate_signals

        pr = self.problem
        s0 = np.zeros(self.sim.nx)
        s0[:pr.p] = pr.xi0 if xi0 is None else xi0
        par = np.concatenate([np.asarray(K, float).ravel(order="F"), [scale]])
        trace = self.sim.run(s0, duration_steps, t0=t0, u=noise, p=par)
        trace.signals.update(evaluate_signals(self.signals, trace, par))
        return trace


def collect(problem: Problem, settings: AdpSettings, loop: Loop | None = None) -> AdpData:
    """Step 1: run f = -K0 xi + nu for ``explore_time`` and measure (2.13).

    Refuses a K0 that does not stabilise the environment (the learner cannot tell; the
    simulated world can, and Remark 5 requires it).
    """
    K0 = initial_gain(problem, settings)
    eig = problem.closed_loop_env_eigenvalues(K0)
    if eig.real.max() >= 0:
        which = "the default K0 (unit damping and stiffness about x_d)" if settings.K0 is None else "K0"
        what = "plant" if isinstance(problem, LinearPlant) else "environment"
        raise InputError(
            "adp.K0", f"{which} does not stabilise the {what}: closed-loop eigenvalue(s) "
            f"{np.round(eig[eig.real >= 0], 4).tolist()} have Re >= 0 (policy iteration from it "
            "converges to a wrong, non-stabilising Riccati solution); set adp.K0 to a stabilising gain",
        )
    T = explore_time(problem, settings)
    ratio = T / settings.interval
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        raise InputError("adp.explore_time", f"must be a multiple of adp.interval = {settings.interval:g} s, got {T:g}")
    dt = loop.sim.dt if loop is not None else resolve_dt(problem, K0, settings)
    loop = loop or Loop(problem, dt)
    per = settings.steps(settings.interval, "interval", dt)
    n_steps = per * int(round(ratio))
    if n_steps > validate.MAX_STEPS:
        how = "adp.dt" if settings.dt is not None else "the automatic dt (resolving the fastest closed-loop mode)"
        raise InputError("adp.explore_time", f"{T:g} s is {n_steps:.3g} steps of {how} = {dt:.3g} s; one run takes "
                         f"at most {validate.MAX_STEPS:.0e}")
    p, q = problem.p, problem.q
    ne = problem.noisy_states
    how = "adp.dt" if settings.dt is not None else "the automatic step resolving the fastest closed-loop mode"
    validate.trace_size("adp.explore_time", n_steps + 1, state_size(p, q) + 2 * (ne + q),
                        f" at dt = {dt:.3g} s ({how})")
    rng = np.random.default_rng(settings.seed)
    noise = settings.noise_std * rng.standard_normal((n_steps + 1, ne + q))
    trace = loop.run(K0, n_steps, scale=settings.exploration_scale, noise=noise[:-1])
    xi_m = trace.x[:, :p].copy()
    xi_m[:, :ne] += noise[:, :ne]
    return data_from_samples(xi_m, trace.x[:, p:p + p * p + p * q + q], per, q, settings, dt, trace)


def adapt(problem: Problem, settings: AdpSettings) -> tuple[AdpData, AdpResult, Loop]:
    """Steps 1-3 on the simulated world: :func:`collect` then :func:`learn`.

    Parameters
    ----------
    problem : the interaction problem (:func:`ricl.verify.interaction_input.problem`) or an LTI plant
        (:class:`ricl.ocp.lti.LinearPlant`), whose model the learner does not read.
    settings : :class:`ricl.controllers.adp.AdpSettings` (times in s, noise in the signals' units).

    Returns
    -------
    (data, result, loop) : the measured data of (2.13), the :class:`ricl.controllers.adp.AdpResult`
        (K, P, iterations, warnings) and the simulated loop.

    With the automatic dt, an ill-conditioned policy evaluation (cond(Theta) > 1e6) amplifies
    the RK4 error of the recorded integrals; the world then records again at dt/4 (RK4 error
    /256) and the learner starts over (docs/deviations.md, "The simulated world's time step").
    """
    if not isinstance(problem, Problem):
        raise InputError("problem", "must be an interaction problem (ricl.verify.interaction_input.problem) or an "
                                    f"LTI plant (ricl.ocp.lti.LinearPlant), got {type(problem).__name__}")
    if not isinstance(settings, AdpSettings):
        raise InputError("settings", f"must be ricl.controllers.adp.AdpSettings, got {type(settings).__name__}")
    K0 = initial_gain(problem, settings)
    dt = resolve_dt(problem, K0, settings)
    loop = Loop(problem, dt)
    data = collect(problem, settings, loop)
    result = learn(data, problem.Q, problem.R, K0, settings)
    if settings.dt is None and result.diagnostics["cond"] > 1e6:
        loop = Loop(problem, dt / 4)
        data = collect(problem, settings, loop)
        result = learn(data, problem.Q, problem.R, K0, settings)
        result.diagnostics["dt_refined"] = True
    return data, result, loop

