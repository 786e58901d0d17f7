"""Every claim can fail: for each claim id, a named fault that the claim exists to catch, injected into a
short run, turns its verdict to `violated` (a claim no fault can fail is no check).  Where a legitimate change
(a setting) fails a claim, the ledger names it and tests/test_ledger.py runs it."""

from __future__ import annotations

import dataclasses
import itertools
import sys
from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from ricl.controllers import (
    adp,
    arm_cbf,
    impedance,
    kinematic,
    neural_dynamic,
    redundant_impedance,
    robust_dynamic,
    slotine_li,
    unicycle_cbf,
)
from ricl.controllers import reference_adaptation as ra
from ricl.controllers.safety_filter import SafetyFilter
from ricl.ocp import proxemics, unicycle
from ricl.ocp.arm import TABLE_3_1, TwoLinkArm
from ricl.ocp.unicycle import Unicycle
from ricl.verify import adp_world, ledger, scenarios
from ricl.verify.parts import adp_phases, arm_trial, compiled, social, social_loop
from ricl.verify.properties import arm as arm_properties
from ricl.verify.properties import unicycle as unicycle_properties


@dataclass(frozen=True)
class Fault:
    """``what`` the fault is; the ``scenario`` it is injected into, with ``sets`` (the short run the claim
    holds on) and the fault: a ``patch(monkeypatch)`` that plants it and/or ``fault_sets``."""

    what: str
    scenario: str
    sets: tuple = ()
    patch: Callable | None = None
    fault_sets: tuple = ()
    #: the controller (a name of ricl.make) whose law the patch changes, where it changes one
    law: str = ""


def _care_off(mp):   # P of the Riccati solver 3e-9 off: inside solve_care's refusal, outside the claim's 1e-10
    from ricl.ocp import riccati

    solve = riccati._care   # whichever solver gives P (slycot or scipy)
    mp.setattr(riccati, "_care", lambda *a, **k: solve(*a, **k) * (1 + 3e-9))


def _lqr_gain_off(mp):   # the "optimal" loop simulated with a gain 1 % off the Riccati solution's
    solve = adp_phases.solve_problem
    mp.setattr(adp_phases, "solve_problem", lambda *a, **k: dataclasses.replace(s := solve(*a, **k), K=1.01 * s.K))


def _learner_weights(mp):   # the learner is handed 2 R instead of R
    learn = adp_world.learn
    mp.setattr(adp_world, "learn", lambda data, Q, R, K0, st: learn(data, Q, 2 * R, K0, st))


def _corrupt_iterate(mp):   # the first iterate's K flipped and scaled, its P tripled
    learn = adp_world.learn

    def corrupted(*args):
        res = learn(*args)
        it = res.iterations[1]
        it.K, it.P = -5 * it.K, 3 * it.P
        return res
    mp.setattr(adp_world, "learn", corrupted)


def _silent_learner(mp):   # the learner's diagnostics run, but their warnings are dropped
    diagnose = adp._diagnose

    def silent(result, *args, **kwargs):
        diagnose(result, *args, **kwargs)
        result.warnings.clear()
    mp.setattr(adp, "_diagnose", silent)


def _half_adaptation(mp):   # the Slotine-Li adaptation law at half its rate: W of [86] no longer decreases
    law = slotine_li.law

    def half(*args):
        tau, psi_dot, s = law(*args)
        return tau, 0.5 * psi_dot, s
    mp.setattr(slotine_li, "law", half)   # the factory's Slotine-Li controller, whose law ch2-mds-arm runs


def _no_saturation(mp):   # the soft saturation (4.26) removed from the kinematic law
    mp.setattr(compiled, "_LOOPS", {})
    mp.setattr(kinematic, "soft_saturation", lambda z0, k, unit_slope=True: z0)


def _no_sine_saturation(mp):   # the saturation (5.8) removed
    mp.setattr(kinematic, "sine_saturation", lambda z0, limit: z0)


def _no_barrier(mp):   # the barrier terms h, n of (5.13)/(5.15) replaced by G_e, F_e of (4.22)
    mp.setattr(kinematic, "barrier_terms", lambda e, G_e, F_e, constraints, S: (G_e, F_e))


def _weak_decay(mp):   # the law's L_2 in (4.30)/(5.17) a tenth of the L_2 that sets rho
    mp.setattr(compiled, "_LOOPS", {})
    law = kinematic.saturated
    mp.setattr(kinematic, "saturated", lambda g, *a, **k: law(dataclasses.replace(g, L2=g.L2 / 10), *a, **k))


def _reversed_weight_law(mp):   # (5.52) with its sign flipped at a hundredth of its rate: |z| stays inside k_a
    law = neural_dynamic.law

    def reversed_law(*args):
        tau, WM_dot, WP_dot, B1, V2 = law(*args)
        return tau, -0.01 * WM_dot, -0.01 * WP_dot, B1, V2
    mp.setattr(neural_dynamic, "law", reversed_law)


def _psi1_too_small(mp):   # Property 4's psi_1 a tenth of sup |M|: a "bound" that does not bound
    mp.setattr(compiled, "_LOOPS", {})
    evaluate = unicycle_properties.evaluate
    mp.setattr(unicycle_properties, "evaluate", lambda *a, **k: {**evaluate(*a, **k),
                                                                 "psi1": evaluate(*a, **k)["psi1"] / 10})


def _uncorrected_kanayama(mp):   # Kanayama's law [77] without its corrections: omega = omega_r, e_y never corrected
    mp.setattr(compiled, "_LOOPS", {})
    law = kinematic.kanayama
    mp.setattr(kinematic, "kanayama", lambda e, z_r, gains=kinematic.KANAYAMA_GAINS: ca.vertcat(
        law(e, z_r, gains)[0], z_r[1]))


def _torque_dropped(mp):   # the robust law (4.39) returning tau = 0 (its adaptation (4.40) still running)
    mp.setattr(compiled, "_LOOPS", {})
    law = robust_dynamic.law
    mp.setattr(robust_dynamic, "law", lambda g, *a, **k: (0 * law(g, *a, **k)[0], law(g, *a, **k)[1]))


def _wrong_error_dynamics(mp):   # F_e of (4.22) with the wrong sign in the model's identity
    mp.setattr(compiled, "_LOOPS", {})
    terms = unicycle.kanayama_terms
    mp.setattr(unicycle, "kanayama_terms", lambda e, z_r: (-terms(e, z_r)[0], terms(e, z_r)[1]))


def _attracting_field(mp):   # the social force as (4.16) prints it, +grad U: it pulls into the zone
    force = proxemics.interaction_force
    mp.setattr(social, "interaction_force", lambda humans, xi, t, alpha: -force(humans, xi, t, alpha))


def _alpha_ignored(mp):   # the field's strength alpha ignored (always 1)
    force = proxemics.interaction_force
    mp.setattr(social, "interaction_force", lambda humans, xi, t, alpha: force(humans, xi, t, 1.0))


def _pass_through(mp):   # a filter that returns the nominal command whatever the constraints say
    solve = SafetyFilter._filter   # every filter call goes through it (the unicycle filter's too)
    mp.setattr(SafetyFilter, "_filter", lambda self, x, u_nom, t, p, t0: dataclasses.replace(
        solve(self, x, u_nom, t, p, t0), u=np.asarray(u_nom, float).copy()))


def _meddling(mp):   # a filter that changes a command that was already safe
    solve = SafetyFilter._filter   # every filter call goes through it (the unicycle filter's too)

    def meddle(self, x, u_nom, t, p, t0):
        r = solve(self, x, u_nom, t, p, t0)
        return dataclasses.replace(r, u=0.9 * r.u) if r.status == "inactive" else r
    mp.setattr(SafetyFilter, "_filter", meddle)


def _alternative_without_field(mp):   # ricl's alternative law run on the task without the social field
    run = social_loop.run

    def fieldless(cfg):
        if cfg["nominal"] == "kanayama":
            cfg = {**cfg, "social": {**cfg["social"], "alpha": 0.0}}
        return run(cfg)
    mp.setattr(social_loop, "run", fieldless)


def _box_only(mp):   # the unicycle filter keeps its command box and ignores the zones
    solve = unicycle_cbf.UnicycleSafetyFilter.filter

    def box(self, pose, z_nom, t=0.0):
        k = np.array([self.v_max, self.omega_max])
        return dataclasses.replace(solve(self, pose, z_nom, t), u=np.clip(np.asarray(z_nom, float), -k, k))
    mp.setattr(unicycle_cbf.UnicycleSafetyFilter, "filter", box)


#: what _failing_solver plants
SOLVE_FAILS = "the QP solve failing on every call (OSQP, no closed form)"


def _failing_solver(mp):   # every QP to OSQP (no closed form), and OSQP at its iteration limit with a useless iterate
    from ricl.controllers import safety_filter

    mp.setattr(safety_filter._FixedPatternQP, "solve",
               lambda self, A, b, q_u, W=None: (-2, 4000, np.full(self.q.size, np.nan)))
    mp.setattr(safety_filter.SafetyFilter, "_projection", lambda self, *a: None)
    mp.setattr(safety_filter.SafetyFilter, "_scalar_step", lambda self, *a: None)


def _wide_box(mp):   # the unicycle filter built with ten times the velocity limits
    init = unicycle_cbf.UnicycleSafetyFilter.__init__
    mp.setattr(unicycle_cbf.UnicycleSafetyFilter, "__init__", lambda self, humans, v_max=0.35, omega_max=0.3, **kw:
               init(self, humans, v_max=10 * v_max, omega_max=10 * omega_max, **kw))


def _wide_torque_box(mp):   # the arm filter built with 100 times the torque limit
    init = arm_cbf.ArmWorkspaceFilter.__init__
    mp.setattr(arm_cbf.ArmWorkspaceFilter, "__init__", lambda self, *a, tau_max=50.0, **kw:
               init(self, *a, tau_max=100 * tau_max, **kw))


def _impedance_law(transform):
    """Plant a fault in the adaptive impedance law (3.25)-(3.35) of the factory's controller, which the arm trial
    runs (recompiled)."""
    def patch(mp):
        law = impedance.law
        mp.setattr(impedance, "law", lambda g, *args: transform(law, g, *args))
        mp.setattr(compiled, "_LOOPS", {})
    return patch


def _scaled_adaptation(factor):
    def transform(law, g, *args):
        xl_dot, psi_dot, u, z, x_v = law(g, *args)
        return xl_dot, factor * psi_dot, u, z, x_v
    return _impedance_law(transform)


def _gain_K(factor):
    return _impedance_law(lambda law, g, *args: law(dataclasses.replace(g, K=factor * g.K), *args))


def _urdf_law(transform):
    """Plant a fault in the joint-space law of the URDF arm (controllers/redundant_impedance.py, recompiled)."""
    def patch(mp):
        law = redundant_impedance.law
        mp.setattr(redundant_impedance, "law", lambda g, *args: transform(law, g, *args))
        mp.setattr(compiled, "_LOOPS", {})
    return patch


def _urdf_adaptation(factor):
    def transform(law, g, *args):
        xl_dot, psi_dot, *rest = law(g, *args)
        return (xl_dot, factor * psi_dot, *rest)
    return _urdf_law(transform)


def _without_feedforward(law, g, arm, q, qd, x, x_r, f, x_l, psi_hat, *rest):
    return law(g, arm, q, qd, x, x_r, f, x_l, 0 * psi_hat, *rest)


def _urdf_gain(factor):
    return _urdf_law(lambda law, g, *args: law(dataclasses.replace(g, K=factor * g.K), *args))


def _sign_trials(pick):
    """Algorithm 1's 2^m sign trials of steps 3 and 5 replaced by the one sign ``pick`` chooses."""
    def patch(mp):
        module = sys.modules["ricl.controllers.reference_adaptation.algorithm1"]
        product = itertools.product
        mp.setattr(module.itertools, "product", lambda *a, **k: [pick(list(product(*a, **k)))])
    return patch


_one_sign_trial = _sign_trials(lambda signs: signs[0])
_last_sign_trial = _sign_trials(lambda signs: signs[-1])


def _theta_ignored(mp):   # the learner's theta never reaches the reference: every trial runs theta^0
    learn = ra.learn
    mp.setattr(ra, "learn", lambda name, trial, theta0, trials, **kw: learn(name, lambda th: trial(theta0), theta0,
                                                                           trials, **kw))


def _trial_setting(**overrides):
    """A trial that ignores what the trends vary: every variant run with ``overrides`` (weights or field)."""
    def patch(mp):
        setup = arm_trial.setup
        mp.setattr(arm_trial, "setup", lambda cfg: setup({**cfg, **{
            k: (v if k != "field" else {**cfg["field"], **v}) for k, v in overrides.items()}}))
    return patch


def _one_run_learners(mp):   # every learner but Algorithm 1 stops after its first run
    learn = ra.learn

    def stop(name, trial, theta0, trials, **kw):
        res = learn(name, trial, theta0, trials if name == "algorithm1" else 2, **kw)
        return res if name == "algorithm1" else ra.LearningResult(res.thetas[:1], res.V[:1], [0], [])
    mp.setattr(ra, "learn", stop)


SHORT_CH2 = ("horizon=4",)
SHORT_CH3 = ("compare=[]", "trials=3", "ground_truth.grid=2")
TRENDS = ("ground_truth.grid=3", "stiffness_values=[10.0, 110.0]")   # K_E = 10 and 110, where the trend holds
# a stiff, critically damped impedance target on a slow task: x tracks x_t time by time within 1 mm
STIFF_SLOW = ("ground_truth.grid=2", "stiffness_values=[0.0]", "Q_values=[1.0]", "R_values=[1.0]",
              "impedance.G_D=4000", "impedance.C_D=40", "task.duration=12")
SHORT_CH4 = ("horizon=3",)
SHORT_7DOF = ("horizon=0.3", "task.duration=1", "trials=0")
BRIEF_7DOF = ("horizon=0.1", "task.duration=1", "trials=0")   # the flipped adaptation diverges after 0.2 s
MJ_CH3 = ("task.duration=5", "trials=3")                       # theta^0, the probe, one step: 4 MuJoCo trials
LEARN_7DOF = ("horizon=1", "task.duration=1", "trials=3")     # Algorithm 1: theta^0, the probe, one step (10 runs)
FILTER_7DOF = ("horizon=2", "task.duration=2", "filter.tau_max=45")   # the torque box binds near the peak
KEEPOUT = ("horizon=40",)
# |omega| <= 0.1 from a pose heading away: the thesis's (4.30) enters the zone 1.03 m deep, the guard stays out
ALONE = (*KEEPOUT, "compare=[]")   # the thesis's law without ricl's alternatives beside it
TIGHT_TURN = ("horizon=40", "omega_max=0.1", "initial_pose=[0.0, -0.5, 1.5]", "compare=cbf-guard")
CUT = ("horizon=10",)
# a longitudinal error on an almost-still reference: (4.30)/(5.17) solvable exactly, as their proofs assume
EXACT = ("reference.speed=0.0001", "initial_pose=[-0.014142, -0.014142, 0.785398]")
# Theorem 2's region where (4.30) is exact and the saturation is the identity to 1e-10: e_x alone
EXACT_REGION = ("region.e=[0.05, 0.0, 0.0]", "region.eta=0.0", "reference.speed=0.0001", "v_max=20", "omega_max=20")
SIM = ("neural.nodes=20", "horizon=20", "every=10")              # ch5-sim with 20 nodes per element for 20 s
#: (5.40) solved exactly (no floor, Tikhonov 1e-12) and without the robust terms of (5.49): the proof's algebra
SIM_EXACT_INVERSE = (*SIM, "neural.floor=0.0", "neural.mu=1e-12", "neural.s_M=0.0", "neural.s_P=0.0")
SIM_ZONE = (*SIM, "humans.0.center=[0.0, 1.25]", "humans.0.radius=0.15")   # a zone beside the start

FAULTS = {
    "ch2.riccati": Fault("the Riccati solution 3e-9 off", "ch2-mds-plausible", SHORT_CH2, _care_off),
    "ch2.optimal-cost": Fault("the LQR loop run with a gain 1 % off", "ch2-mds-plausible", ("horizon=8",),
                              _lqr_gain_off),
    "ch2.stabilising": Fault("an iterate K_k flipped", "ch2-mds-plausible", SHORT_CH2, _corrupt_iterate),
    "ch2.monotone": Fault("an iterate P_k tripled", "ch2-mds-plausible", SHORT_CH2, _corrupt_iterate),
    "ch2.convergence": Fault("one policy iteration only", "ch2-mds-plausible", SHORT_CH2,
                             fault_sets=("adp.max_iter=1",)),
    "ch2.kleinman": Fault("the learner given 2 R", "ch2-mds-plausible", SHORT_CH2, _learner_weights,
                           law="impedance-adaptation"),
    "ricl.adp-warns": Fault("a noisy result's warnings dropped", "ch2-mds-noise", ("horizon=12",), _silent_learner),
    "ch2.arm-inner-lyapunov": Fault("the Slotine-Li adaptation at half rate", "ch2-mds-arm", (), _half_adaptation,
                                     law="slotine-li"),
    "ricl.arm-learning-exact": Fault("an inner loop too weak to track", "ch2-mds-arm", (),
                                     fault_sets=("inner.Lambda_q=1.0", "inner.K_D=0.05")),
    "ch3.theorem1-W": Fault("the adaptation law (3.35) at half its rate", "ch3-ke10", SHORT_CH3,
                            _scaled_adaptation(0.5), law="adaptive-impedance"),
    "ch3.theorem1-region": Fault("the adaptation law (3.35) at half its rate", "ch3-ke10", SHORT_CH3,
                                 _scaled_adaptation(0.5)),
    "ch3.theorem1-identity": Fault("the law's K twice the K of W's identity", "ch3-ke10", SHORT_CH3, _gain_K(2.0)),
    "ch3.theorem1-L2": Fault("the law's K a hundredth of the K of (3.44)", "ch3-ke10", SHORT_CH3, _gain_K(0.01)),
    "ch3.theorem1-bounded": Fault("the adaptation law (3.35) with its sign flipped (a tenth of its rate)",
                                  "ch3-ke10", SHORT_CH3, _scaled_adaptation(-0.1)),
    "ch3-urdf.theorem1-W": Fault("the adaptation law at half its rate", "ch3-7dof", SHORT_7DOF,
                                 _urdf_adaptation(0.5), law="redundant-impedance"),
    "ch3-urdf.theorem1-identity": Fault("the law's K_q twice the K_q of W's identity", "ch3-7dof", SHORT_7DOF,
                                        _urdf_gain(2.0)),
    "ch3-urdf.theorem1-L2": Fault("the law's feedforward Y Psi_hat dropped", "ch3-7dof", SHORT_7DOF,
                                  _urdf_law(_without_feedforward)),
    "ch3-urdf.theorem1-bounded": Fault("the adaptation law with its sign flipped (3/1000 of its rate)", "ch3-7dof",
                                       BRIEF_7DOF, _urdf_adaptation(-0.003)),
    "ch3-urdf.lemma1": Fault("the 2^m sign trials replaced by one", "ch3-7dof", LEARN_7DOF, _one_sign_trial),
    "ch3-urdf.learning": Fault("trials that run theta^0 whatever theta the learner asks for", "ch3-7dof", LEARN_7DOF,
                               _theta_ignored),
    "mj-ch3.identified-model": Fault("trials that run theta^0 whatever theta the learner asks for",
                                     "mj-ch3-experiment", MJ_CH3, _theta_ignored),
    "mj-ch3.lemma1": Fault("the 2^m sign trials replaced by the last one", "mj-ch3-experiment", MJ_CH3,
                           _last_sign_trial),
    "cbf-arm-urdf.workspace": Fault("a filter that passes the nominal through", "cbf-arm-7dof", FILTER_7DOF,
                                    _pass_through),
    "cbf-arm-urdf.commands": Fault("a filter that passes the nominal through", "cbf-arm-7dof", FILTER_7DOF,
                                   _pass_through),
    "cbf-arm-urdf.solver": Fault(SOLVE_FAILS, "cbf-arm-7dof", FILTER_7DOF, _failing_solver),
    "cbf-arm-urdf.inactive": Fault("a filter that changes a safe command", "cbf-arm-7dof", FILTER_7DOF, _meddling),
    "cbf-arm-urdf.torque-limits": Fault("the filter's torque box 100 times the limit", "cbf-arm-7dof", FILTER_7DOF,
                                        _wide_torque_box),
    "ch3.lemma1": Fault("the 2^m sign trials replaced by one", "ch3-r100", ("compare=[]", "ground_truth.grid=2"),
                        _one_sign_trial, law="reference-adaptation"),
    **{f"ricl.gap-{n}": Fault("the learner stops after its first run", "ch3-ke110", ("ground_truth.grid=2",),
                              _one_run_learners) for n in ra.LEARNERS[1:] + ("identified-model",)},
    "ch3.trend-stiffness": Fault("the field's stiffness ignored (always 110 N/m)", "ch3-trends", TRENDS,
                                 _trial_setting(field={"stiffness": 110.0})),
    "ch3.trend-stiffness-deepest": Fault("the field's stiffness ignored (always 110 N/m)", "ch3-trends", TRENDS,
                                         _trial_setting(field={"stiffness": 110.0})),
    "ch3.no-field": Fault("a field where there is none (always 110 N/m)", "ch3-trends",
                          ("ground_truth.grid=3", "stiffness_values=[0.0, 10.0]"),
                          _trial_setting(field={"stiffness": 110.0})),
    "ch3.no-field-timed": Fault("a field where there is none (always 110 N/m)", "ch3-trends", STIFF_SLOW,
                                _trial_setting(field={"stiffness": 110.0})),
    "ch3.trend-Q": Fault("the weights of (3.9) ignored (always Q = R = 1)", "ch3-trends", TRENDS,
                         _trial_setting(weights={"Q": 1.0, "R": 1.0})),
    "ch3.trend-R": Fault("the weights of (3.9) ignored (always Q = R = 1)", "ch3-trends", TRENDS,
                         _trial_setting(weights={"Q": 1.0, "R": 1.0})),
    "ch4.velocity-limits": Fault("the soft saturation (4.26) removed", "ch4-tracking", SHORT_CH4, _no_saturation,
                                 law="saturated-kinematic"),
    "ch4.gains-4.34": Fault("gains that meet (4.33) only (the thesis's L3 = 20)", "ch4-tracking",
                            (*SHORT_CH4, "gains.L3=10"), fault_sets=("gains.L3=20",)),
    "ch4.gains-4.33": Fault("L3 = 30: 0.25 L3^2 > L1 L2", "ch4-tracking", SHORT_CH4, fault_sets=("gains.L3=30",)),
    "ch4.theorem2-convergence": Fault("Kanayama's law without the corrections of e_y and e_theta",
                                      "ch4-tracking-saturated-kanayama", ("horizon=20",), _uncorrected_kanayama,
                                      law="kanayama"),
    "ch4.theorem3": Fault("the robust law (4.39) returning no torque", "ch4-tracking", ("horizon=10",),
                          _torque_dropped, law="robust-dynamic"),
    "ch4.auxiliary-active": Fault("the thesis's eta(0) = 0 (inside the dead zone chi)", "ch4-tracking",
                                  (*SHORT_CH4, "eta0=[0.1, 0.0, 0.0]"), fault_sets=("eta0=[0.0, 0.0, 0.0]",)),
    "ch5.auxiliary-active": Fault("the thesis's eta(0) = 0 (inside the dead zone chi)", "ch5-kobuki",
                                  ("horizon=5", "eta0=[0.1, 0.0, 0.0]"), fault_sets=("eta0=[0.0, 0.0, 0.0]",)),
    "ch4.theorem2-attainable": Fault("the thesis's limits |v| <= 0.35, |omega| <= 0.3", "ch4-tracking",
                                     ("horizon=2", "v_max=20", "omega_max=20"),
                                     fault_sets=("v_max=0.35", "omega_max=0.3")),
    "ch5.theorem4-attainable": Fault("the thesis's limits |v|, |omega| <= 0.4", "ch5-kobuki",
                                     ("horizon=2", "v_max=20", "omega_max=20"),
                                     fault_sets=("v_max=0.4", "omega_max=0.4")),
    "ch4.theorem2-bound": Fault("the law's L2 a tenth of the L2 behind rho", "ch4-tracking",
                                ("horizon=1", "inner=perfect", *EXACT), _weak_decay),
    "ch4.theorem2-region": Fault("the law's L2 a tenth of the L2 behind rho", "ch4-tracking",
                                 ("horizon=0.1", *EXACT_REGION), _weak_decay),
    "ch5.theorem4-region": Fault("the law's L2 a tenth of the L2 behind rho", "ch5-kobuki",
                                 ("horizon=0.1", "humans=[]", "region.x=[0.0, 0.0]", "region.y=[0.0, 0.0]",
                                  "region.e=[0.05, 0.0, 0.0]", "region.eta=0.0", "region.v_r=[0.0, 0.0]",
                                  "region.omega_r=[0.0, 0.0]"), _weak_decay),
    "ch5.theorem4-bound": Fault("the law's L2 a tenth of the L2 behind rho", "ch5-kobuki",
                                ("horizon=1", "humans=[]", *EXACT), _weak_decay),
    "ch4.theorem3-region": Fault("Property 4's psi_1 a tenth of sup |M|", "ch4-tracking",
                                 ("horizon=0.1", "region.psi_hat=0.0", "region.z=[0.3, 0.3]"), _psi1_too_small),
    "ch4.theorem3-region-printed": Fault("Property 4's psi_1 a tenth of sup |M|", "ch4-tracking",
                                         ("horizon=0.1", "region.psi_hat=0.0", "region.z=[0.3, 0.3]"),
                                         _psi1_too_small),
    "ch4.property4": Fault("viscous friction: |F| grows with speed", "ch4-tracking", SHORT_CH4,
                           fault_sets=("robot.friction_v=1.0",)),
    "ch4.kanayama-dynamics": Fault("F_e of (4.22) with its sign flipped", "ch4-tracking", SHORT_CH4,
                                   _wrong_error_dynamics),
    "ch4.reference-keepout": Fault("the social force attracting, as (4.16) prints it", "ch4-keepout-a1", ALONE,
                                   _attracting_field),
    "ch4.robot-keepout": Fault("the social force attracting, as (4.16) prints it", "ch4-keepout-a1", ALONE,
                               _attracting_field),
    "ricl.social-saturated-keepout": Fault("the alternative run without the social field", "ch4-keepout-a1",
                                           (*KEEPOUT, "compare=kanayama-saturated"), _alternative_without_field),
    "ricl.social-guard-keepout": Fault("a guard that keeps the command box and ignores the zones", "ch4-keepout-a1",
                                       TIGHT_TURN, _box_only),
    "ch4.alpha-trend": Fault("the field's alpha ignored", "ch4-keepout-alpha", KEEPOUT, _alpha_ignored),
    "ch4.alpha-trend-reference": Fault("the field's alpha ignored", "ch4-keepout-alpha", KEEPOUT, _alpha_ignored),
    "ch5.gains-5.21": Fault("gains that meet (5.20) only (L3 = 20)", "ch5-kobuki", ("horizon=5",),
                            fault_sets=("gains.L3=20",)),
    "ch5.gains-5.20": Fault("L3 = 40: 0.25 L3^2 > L1 L2", "ch5-kobuki", ("horizon=5",), fault_sets=("gains.L3=40",)),
    "ch5.theorem4-barrier": Fault("the barrier terms (5.13)/(5.15) dropped", "ch5-kobuki-cut", CUT, _no_barrier,
                                  law="blf-kinematic"),
    "ricl.robot-keepout": Fault("the barrier terms (5.13)/(5.15) dropped", "ch5-kobuki-cut", CUT, _no_barrier),
    "ch5.velocity-limits": Fault("the saturation (5.8) removed", "ch5-kobuki-cut", CUT, _no_sine_saturation),
    "ch5.command-limits": Fault("the saturation (5.8) removed", "ch5-sim", SIM, _no_sine_saturation),
    "ch5.theorem5-velocity": Fault("the saturation (5.8) removed: z_c beyond k_a", "ch5-sim", SIM,
                                   _no_sine_saturation),
    "ch5.theorem5-region": Fault("the weight law (5.52) reversed, at a hundredth of its rate", "ch5-sim",
                                 (*SIM_EXACT_INVERSE, "horizon=0.1"), _reversed_weight_law),
    "ch5.theorem5-region-exact": Fault("the weight law (5.52) reversed, at a hundredth of its rate", "ch5-sim",
                                 (*SIM_EXACT_INVERSE, "horizon=0.1"), _reversed_weight_law),
    "ch5.theorem5-V3": Fault("the weight law (5.52) reversed, at a hundredth of its rate", "ch5-sim", SIM,
                             _reversed_weight_law, law="neural-dynamic"),
    "ch5.theorem4-barrier-dynamic": Fault("the barrier terms (5.13)/(5.15) dropped", "ch5-sim", SIM_ZONE, _no_barrier),
    "cbf.keepout": Fault("a filter that passes the nominal through", "cbf-keepout", KEEPOUT, _pass_through,
                         law="cbf-unicycle"),
    "cbf.forward-invariance": Fault("a filter that passes the nominal through", "cbf-keepout", KEEPOUT,
                                    _pass_through),
    "cbf.commands": Fault("a filter that passes the nominal through", "cbf-keepout", KEEPOUT, _pass_through),
    "cbf.solver": Fault(SOLVE_FAILS, "cbf-keepout", KEEPOUT, _failing_solver),
    "cbf-arm.solver": Fault(SOLVE_FAILS, "cbf-arm", (), _failing_solver),
    "cbf.inactive": Fault("a filter that changes a safe command", "cbf-keepout", KEEPOUT, _meddling),
    "cbf.velocity-limits": Fault("the filter's box ten times the limits", "cbf-keepout", ("horizon=20",), _wide_box),
    "cbf-arm.workspace": Fault("a filter that passes the nominal through", "cbf-arm", (), _pass_through,
                               law="cbf-arm"),
    "cbf-arm.commands": Fault("a filter that passes the nominal through", "cbf-arm", (), _pass_through),
    "cbf-arm.inactive": Fault("a filter that changes a safe command", "cbf-arm", (), _meddling),
    "cbf-arm.torque-limits": Fault("the filter's torque box 100 times the limit", "cbf-arm", (), _wide_torque_box),
}


def _verdicts(scenario: str, sets) -> dict:
    """The claims of ``scenario`` run with ``sets``; a fault's setting replaces the control run's of its key."""
    by_key = {s.split("=", 1)[0]: s for s in sets}
    sc = scenarios.get(scenario)
    return {v.id: v for v in sc.claims(sc.run(sc.resolve(list(by_key.values()))))}


@pytest.mark.parametrize("cid", sorted(FAULTS))
def test_the_fault_turns_the_claim_violated(cid, monkeypatch):
    fault = FAULTS[cid]
    if fault.patch is not None:
        monkeypatch.setattr(compiled, "_LOOPS", {})   # loops compiled before the fault was planted are not reused
        fault.patch(monkeypatch)
    verdicts = _verdicts(fault.scenario, (*fault.sets, *fault.fault_sets))
    assert cid in verdicts, f"{cid} does not apply to {fault.scenario}"
    v = verdicts[cid]
    assert v.verdict == "violated", f"{fault.what}: {v.verdict} ({v.detail})"


CONTROLS = sorted({(f.scenario, f.sets) for f in FAULTS.values()})


@pytest.mark.parametrize("scenario, sets", CONTROLS, ids=[f"{s}{''.join(x)}" for s, x in CONTROLS])
def test_without_the_faults_the_claims_hold(scenario, sets):
    """The same short runs without the faults: each claim holds there, so the fault, not the short run,
    is what fails it."""
    verdicts = _verdicts(scenario, sets)
    claims = [c for c, f in FAULTS.items() if (f.scenario, f.sets) == (scenario, sets)]
    assert {c: verdicts[c].verdict for c in claims} == dict.fromkeys(claims, "holds")


# -- the consistency claims: identities of ricl's symbolic models, faulted in the model itself ---------------------
def _wrap(fn: ca.Function, transform) -> ca.Function:
    """``fn`` with its outputs passed through ``transform`` (same names, inputs and outputs)."""
    ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    outs = fn(*ins)
    outs = outs if isinstance(outs, tuple) else (outs,)
    return ca.Function(fn.name(), ins, list(transform(*outs)), fn.name_in(), fn.name_out())


def _skew(M):
    return M + 1e-3 * ca.norm_fro(M) * ca.DM([[0.0, 1.0], [-1.0, 0.0]])


def _arm(attr: str, transform) -> TwoLinkArm:
    arm = TwoLinkArm(TABLE_3_1)
    setattr(arm, attr, _wrap(getattr(arm, attr), transform))
    return arm


def _robot(transform) -> Unicycle:
    robot = Unicycle()
    robot.reduced = _wrap(robot.reduced, transform)
    return robot


MODEL_FAULTS = {
    "ch3.property1": ("M_R made asymmetric", arm_properties, lambda: arm_properties.evaluate(
        _arm("cartesian_model", lambda M, C, G, Md: (_skew(M), C, G, Md)))),
    "ch3.property2": ("C_R scaled by 1.5", arm_properties, lambda: arm_properties.evaluate(
        _arm("cartesian_model", lambda M, C, G, Md: (M, 1.5 * C, G, Md)))),
    "ch3.property3": ("the regressor Y 1 % off", arm_properties, lambda: arm_properties.evaluate(
        _arm("regressor", lambda Y: (1.01 * Y,)))),
    "ch4.property5": ("M_1 made asymmetric", unicycle_properties, lambda: unicycle_properties.evaluate(
        _robot(lambda M, C, G, F, B, Md: (_skew(M), C, G, F, B, Md)))),
    "ch4.property6": ("C_1 scaled by 1.5", unicycle_properties, lambda: unicycle_properties.evaluate(
        _robot(lambda M, C, G, F, B, Md: (M, 1.5 * C, G, F, B, Md)))),
}


@pytest.mark.parametrize("cid", sorted(MODEL_FAULTS))
def test_a_model_fault_turns_the_consistency_claim_violated(cid):
    what, module, properties = MODEL_FAULTS[cid]
    claim = {c.id: c for c in module.CLAIMS}[cid]
    assert claim.kind == "consistency"
    v = claim.evaluate(SimpleNamespace(properties=properties()))
    assert v.verdict == "violated", f"{what}: {v.verdict} ({v.detail})"
    healthy = (arm_properties.evaluate(TwoLinkArm(TABLE_3_1)) if module is arm_properties
               else unicycle_properties.evaluate(Unicycle()))
    assert claim.evaluate(SimpleNamespace(properties=healthy)).verdict == "holds"


def test_every_controller_has_a_fault_in_its_law():
    """Every controller of ricl.make (its spec) has a fault planted in the law its object and its scenarios share,
    and some claim turns violated under it (:func:`test_the_fault_turns_the_claim_violated`)."""
    from ricl.controllers.specs import SPECS

    laws = {f.law for f in FAULTS.values() if f.law}
    assert laws - set(SPECS) == set(), sorted(laws - set(SPECS))
    assert set(SPECS) - laws == set(), f"controllers without a fault in their law: {sorted(set(SPECS) - laws)}"
    assert all(f.patch is not None for f in FAULTS.values() if f.law), "a law's fault changes its code, not a setting"


#: claims that still have no fault, each with the reason: the list may only shrink
def test_every_claim_has_a_fault():
    """A registered claim without a fault here fails this test; a fault for a claim that no longer exists too."""
    claims = {c.id for name in scenarios.names() for c in scenarios.get(name)._mod().CLAIMS}
    covered = set(FAULTS) | set(MODEL_FAULTS) | {c.claim for st in ledger.STATEMENTS for c in st.change}
    assert claims - covered == set(), sorted(claims - covered)
    assert covered - claims == set(), sorted(covered - claims)
