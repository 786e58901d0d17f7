"""The identified-model learner's parts: environment identification from measured forces, the
impedance model of a trial, and the learner on a trial whose optimum no cost-only learner finds."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.identified_model import identified_model
from ocp.force_field import RadialField, Wall
from verify import ch3, config
from verify.ch3_loop import ArmTrial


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
    return ArmTrial(ch3.setup(config.merge(ch3.SCHEMA, {})))


def test_model_reproduces_the_trial_its_z_comes_from(trial):
    """With the measured z as input the model's V is the trial's: the difference is the z held at each
    step's mean (second order in dt): measured 4.2e-6 relative at dt = 1 ms, 1.1e-6 at 0.5 ms, 2.6e-7 at 0.25 ms."""
    import dataclasses

    errs = []
    for t in (trial, ArmTrial(dataclasses.replace(trial.setup, dt=trial.setup.dt / 2))):
        m = t.measure([0.25, 0.3])
        env = RadialField.identify(m.x, m.f)
        errs.append(abs(t.model().costs([[0.25, 0.3]], env, m.z)[0] / m.V - 1))
    assert errs[0] < 1e-5 and errs[0] / errs[1] > 3


def test_model_with_z_zero_is_the_target_impedance(trial):
    """z = 0, no field: M_D x'' + C_D x' + G_D (x - x_r) = 0 (3.25) integrated independently (scipy, rtol
    1e-10).  Measured agreement 4e-14 (RK4 at 1 ms on this slow linear filter); tolerance 1e-8."""
    st, theta = trial.setup, np.array([0.1, 0.4])
    M, C, G = (np.asarray(getattr(st.gains, k)) for k in ("M_D", "C_D", "G_D"))

    def x_r(t):
        s = min(t / st.duration, 1.0)
        return (1 - s) ** 2 * st.x_start + 2 * s * (1 - s) * theta + s**2 * st.x_end

    def x_t(t):
        s = min(t / st.duration, 1.0)
        return (1 - s) ** 2 * st.x_start + s**2 * st.x_end

    def rhs(t, y):
        x, v = y[:2], y[2:4]
        e = x - x_t(t)
        return np.concatenate([v, np.linalg.solve(M, -C @ v - G @ (x - x_r(t))), [e @ st.Q @ e]])

    sol = solve_ivp(rhs, (0, st.duration), np.zeros(5), rtol=1e-10, atol=1e-13, max_step=0.01)
    V_model = trial.model().costs([theta], None, np.zeros((trial.n_steps + 1, 2)))[0]
    assert V_model == pytest.approx(sol.y[4, -1], rel=1e-8)


def test_learner_finds_the_optimum_that_cost_only_learners_miss():
    """ch3-r100 (R = 100): V* sits at the foot of a cliff, 0.27 m from theta0; Bayesian 29.6 %,
    COBYQA 16.6 % after 15 runs.  The identified-model learner ends where BFGS on the simulated V (the
    ground truth's local step) gains less than 0.01 % more (the full ground truth: 1.9e-5 above V*)."""
    cfg = config.merge(ch3.SCHEMA, {"weights": {"Q": 1.0, "R": 100.0}})
    trial = ArmTrial(ch3.setup(cfg))
    res = identified_model(trial.measure, trial.model(), RadialField.identify, cfg["theta0"], 15, radius=0.2)
    assert len(res.V) <= 15
    # BFGS on the simulated V from the learner's result (the ground truth's local step) gains nothing
    from scipy.optimize import minimize

    opt = minimize(lambda th: trial.cost_and_gradient(th), res.theta, jac=True, method="BFGS")
    assert res.V_final <= opt.fun * (1 + 1e-4)
    assert np.linalg.norm(res.theta - np.asarray(cfg["theta0"])) > 0.2   # it left theta0's basin


class _Record:
    def __init__(self, V):
        self.V, self.x, self.f, self.z = V, np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2))


class _Model:
    """A model of V (no environment, no z): ``shift`` moves its minimum away from the true one."""

    def __init__(self, V, shift=(0.0, 0.0)):
        self.V, self.shift, self.calls = V, np.asarray(shift), 0

    def costs(self, thetas, environment, z):
        self.calls += 1
        return np.array([self.V(th - self.shift) for th in np.asarray(thetas, float).reshape(-1, 2)])


def two_basins(theta):
    """A shallow basin at theta0 = 0 and the deeper one at [0.5, -0.3]."""
    th = np.asarray(theta, float)
    return 1.0 - 0.3 * np.exp(-th @ th / 0.02) - np.exp(-np.sum((th - [0.5, -0.3]) ** 2) / 0.05)


def test_an_exact_model_sends_the_second_run_to_the_global_minimum():
    res = identified_model(lambda th: _Record(two_basins(th)), _Model(two_basins), lambda X, F: None,
                           [0.0, 0.0], 15, radius=0.2)
    # Nelder-Mead stops at a simplex of xatol = 1e-4 radius = 2e-5 (measured: 1e-8 from the minimum)
    np.testing.assert_allclose(res.thetas[1], [0.5, -0.3], atol=2e-5)
    assert len(res.V) <= 15 and res.V_final == pytest.approx(two_basins([0.5, -0.3]), abs=1e-9)
    assert "had been run already" in res.notes[0]    # the third model step proposed the second run again


def test_a_wrong_model_hands_over_to_the_measured_cost():
    """The model's minimum is 5 cm off: the second run lands there, the model proposes it again,
    and COBYQA on the measured cost finishes within the budget."""
    res = identified_model(lambda th: _Record(two_basins(th)), _Model(two_basins, (0.05, 0.0)), lambda X, F: None,
                           [0.0, 0.0], 15, radius=0.2)
    np.testing.assert_allclose(res.thetas[1], [0.55, -0.3], atol=2e-5)
    assert len(res.V) == 15 and res.notes and "had been run already" in res.notes[0]
    assert res.V_final - two_basins([0.5, -0.3]) < 1e-4


def test_failed_runs_are_survived_and_reported():
    res = identified_model(lambda th: _Record(float("nan")), _Model(two_basins), lambda X, F: None,
                           [0.0, 0.0], 15, radius=0.2)
    assert len(res.V) == 1 and "every run failed" in res.notes[0]


def test_factory_runs_the_identified_model_learner():
    import controllers
    from ocp.errors import InputError

    learner = controllers.make("reference-adaptation", learner="identified-model", theta0=[0.0, 0.0], trials=15,
                               radius=0.2)
    res = learner.run(lambda th: _Record(two_basins(th)), model=_Model(two_basins), identify=lambda X, F: None)
    np.testing.assert_allclose(res.thetas[1], [0.5, -0.3], atol=2e-5)
    with pytest.raises(InputError) as e:
        learner.run(lambda th: _Record(two_basins(th)))
    assert e.value.field == "model" and "identify=" in str(e.value)


def test_steps_that_gain_less_than_predicted_hand_over_after_two():
    """V = |theta - [0.3, 0]|^2, the model's minimum at [0.9, 0]: the step to the box edge [0.8, 0] makes V
    worse, the next (within 0.4 m) gains 0.08 of a predicted 0.56; then COBYQA finds the minimum."""
    def true(th):
        return float(np.sum((np.asarray(th) - [0.3, 0.0]) ** 2))

    def bowl(th):
        return float(np.sum(np.asarray(th) ** 2))

    res = identified_model(lambda th: _Record(true(th)), _Model(bowl, (0.9, 0.0)), lambda X, F: None, [0.0, 0.0], 15,
                           radius=0.2)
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
        def costs(self, thetas, environment, z):
            self.calls += 1
            return np.array([self.V(th) for th in np.asarray(thetas, float).reshape(-1, 1)])

    def V(th):
        return 1.0 + float((th[0] - 0.7) ** 2)

    model = Scalar(V)
    res = identified_model(lambda th: _Record(V(th)), model, lambda X, F: None, [1.0], 15, radius=0.2)
    assert res.thetas[1][0] == pytest.approx(0.7, abs=2e-5)   # Brent's xatol = 1e-4 radius
    assert model.calls < 60   # a grid call and two bounded Brent searches per model step: measured 28 in all


def test_model_refuses_inputs_of_the_wrong_shape(trial):
    from ocp.errors import InputError

    model, z = trial.model(), np.zeros((trial.n_steps + 1, 2))
    for thetas, field in (([0.1, 0.2, 0.3], "thetas"), ([[np.nan, 0.2]], "thetas")):
        with pytest.raises(InputError) as e:
            model.costs(thetas, None, z)
        assert e.value.field == field
    with pytest.raises(InputError) as e:
        model.costs([[0.1, 0.2]], None, z[:-1])
    assert e.value.field == "z" and f"({trial.n_steps + 1}, 2)" in str(e.value)
