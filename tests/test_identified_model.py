"""The identified-model learner's parts: the environment and the arm identified from a trial's
records, the model of a trial built on them, and the learner on a trial whose optimum no
cost-only learner finds."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from ricl.controllers.reference_adaptation import identified_model
from ricl.ocp.arm import ArmParameters, TwoLinkArm
from ricl.ocp.force_field import RadialField, Wall
from ricl.verify import config
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import ArmTrial
from ricl.verify.parts.trial_model import TrialModel
from ricl.verify.scenarios import ch3


def forces(env, X):
    fn = ca.Function("f", [x := ca.SX.sym("x", 2)], [env.force(x)])
    return np.array([np.asarray(fn(p)).ravel() for p in X])


def test_radial_field_is_identified_from_its_forces(rng):
    true = RadialField([-0.1, 0.25], 0.27, 110.0)
    X = rng.uniform(-0.4, 0.5, (300, 2))
    found = RadialField.identify(X, forces(true, X))
    # exact up to the 1e-12 m^2 that regularises |x - c| in force(): measured 1e-11 m, 2e-10 relative
    np.testing.assert_allclose(found.center, true.center, atol=1e-9)
    assert found.radius == pytest.approx(true.radius, rel=1e-8)
    assert found.stiffness == pytest.approx(true.stiffness, rel=1e-7)


def test_identification_needs_contact(rng):
    X = rng.uniform(-0.4, 0.5, (50, 2))
    assert RadialField.identify(X, np.zeros_like(X)) is None
    F = np.tile([1.0, 0.0], (50, 1))             # parallel forces: the centre is anywhere on a line
    assert RadialField.identify(X, F) is None
    nan = np.full_like(X, np.nan)                 # a failed run's samples are ignored
    assert RadialField.identify(nan, nan) is None


def test_wall_is_identified_from_its_forces(rng):
    true = Wall(0.015, 1000.0, axis=1)
    X = rng.uniform(-0.05, 0.05, (100, 2))
    found = Wall.identify(X, forces(true, X), axis=1)
    assert found.position == pytest.approx(0.015, abs=1e-12) and found.stiffness == pytest.approx(1000.0, rel=1e-12)
    assert Wall.identify(X[:2], forces(true, X[:2]), axis=1) is None
    # 0.05 N noise (forces up to 35 N), 100 samples: over 20 seeds position <= 4.2e-5 m and k <= 1.4e-3 off
    noisy = Wall.identify(X, forces(true, X) + 0.05 * rng.standard_normal(X.shape), axis=1, noise=0.05)
    assert noisy.position == pytest.approx(0.015, abs=1e-4) and noisy.stiffness == pytest.approx(1000.0, rel=5e-3)


@pytest.fixture(scope="module")
def trial():
    return ArmTrial(arm_trial.setup(config.merge(ch3.SCHEMA, {})))


def joint_models_agree(arm, psi, q, qd) -> float:
    """Largest relative difference of M, C, G (3.2) between Psi and the arm's own, over samples."""
    worst = 0.0
    for qk, qdk in zip(q, qd, strict=True):
        for a, b in zip(arm.joint_model(qk, qdk, psi), arm.joint_model(qk, qdk, arm.psi), strict=True):
            a, b = np.asarray(a), np.asarray(b)
            worst = max(worst, np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))
    return worst


def test_arm_is_identified_from_joint_records():
    """Gravity on (every Psi combination that (3.2) contains is excited), a smooth motion sampled at
    1 ms with torques from the arm's own inverse dynamics and a contact force: M, C and G of the fitted
    Psi are the arm's to 1e-9 (measured 1.4e-12), though Psi itself is not (J1 and m2 enter as
    J1 + m2 l1^2, and h1 with m2 as h1 + m2 l1)."""
    arm = TwoLinkArm(ArmParameters(m1=2.0, m2=0.85, l1=0.4, l2=0.4, I1=0.02, I2=0.02, g=9.81))
    dt, t = 1e-3, np.arange(0.0, 2.0, 1e-3)
    q = np.column_stack([0.4 + 0.5 * np.sin(2.1 * t), 1.2 + 0.4 * np.sin(3.3 * t + 0.5)])
    qd = np.column_stack([1.05 * np.cos(2.1 * t), 1.32 * np.cos(3.3 * t + 0.5)])
    qdd = np.column_stack([-2.205 * np.sin(2.1 * t), -4.356 * np.sin(3.3 * t + 0.5)])
    f = np.where(t[:, None] > 1.0, [[0.3, -0.2]], 0.0)   # contact in the second half
    tau = np.array([np.asarray(arm.joint_regressor(a, b, b, c)) @ arm.psi
                    - np.asarray(arm.jacobian(c)).T @ fk for a, b, c, fk in zip(qdd, qd, q, f, strict=True)])
    psi = arm.identify([q], [qd], [tau], [f], dt)
    assert joint_models_agree(arm, psi, q[::50], qd[::50]) < 1e-9
    assert arm.identify([q[:4]], [qd[:4]], [tau[:4]], [f[:4]], dt) is None   # no five-point stencil fits


@pytest.mark.parametrize("over, tol", [
    ({}, 1e-6),                                     # measured 1.2e-8
    ({"field": {"center": [-0.03, 0.18]}}, 1e-6),   # starts inside the field: 3.7e-9 (one untrimmed fit: 2.3)
])
def test_arm_is_identified_from_a_trial(over, tol):
    trial = ArmTrial(arm_trial.setup(config.merge(ch3.SCHEMA, over)))
    m = trial.measure([0.2, 0.3])
    psi = trial.setup.arm.identify([m.q], [m.qd], [m.tau], [m.f], trial.setup.dt)
    assert joint_models_agree(trial.setup.arm, psi, m.q[::40], m.qd[::40]) < tol


def test_model_predicts_trials_it_was_not_fitted_to(trial):
    """Fitted to one run at theta0, the model predicts V at other theta as the trials measure it:
    measured <= 2.5e-10 relative on these four (the fit's own run among them); tolerance 1e-6."""
    model = TrialModel(trial)
    fitted = model.identify([trial.measure([0.2, 0.3])])
    thetas = np.array([[0.2, 0.3], [0.4, 0.2], [0.0, 0.5], [0.55, 0.25]])
    np.testing.assert_allclose(model.costs(thetas, fitted), trial.costs(thetas), rtol=1e-6)


def test_model_reads_nothing_of_the_trial_but_its_structure(trial):
    """A model built on a trial with another field and another arm (same structure) predicts the same
    from the same records, to the bit: the environment's numbers and Psi come only from the records."""
    other = ArmTrial(dataclasses.replace(trial.setup, environment=RadialField([0.3, -0.1], 0.1, 5.0),
                                         arm=TwoLinkArm(ArmParameters(m1=9.0, m2=4.0, l1=0.4, l2=0.4, I1=1.0,
                                                                      I2=1.0))))
    records = [trial.measure([0.2, 0.3])]
    fits = [TrialModel(t).identify(records) for t in (trial, other)]
    V = [TrialModel(t).costs([[0.4, 0.2]], f)[0] for t, f in zip((trial, other), fits, strict=True)]
    assert V[0] == V[1]
    assert TrialModel(trial).costs([[0.4, 0.2]], dataclasses.replace(fits[0], environment=None))[0] < V[0]


def test_learner_finds_the_optimum_that_cost_only_learners_miss():
    """ch3-r100 (R = 100): V* sits at the foot of a cliff, 0.27 m from theta0; Bayesian 29.6 %,
    COBYQA 16.6 % after 15 runs.  The identified-model learner ends where BFGS on the simulated V (the
    ground truth's local step) gains less than 0.01 % more (measured: 2.2e-8)."""
    cfg = config.merge(ch3.SCHEMA, {"weights": {"Q": 1.0, "R": 100.0}})
    trial = ArmTrial(arm_trial.setup(cfg))
    res = identified_model(trial.measure, TrialModel(trial), cfg["theta0"], 15, radius=0.2)
    assert len(res.V) <= 15
    # BFGS on the simulated V from the learner's result (the ground truth's local step) gains nothing
    from scipy.optimize import minimize

    opt = minimize(lambda th: trial.cost_and_gradient(th), res.theta, jac=True, method="BFGS")
    assert res.V_final <= opt.fun * (1 + 1e-4)
    assert np.linalg.norm(res.theta - np.asarray(cfg["theta0"])) > 0.2   # it left theta0's basin


class _Record:
    def __init__(self, V):
        self.V = V


class _Model:
    """A model of V that identifies nothing: ``shift`` moves its minimum away from the true one."""

    def __init__(self, V, shift=(0.0, 0.0)):
        self.V, self.shift, self.calls = V, np.asarray(shift), 0

    def identify(self, records):
        return len(records)

    def costs(self, thetas, fitted):
        self.calls += 1
        return np.array([self.V(th - self.shift) for th in np.asarray(thetas, float).reshape(-1, 2)])


def two_basins(theta):
    """A shallow basin at theta0 = 0 and the deeper one at [0.5, -0.3]."""
    th = np.asarray(theta, float)
    return 1.0 - 0.3 * np.exp(-th @ th / 0.02) - np.exp(-np.sum((th - [0.5, -0.3]) ** 2) / 0.05)


def test_an_exact_model_sends_the_second_run_to_the_global_minimum():
    res = identified_model(lambda th: _Record(two_basins(th)), _Model(two_basins), [0.0, 0.0], 15,
                           radius=0.2)
    # Nelder-Mead stops at a simplex of xatol = 1e-4 radius = 2e-5 (measured: 1e-8 from the minimum)
    np.testing.assert_allclose(res.thetas[1], [0.5, -0.3], atol=2e-5)
    assert len(res.V) <= 15 and res.V_final == pytest.approx(two_basins([0.5, -0.3]), abs=1e-9)
    assert "had been run already" in res.notes[0]    # the third model step proposed the second run again


def test_a_wrong_model_hands_over_to_the_measured_cost():
    """The model's minimum is 5 cm off: the second run lands there, the model proposes it again,
    and COBYQA on the measured cost finishes within the budget."""
    res = identified_model(lambda th: _Record(two_basins(th)), _Model(two_basins, (0.05, 0.0)), [0.0, 0.0],
                           15, radius=0.2)
    np.testing.assert_allclose(res.thetas[1], [0.55, -0.3], atol=2e-5)
    assert len(res.V) == 15 and res.notes and "had been run already" in res.notes[0]
    assert res.V_final - two_basins([0.5, -0.3]) < 1e-4


def test_failed_runs_are_survived_and_reported():
    res = identified_model(lambda th: _Record(float("nan")), _Model(two_basins), [0.0, 0.0], 15,
                           radius=0.2)
    assert len(res.V) == 1 and "every run failed" in res.notes[0]


def test_factory_runs_the_identified_model_learner():
    from ricl import controllers
    from ricl.ocp.errors import InputError

    learner = controllers.make("reference-adaptation", learner="identified-model", theta0=[0.0, 0.0], trials=15,
                               radius=0.2)
    res = learner.run(lambda th: _Record(two_basins(th)), model=_Model(two_basins))
    np.testing.assert_allclose(res.thetas[1], [0.5, -0.3], atol=2e-5)
    with pytest.raises(InputError) as e:
        learner.run(lambda th: _Record(two_basins(th)))
    assert e.value.field == "model" and "identify(records)" in str(e.value)


def test_steps_that_gain_less_than_predicted_hand_over_after_two():
    """V = |theta - [0.3, 0]|^2, the model's minimum at [0.9, 0]: the step to the box edge [0.8, 0] makes V
    worse, the next (within 0.4 m) gains 0.08 of a predicted 0.56; then COBYQA finds the minimum."""
    def true(th):
        return float(np.sum((np.asarray(th) - [0.3, 0.0]) ** 2))

    def bowl(th):
        return float(np.sum(np.asarray(th) ** 2))

    res = identified_model(lambda th: _Record(true(th)), _Model(bowl, (0.9, 0.0)), [0.0, 0.0], 15, radius=0.2)
    np.testing.assert_allclose(res.thetas[1:3], [[0.8, 0.0], [0.4, 0.0]], atol=2e-5)
    assert "2 model steps gained < 0.25" in res.notes[0]
    assert res.V_final < 1e-6


def test_identification_with_a_noisy_sensor(rng):
    """Forces with 0.01 N noise per component (0.03 % of the largest): with noise=0.01 the contact
    samples are those above 0.1 N, and the centre comes within 1e-4 m, radius and K_E within 0.1 %
    (measured on 4 seeds: <= 1.4e-5 m, 2.3e-5 and 3.9e-5); without it every noisy sample counts as
    contact: the |F|^2-weighted centre stays close, but the magnitudes of noise alone spoil K_E and r0."""
    true = RadialField([-0.1, 0.25], 0.27, 110.0)
    X = rng.uniform(-0.4, 0.5, (4000, 2))
    F = forces(true, X) + 0.01 * rng.standard_normal(X.shape)
    found = RadialField.identify(X, F, noise=0.01)
    np.testing.assert_allclose(found.center, true.center, atol=1e-4)
    assert found.radius == pytest.approx(0.27, rel=1e-3) and found.stiffness == pytest.approx(110.0, rel=1e-3)
    naive = RadialField.identify(X, F)   # every sample in the fit of |F|: measured K_E 22.7, r0 0.53 m
    assert naive is None or abs(naive.stiffness / 110.0 - 1) > 0.1


def test_a_scalar_theta_is_refined_by_brents_method():
    class Scalar(_Model):
        def costs(self, thetas, fitted):
            self.calls += 1
            return np.array([self.V(th) for th in np.asarray(thetas, float).reshape(-1, 1)])

    def V(th):
        return 1.0 + float((th[0] - 0.7) ** 2)

    model = Scalar(V)
    res = identified_model(lambda th: _Record(V(th)), model, [1.0], 15, radius=0.2)
    assert res.thetas[1][0] == pytest.approx(0.7, abs=2e-5)   # Brent's xatol = 1e-4 radius
    assert model.calls < 60   # a grid call and two bounded Brent searches per model step: measured 28 in all


def test_model_refuses_inputs_of_the_wrong_shape(trial):
    from ricl.ocp.errors import InputError

    model = TrialModel(trial)
    fitted = model.identify([trial.measure([0.2, 0.3])])
    for thetas in ([0.1, 0.2, 0.3], [[np.nan, 0.2]], []):
        with pytest.raises(InputError) as e:
            model.costs(thetas, fitted)
        assert e.value.field == "thetas" and "rows of 2" in str(e.value)


def test_the_learner_reports_its_last_fit(trial):
    res = identified_model(trial.measure, TrialModel(trial), [0.2, 0.3], 3, radius=0.2)
    assert "radial field, centre [-0.1, 0.25] m, radius 0.27 m, K_E 110 N/m" in res.notes[-1]
    assert res.notes[-1].startswith("the model's last fit, from runs 1-")
