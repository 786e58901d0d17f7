"""ADP impedance adaptation (2.11)-(2.14) against CARE and model-based Kleinman, and its traps."""

import numpy as np
import pytest

from ricl.controllers import adp
from ricl.ocp.errors import InputError
from ricl.ocp.riccati import kleinman, solve_care
from ricl.verify import adp_world

CASES = {
    "mds-n1": dict(kind="mass-damping-stiffness", M=0.7, C=0.3, G=2.0, U=-0.8, Q1=0.5, Q2=3.0, R=0.4),
    "ds-n1": dict(kind="damping-stiffness", C=0.6, G=0.4, U=-0.3, Q2=2.0, R=1.5),
    "mds-thesis": dict(kind="mass-damping-stiffness", M=0.01, C=0.01, G=1.0, U=-18.0),
    "ds-thesis": dict(kind="damping-stiffness", C=0.001, G=1.0, U=-18.0),
    "mds-n2": dict(kind="mass-damping-stiffness", M=[[1.0, 0.2], [0.2, 0.6]], C=[[0.8, 0.1], [0.1, 0.4]],
                   G=[[1.5, -0.3], [-0.3, 0.9]], U=[[-0.4, 1.5], [-1.5, -0.4]], V=np.eye(2), z0=[0.2, 0.1],
                   Q1=np.eye(2), Q2=2 * np.eye(2), R=np.eye(2)),
    "mds-n2-real-U": dict(kind="mass-damping-stiffness", M=[[0.9, 0.3], [0.3, 0.5]], C=[[0.6, -0.1], [-0.1, 0.4]],
                          G=[[1.1, 0.2], [0.2, 0.7]], U=[[-0.81, 0.0], [0.0, -0.9]], V=np.eye(2), z0=[0.15, -0.2],
                          Q1=0.5 * np.eye(2), Q2=np.eye(2), R=np.eye(2)),
    "ds-n2": dict(kind="damping-stiffness", C=[[1.0, 0.3], [0.3, 0.7]], G=[[0.5, 0.0], [0.0, 1.2]],
                  U=[[-0.3, 0.0], [0.0, -0.9]], V=np.eye(2), z0=[0.2, -0.1], Q2=np.eye(2), R=2 * np.eye(2)),
}


def median_error(pr, seeds=range(7), **kw) -> float:
    """Median of ||K - K*|| / ||K*|| over noisy records (noise 1e-3, 10 s in 0.5 s intervals) with settings ``kw``."""
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    return float(np.median([np.linalg.norm(run(pr, noise_std=1e-3, explore_time=10.0, interval=0.5, seed=seed,
                                               **kw)[1].K - K_star) / np.linalg.norm(K_star) for seed in seeds]))


def run(pr, **kw):
    st = adp.AdpSettings(**kw)
    data = adp_world.collect(pr, st)
    K0 = adp_world.initial_gain(pr, st)
    return data, adp.learn(data, pr.Q, pr.R, K0, st), K0


@pytest.mark.parametrize("name", list(CASES))
def test_noise_free_matches_care(problem_factory, name):
    pr = problem_factory(**CASES[name])
    data, res, K0 = run(pr)  # default exploration: 2 s for n = 1, 6.6 s for n = 2
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    assert np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star) <= 1e-6
    assert res.converged and len(res.iterations) <= 10
    if name == "mds-n2-real-U":  # z monomials e^{-1.62t}, e^{-1.71t}, e^{-1.8t}: nearly collinear
        assert len(res.warnings) == 1 and "ill-conditioned" in res.warnings[0]
    else:
        assert res.warnings == []
    # every iterate equals model-based Kleinman from the same K0 (independent implementation)
    _, Ks = kleinman(pr.A, pr.B, pr.Q, pr.R, K0, tol=0.0, max_iter=len(res.iterations))
    for it, Kk in zip(res.iterations, Ks[:-1], strict=True):
        assert np.linalg.norm(it.K - Kk) / np.linalg.norm(K_star) <= 1e-6


def test_one_policy_iteration_step_matches_lyapunov(problem_factory):
    pr = problem_factory(**CASES["mds-n1"])
    data, res, K0 = run(pr)
    Ps, Ks = kleinman(pr.A, pr.B, pr.Q, pr.R, K0, tol=0.0, max_iter=1)
    # data-based P_0 vs the Lyapunov solution: RK4 integrals at 1 ms are exact to ~1e-10 relative
    # and cond(Theta) ~ 1e3 here, so 1e-7 leaves two orders of margin
    np.testing.assert_allclose(res.iterations[0].P, Ps[0], rtol=1e-7, atol=1e-9)


def test_non_stabilising_K0_refused_before_collection(problem_factory):
    pr = problem_factory(M=1.0, C=0.5, G=0.5)
    with pytest.raises(InputError, match="does not stabilise") as exc:
        run(pr, K0=[[1.0, 1.0, -1.0]])  # the thesis's f0 read literally: removes damping/stiffness
    assert exc.value.field == "adp.K0"


def test_learner_refuses_non_stabilising_policy(problem_factory):
    # Off-policy data from a stabilising loop, policy evaluation of a destabilising gain: the
    # iteration would converge to a wrong Riccati solution; P_k > 0 is checked at every step.
    pr = problem_factory(M=1.0, C=0.5, G=0.5)
    data, _, _ = run(pr)
    bad = np.array([[1.0, 1.0, -1.0]])
    with pytest.raises(InputError, match="not stabilise"):
        adp.learn(data, pr.Q, pr.R, bad, adp.AdpSettings())


def test_rank_test_is_noise_aware(problem_factory):
    # with noise and no exploration numpy's rank test passes; the noise floor must not
    pr = problem_factory()
    st = adp.AdpSettings(noise_std=1e-3, exploration_scale=0.0, explore_time=10.0, interval=0.5)
    data = adp_world.collect(pr, st)
    iu = np.triu_indices(pr.p)
    D = np.hstack([data.Ixx[:, iu[0] * pr.p + iu[1]], data.Ixu])
    assert np.linalg.matrix_rank(D) == adp.unknowns(pr.p, pr.q)
    with pytest.raises(InputError, match="rank condition"):
        adp.learn(data, pr.Q, pr.R, pr.default_K0(), st)


def test_too_few_intervals_says_how_many(problem_factory):
    pr = problem_factory(**CASES["mds-n2"])
    with pytest.raises(InputError, match=r"need at least 33 intervals, have 20"):
        run(pr, explore_time=2.0)


def test_repeated_reference_eigenvalues_refused(problem_factory):
    pr = problem_factory(**{**CASES["mds-n2"], "U": -0.5 * np.eye(2)})
    with pytest.raises(InputError, match="repeated"):
        run(pr, explore_time=8.0)


def test_default_exploration_time_grows_with_unknowns(problem_factory):
    assert adp_world.explore_time(problem_factory(), adp.AdpSettings()) == 2.0
    assert adp_world.explore_time(problem_factory(**CASES["mds-n2"]), adp.AdpSettings()) == pytest.approx(6.6)


@pytest.mark.parametrize("kind", ["mass-damping-stiffness", "damping-stiffness"])
def test_noise_median_error_and_warnings(problem_factory, kind):
    # 1e-3 noise on x, x', f with 10 s / 0.5 s: median relative error <= 0.1 over seeds,
    # and every result off by more than 0.1 % carries a warning
    pr = problem_factory(kind=kind)
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    errs = []
    for seed in range(7):
        _, res, _ = run(pr, noise_std=1e-3, explore_time=10.0, interval=0.5, seed=seed)
        err = np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star)
        errs.append(err)
        if err > 1e-3:
            assert res.warnings
    assert np.median(errs) <= 0.1


def test_noisy_data_are_flagged_with_numbers(problem_factory):
    pr = problem_factory()
    _, res, _ = run(pr, noise_std=1e-3, explore_time=10.0, interval=0.5)
    assert res.diagnostics["residual"] > 1e-6
    assert any("%" in w or "residual" in w for w in res.warnings)


@pytest.mark.parametrize("field,kw", [
    ("adp.interval", {"interval": 0.0}),
    ("adp.noise_std", {"noise_std": -1.0}),
    ("adp.max_iter", {"max_iter": 0}),
    ("adp.estimator", {"estimator": "magic"}),
])
def test_settings_refuse_bad_values(field, kw):
    with pytest.raises(InputError) as exc:
        adp.AdpSettings(**kw)
    assert exc.value.field == field


def test_slow_reference_conditioning_is_reported(problem_factory):
    # trap 4a: a slow U makes Theta ill-conditioned (P_zz ~ 1/|U|); the number is reported
    _, slow, _ = run(problem_factory(U=-1e-3))
    _, normal, _ = run(problem_factory(U=-0.5))
    assert slow.diagnostics["cond"] > 50 * normal.diagnostics["cond"]


def test_fast_reference_feedforward_flagged(problem_factory):
    # trap 4b: a fast U leaves the feed-forward gain poorly excited; the result carries warnings
    pr = problem_factory(U=-50.0)
    _, res, _ = run(pr)
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    assert np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star) > 1e-6
    assert res.warnings


@pytest.mark.parametrize("kind", ["mass-damping-stiffness", "damping-stiffness"])
def test_window_estimator_beats_plain_least_squares(problem_factory, kind):
    # endpoint noise in delta_xi dominates (2.12) under noise; window-averaged ends keep the
    # identity exact and average it out: measured ~10x lower median error over 20 seeds
    pr = problem_factory(kind=kind)
    assert median_error(pr, estimator="window") < median_error(pr, estimator="lstsq") / 3


def test_overlapping_rows_beat_the_window_estimator(problem_factory):
    """Rows over two intervals every half interval (averaged ends): lower median error than "window" on the same
    noisy records (7 seeds; 20 seeds in benchmarks/bench_adp_noise.py), exact without noise."""
    pr = problem_factory(kind="mass-damping-stiffness")
    assert median_error(pr, estimator="overlap") < median_error(pr, estimator="window") / 2
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    _, res, _ = run(pr, estimator="overlap")
    assert np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star) <= 1e-6 and res.warnings == []


def test_window_estimator_exact_without_noise(problem_factory):
    pr = problem_factory()
    _, res, _ = run(pr, estimator="window")
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    assert np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star) <= 1e-6


def test_ill_conditioned_data_are_recorded_again_at_a_finer_step(problem_factory):
    # cond(Theta) ~ 1e8 amplifies the RK4 error of the integrals: at the automatic dt the gain is
    # off by 4.5e-6; adapt() re-records at dt/4 (RK4 error / 256) and reaches ~1e-8
    pr = problem_factory(M=0.0126, C=0.0787, G=43.44, U=-0.2689, Q1=0.1212, Q2=5.2125, R=34.01)
    data, res, loop = adp_world.adapt(pr, adp.AdpSettings())
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    assert res.diagnostics.get("dt_refined") is True
    assert np.linalg.norm(res.K - K_star) / np.linalg.norm(K_star) <= 1e-6


@pytest.mark.parametrize("kind", ["mass-damping-stiffness", "damping-stiffness"])
def test_closed_form_jackknife_matches_the_re_fits(problem_factory, kind):
    """The one-step leave-one-interval-out gains against full policy iterations on each reduced data set
    (the brute-force jackknife): the reported spread agrees to 1 %, each gain to 2 % of the largest
    deviation (the one step misses the re-fit's second-order term, largest for the high-leverage
    intervals of the mass-damping-stiffness loop: 1.2 % at seed 3)."""
    pr = problem_factory(kind=kind)
    data, res, K0 = run(pr, noise_std=1e-3, explore_time=10.0, interval=0.5, seed=3)
    st = adp.AdpSettings()
    Ks, failed, skipped = adp.jackknife(data, pr.Q, pr.R, res.iterations[-1].K)
    brute = []
    for i in range(data.l):
        ev = adp._Evaluator(data, pr.Q, pr.R, np.delete(np.arange(data.l), i))
        its, _ = adp._iterate(ev, K0, st.tol, st.max_iter, st.P0_scale * np.eye(pr.Q.shape[0]))
        brute.append(its[-1].K_next.ravel(order="F"))
    brute = np.array(brute)
    assert failed == skipped == 0 and Ks.shape == brute.shape
    largest = np.linalg.norm(brute - brute.mean(0), axis=1).max()
    assert largest > 0 and np.abs(Ks - brute).max() <= 0.02 * largest
    assert res.diagnostics["jackknife"] == pytest.approx(
        np.linalg.norm(np.sqrt((data.l - 1) / data.l * np.sum((brute - brute.mean(0)) ** 2, axis=0)))
        / np.linalg.norm(res.K), rel=0.01)


def test_adapt_refuses_what_is_not_a_problem_or_settings_by_name():
    """ricl.adapt(None, ...) raised an AttributeError ('NoneType' object has no attribute 'default_K0')."""
    import ricl
    from ricl.controllers.adp import AdpSettings
    from ricl.ocp.errors import InputError

    with pytest.raises(InputError) as e:
        ricl.adapt(None, AdpSettings())
    assert e.value.field == "problem"
