"""Chapter-3 closed loop: Theorem 1 along a trial at dt and dt/2, exact gradient of V, learners."""

import dataclasses

import numpy as np
import pytest

from ricl.controllers import reference_adaptation as ra
from ricl.controllers.reference_adaptation.bayesian import _star_step as star_step
from ricl.ocp.errors import InputError
from ricl.verify import config
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import ArmTrial
from ricl.verify.scenarios import ch3


@pytest.fixture(scope="module")
def trial():
    return ArmTrial(arm_trial.setup(config.merge(ch3.SCHEMA, {})))


def test_theorem1_identity_converges_at_fourth_order(trial):
    half = ArmTrial(dataclasses.replace(trial.setup, dt=trial.setup.dt / 2))
    res = []
    for t in (trial, half):
        tr = t.run([0.25, 0.3])
        W = tr.signals["W"]
        assert np.max(np.diff(W)) <= 1e-9 * W[0]      # W non-increasing (3.42)
        res.append(np.max(np.abs(W - W[0] + tr.state("Zint"))) / W[0])
    assert res[0] < 1e-8
    assert res[0] / res[1] > 8  # RK4: 16


@pytest.mark.parametrize("theta", [[0.2, 0.3], [0.25, 0.3]])  # the second grazes the field's kink
def test_gradient_two_independent_ways(trial, theta):
    # forward sensitivities of the RK4 loop vs central differences of the simulated V (h = 1e-6);
    # measured agreement <= 5e-8 relative, tolerance 1e-5
    theta = np.array(theta)
    V, g = trial.sensitivity_gradient(theta)
    V_fd, fd = trial.cost_and_gradient(theta)
    assert V == pytest.approx(V_fd, rel=1e-12)
    np.testing.assert_allclose(g, fd, rtol=1e-5)


def bowl(theta):
    d = np.asarray(theta) - np.array([0.3, -0.2])
    return 1.0 + d @ np.array([[2.0, 0.5], [0.5, 1.0]]) @ d


@pytest.mark.parametrize("name", ["quadratic-model", "cobyqa"])
def test_model_based_learners_find_a_quadratic_minimum(name):
    res = ra.learn(name, bowl, [0.0, 0.0], 15, radius=0.2)
    assert len(res.V) <= 15
    assert res.V_final - 1.0 < 1e-6


def test_quadratic_model_stops_once_its_trust_radius_is_spent():
    """A large budget on an exactly quadratic V: the radius halves on every run past the minimum;
    the learner stops (no division by a zero radius, a warning that the test configuration makes an error)."""
    res = ra.quadratic_model(bowl, [0.0, 0.0], 5000, radius=0.2)
    assert len(res.V) < 200 and res.notes and "trust radius" in res.notes[0]
    assert res.V_final - 1.0 < 1e-12


def two_basins(theta):
    """A basin at theta0's side (V = 1.2 at [0.1, 0]) and the global one at [-0.45, 0.15]
    (V = 1), behind a ridge: what a local learner started at [0.2, 0] cannot see."""
    th = np.asarray(theta, float)
    near = 1.2 + 4.0 * np.sum((th - [0.1, 0.0]) ** 2)
    far = 1.0 + 4.0 * np.sum((th - [-0.45, 0.15]) ** 2)
    return float(min(near, far))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_bayesian_learner_finds_the_basin_behind_a_ridge(seed):
    res = ra.learn("bayesian", two_basins, [0.2, 0.0], 15, radius=0.2, seed=seed)
    assert len(res.V) == 15
    assert res.V_final < 1.01                        # the global basin, within 1 %
    local = ra.learn("quadratic-model", two_basins, [0.2, 0.0], 15, radius=0.2)
    assert local.V_final > 1.19                      # the local learner stays in the near one


def test_bayesian_learner_is_seeded_and_survives_failed_runs():
    def cost(th):   # the arm "leaves its workspace" for theta_1 < -0.15: the star's run at [-0.2, 0] fails
        return np.nan if th[0] < -0.15 else bowl(th)
    a, b = (ra.bayesian(cost, [0.0, 0.0], 12, radius=0.2, seed=3) for _ in range(2))
    assert np.array_equal(np.array(a.thetas), np.array(b.thetas))
    assert any(np.isnan(a.V)) and np.isfinite(a.V_final) and a.V_final < 1.01
    c = ra.bayesian(cost, [0.0, 0.0], 12, radius=0.2, seed=4)
    assert not np.array_equal(np.array(a.thetas), np.array(c.thetas))


def test_star_step_is_the_separable_newton_step():
    r = 0.2

    def star(f):
        return np.array([f(np.zeros(2))] + [f(s * r * e) for e in np.eye(2) for s in (1.0, -1.0)])
    # separable quadratic, minimum [0.13, -0.07] inside the +-r box: the parabola is the function, so the
    # step is exact up to round-off (V ~ 1, differences over r^2 = 0.04: ~1e-14)
    np.testing.assert_allclose(star_step(star(lambda th: 1 + 3 * (th[0] - 0.13) ** 2 + (th[1] + 0.07) ** 2), r),
                               [0.13, -0.07], atol=1e-12)
    # minimum beyond r on axis 0: clipped; concave on axis 1 (maximum at -0.05, so V(+r) < V(-r)):
    # r toward the lower run
    step = star_step(star(lambda th: 1 + (th[0] - 0.5) ** 2 - (th[1] + 0.05) ** 2), r)
    np.testing.assert_allclose(step, [0.2, 0.2])
    # a failed run on axis 0 leaves that component at 0; axis 1's parabola is exact (round-off as above)
    V = star(lambda th: 1 + (th[0] - 0.1) ** 2 + (th[1] - 0.1) ** 2)
    V[2] = np.nan
    np.testing.assert_allclose(star_step(V, r), [0.0, 0.1], atol=1e-12)


def test_bayesian_never_repeats_a_star_run():
    # minimum beyond r along theta_1, a failed run along theta_2: the step would be +r e_1, the
    # star's second run
    def cost(th):
        return np.nan if th[1] < -0.1 else 2.0 + (th[0] - 0.5) ** 2 + th[1] ** 2
    assert np.allclose(star_step(np.array([cost(t) for t in ([0, 0], [.2, 0], [-.2, 0], [0, .2], [0, -.2])]),
                                     0.2), [0.2, 0.0])
    res = ra.bayesian(cost, [0.0, 0.0], 8, radius=0.2)
    U = np.array(res.thetas)
    assert min(np.linalg.norm(U[i] - U[j]) for i in range(len(U)) for j in range(i)) > 1e-9


def test_bayesian_runs_the_star_step_sixth():
    res = ra.bayesian(bowl, [0.0, 0.0], 8, radius=0.2)
    np.testing.assert_allclose(res.thetas[5], star_step(np.array(res.V[:5]), 0.2))
    assert np.linalg.norm(res.thetas[5]) > 0


@pytest.mark.parametrize("reach", [0.25, 0.5])
def test_bayesian_seventh_run_stays_near_the_best(reach):
    """Run 2m + 3 searches only within reach half-widths (half = 4 radius = 0.8) of the best run. On
    this cost (a steep rise below theta_1 = 0.35, gentle slopes beyond) the unrestricted expected
    improvement jumps 0.7 from the best run (reach = 2: the whole box)."""
    def wall(th):
        return float(1.0 + 50.0 * max(0.0, 0.35 - th[0]) ** 2 + 0.3 * abs(th[0] - 0.35) + 0.1 * (th[1] - 0.2) ** 2)
    res = ra.bayesian(wall, [0.2, 0.3], 12, radius=0.2, reach=reach)
    best = np.array(res.thetas[int(np.argmin(res.V[:6]))])
    assert np.max(np.abs(res.thetas[6] - best)) <= reach * 0.8 + 1e-12
    free = ra.bayesian(wall, [0.2, 0.3], 12, radius=0.2, reach=2.0)
    assert np.max(np.abs(free.thetas[6] - best)) > 0.5 * 0.8


def test_bayesian_learner_scalar_theta():
    res = ra.bayesian(lambda th: 2.0 + (th[0] - 0.857) ** 2, [1.0], 10, radius=0.2)
    assert res.V_final <= 1.01 * 2.0     # the criterion: within 1 % of V* = 2


def test_algorithm1_runs_2m_sign_trials_per_iterate():
    res = ra.algorithm1(bowl, [0.0, 0.0], 2 + 4 * 3)
    assert len(res.V) == 14 and len(res.accepted) == 5
    # (3.18) drives V toward 0, not V* = 1: the iterates do not settle at the minimum
    assert min(res.V) > 1.0


def test_failed_runs_rank_last():
    calls = iter([1.0, 0.9, np.nan, np.nan, np.nan, np.nan])
    res = ra.algorithm1(lambda th: next(calls), [0.0, 0.0], 6)
    assert res.accepted == [0, 1] and "cannot continue" in res.notes[0]


def test_chapter2_with_arm_inner_loop():
    from ricl.verify import scenarios
    from ricl.verify.claims import evaluate
    from ricl.verify.scenarios import ch2_arm

    sc = scenarios.get("ch2-mds-arm")
    r = ch2_arm.run(sc.resolve())
    verdicts = {v.id: v for v in evaluate(ch2_arm.CLAIMS, r)}
    assert verdicts["ch2.arm-inner-lyapunov"].verdict == "holds"
    assert r.explore.signals["joint_error"].max() > 1e-3   # the inner loop does not track perfectly...
    assert r.error < 1e-4                                   # ...yet the off-policy data give K*


def test_jit_leaves_no_files_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    setup = arm_trial.setup(config.merge(ch3.SCHEMA, {"dt": 2e-3}))  # a new structure: compiles now
    ArmTrial(setup).cost([0.2, 0.3])
    assert list(tmp_path.iterdir()) == []


def test_lemma1_check_names_the_iterates_of_the_largest_rise():
    """V over theta^0 (start), theta^1 (probe), theta^2, ...: the rise 0.4153 -> 1.044 is from j = 1 to 2."""
    from types import SimpleNamespace

    from ricl.verify.scenarios import ch3

    V = [0.4262, 0.4153, 1.0439, 0.4830, 0.4429]
    run = SimpleNamespace(primary=SimpleNamespace(result=SimpleNamespace(V=V, accepted=list(range(5)))))
    check = ch3._V_monotone(run)
    assert check.margin == pytest.approx(-(1.0439 - 0.4153))
    assert "at j = 1 (V(theta^1) = 0.4153, V(theta^2) = 1.044)" in check.detail


@pytest.mark.parametrize("name, most", [("bayesian", ra.BAYESIAN_MAX_TRIALS), ("quadratic-model", ra.MAX_TRIALS),
                                        ("cobyqa", ra.MAX_TRIALS), ("algorithm1", ra.MAX_TRIALS)])
def test_a_trials_budget_beyond_the_learners_limit_is_refused_before_any_run(name, most):
    runs = []
    with pytest.raises(InputError, match=f"at most {most}"):
        ra.learn(name, lambda th: runs.append(th) or bowl(th), [0.0, 0.0], most + 1)
    assert runs == []


@pytest.mark.parametrize("names, most, why", [
    ({"identified-model"}, ra.BAYESIAN_MAX_TRIALS, "identified-model learner"),
    ({"algorithm1", "cobyqa"}, 2501, "Algorithm 1 runs 2^m = 4"),
    ({"cobyqa"}, ra.MAX_TRIALS, "at most 10000 runs")])
def test_the_scenario_trials_limit_names_the_learner_that_sets_it(names, most, why):
    import re

    ch3._trials_fit(most, names, 2)
    with pytest.raises(InputError, match=f"at most {most} with .*{re.escape(why)}") as e:
        ch3._trials_fit(most + 1, names, 2)
    assert ("bayesian" in str(e.value)) == ("bayesian" in names)
