"""CARE front against closed forms and independent solvers; refusal of ill-posed problems."""

import numpy as np
import pytest

from ricl.ocp.errors import InputError, NumericalError
from ricl.ocp.riccati import kleinman, solve_care


@pytest.mark.parametrize("Q,R", [(1.0, 1.0), (4.0, 0.25), (10.0, 3.0)])
def test_scalar_integrator_closed_form(Q, R):
    # x' = u, cost int Q x^2 + R u^2: P = sqrt(QR), K = sqrt(Q/R) (python-control's reference case)
    sol = solve_care([[0.0]], [[1.0]], [[Q]], [[R]])
    assert sol.P[0, 0] == pytest.approx(np.sqrt(Q * R), rel=1e-12)
    assert sol.K[0, 0] == pytest.approx(np.sqrt(Q / R), rel=1e-12)
    assert sol.residual < 1e-12


def test_double_integrator_closed_form():
    # x'' = u, Q = I, R = 1: P = [[sqrt3, 1], [1, sqrt3]] (textbook closed form)
    sol = solve_care([[0, 1], [0, 0]], [[0], [1]], np.eye(2), [[1]])
    s3 = np.sqrt(3.0)
    np.testing.assert_allclose(sol.P, [[s3, 1], [1, s3]], rtol=1e-12)


def test_control_crosscheck(problem_factory):
    pr = problem_factory()
    sol = solve_care(pr.A, pr.B, pr.Q, pr.R, crosscheck=("kleinman", "control"))
    assert sol.crosscheck["control"] < 1e-10
    assert sol.crosscheck["kleinman"] < 1e-10


def test_kleinman_converges_quadratically(problem_factory):
    pr = problem_factory()
    sol = solve_care(pr.A, pr.B, pr.Q, pr.R)
    Ps, _ = kleinman(pr.A, pr.B, pr.Q, pr.R, pr.default_K0(), tol=0.0, max_iter=8)
    errs = [np.linalg.norm(P - sol.P) / np.linalg.norm(sol.P) for P in Ps]
    assert errs[-1] < 1e-12
    # monotone non-increasing P_k (Kleinman 1968)
    for a, b in zip(Ps[:-1], Ps[1:], strict=True):
        assert np.linalg.eigvalsh(a - b).min() > -1e-12


@pytest.mark.parametrize("A,B,Q,R,field", [
    ([[0.0, 0.0], [0.0, 0.0]], [[1.0], [0.0]], np.eye(2), [[1.0]], "A, B"),   # mode 0 uncontrollable
    ([[1.0]], [[1.0]], [[0.0]], [[1.0]], "Q"),                                 # unstable, no cost
    ([[0.0]], [[1.0]], [[1.0]], [[0.0]], "R"),
    ([[0.0]], [[1.0]], [[-1.0]], [[1.0]], "Q"),
    ([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.5], [0.0, 1.0]], [[1.0]], "Q"),  # not symmetric
    ([[0.0, 1.0]], [[1.0]], [[1.0]], [[1.0]], "A"),
    ([[0.0]], [[1.0], [1.0]], [[1.0]], [[1.0]], "B"),
    ([[np.nan]], [[1.0]], [[1.0]], [[1.0]], "A"),
])
def test_refuses_ill_posed(A, B, Q, R, field):
    with pytest.raises(InputError) as exc:
        solve_care(A, B, Q, R)
    assert exc.value.field == field


def test_stiff_lightly_damped_environment_is_cross_checked():
    """M = 0.01, C = 0.01, G = 1e6 (modes at -0.5 +- 1e4 j): Kleinman from K0 = 0 lost stability at
    K_1 through the ill-conditioned Lyapunov solves; from the damping start it agrees with the CARE."""
    M, C, G = 0.01, 0.01, 1e6
    A = np.array([[-C / M, -G / M, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -18.0]])
    B = np.array([[1.0 / M], [0.0], [0.0]])
    Q = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -1.0], [0.0, -1.0, 1.0]])
    sol = solve_care(A, B, Q, np.eye(1))
    assert sol.residual < 1e-9 and sol.crosscheck["kleinman"] < 1e-10


def test_a_kleinman_iterate_that_loses_stability_is_a_numerical_failure(monkeypatch):
    """Only K0 is the caller's input; a later iterate that does not stabilise is the arithmetic's fault."""
    import scipy.linalg

    from ricl.ocp.errors import NumericalError

    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    monkeypatch.setattr(scipy.linalg, "solve_continuous_lyapunov", lambda a, q: -1e3 * np.eye(2))
    with pytest.raises(NumericalError, match="K_1"):
        kleinman(A, B, np.eye(2), np.eye(1), [[1.0, 1.0]], max_iter=3)


@pytest.mark.parametrize("solver", ["slycot", "scipy"])
def test_each_solver_gives_the_certified_solution(monkeypatch, solver):
    """Without slycot the scipy path alone runs; with it, SB02MD does; both agree with the closed form."""
    from ricl.ocp import riccati

    if solver == "slycot":
        pytest.importorskip("slycot")
    else:
        monkeypatch.setattr(riccati, "_slycot", lambda: None)
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    sol = solve_care(A, B, np.eye(2), np.eye(1))
    P = np.array([[np.sqrt(3.0), 1.0], [1.0, np.sqrt(3.0)]])       # closed form of the double integrator
    assert sol.solver == solver
    assert np.linalg.norm(sol.P - P) < 1e-12 and sol.crosscheck["kleinman"] < 1e-13


@pytest.mark.parametrize("error", [1e-4, 1e-6, 1e-8])
def test_the_newton_step_measures_the_forward_error(monkeypatch, error):
    """A solver's P off by a relative ``error``: the Kleinman step from its K lands within error^2 of the
    exact P (Newton), so the cross-check reads the error itself; above 1e-8 the solution is refused."""
    from ricl.ocp import riccati

    monkeypatch.setattr(riccati, "_slycot", lambda: None)
    A, B, Q, R = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1)
    P = riccati._care("scipy", A, B, Q, R) * (1 + error)
    sol = riccati._certified(A, B, Q, R, P, "scipy", ("kleinman",))
    assert sol.crosscheck["kleinman"] == pytest.approx(error, rel=0.01)
    monkeypatch.setattr(riccati, "_care", lambda *a: P)
    if error > 1e-8:
        with pytest.raises(NumericalError, match="cross-check"):
            solve_care(A, B, Q, R)


def test_a_non_stabilising_solution_is_refused(monkeypatch):
    """Scalar A = 1, B = Q = R = 1: P = 1 - sqrt(2) solves (2.22) but leaves A - B K = sqrt(2) > 0."""
    from ricl.ocp import riccati

    monkeypatch.setattr(riccati, "_slycot", lambda: None)
    monkeypatch.setattr(riccati, "_care", lambda *a: np.array([[1.0 - np.sqrt(2.0)]]))
    with pytest.raises(NumericalError, match="not Hurwitz"):
        solve_care(np.eye(1), np.eye(1), np.eye(1), np.eye(1))


def test_the_result_indexes_as_control_lqrs_tuple():
    """``ricl.lqr(...)[0]`` is K, as ``control.lqr(...)[0]`` is; [1] S, [2] E, and slices."""
    import ricl

    A, B = np.array([[0.0, 1.0], [-2.0, -0.5]]), np.array([[0.0], [1.0]])
    r = ricl.lqr(A, B, np.eye(2), np.eye(1))
    K, S, E = r
    assert len(r) == 3 and r[0] is K and r[1] is S and r[2] is E and r[-1] is E
    assert all(a is b for a, b in zip(r[:2], (K, S), strict=True))


def test_the_observability_shortcut_never_hides_a_mode_the_pbh_test_finds():
    """``_observable`` skips the PBH SVDs when lambda_min(Q) proves them useless; over random problems (Q definite,
    nearly singular and singular) it never says observable where the full test finds an unobservable mode."""
    from ricl.ocp.riccati import _observable, unobservable_unstable_modes

    rng = np.random.default_rng(7)
    skipped = 0
    for _ in range(400):
        n = int(rng.integers(1, 7))
        A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 3)
        C = rng.standard_normal((int(rng.integers(1, n + 1)), n)) * 10.0 ** rng.uniform(-6, 1)
        Q = C.T @ C + np.eye(n) * rng.choice([0.0, 1e-12, 1e-9, 1e-6, 1.0])
        if _observable(A, Q):
            skipped += 1
            assert unobservable_unstable_modes(A, Q) == [], (A, Q)
    assert 50 < skipped < 400   # both branches were taken


def test_the_lapack_helpers_agree_with_numpy():
    from ricl.ocp import dense

    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 12):
        a = rng.standard_normal((n, n))
        s = a @ a.T + np.eye(n)
        m = rng.standard_normal((n, n + 2)) + 1j * rng.standard_normal((n, n + 2))
        assert np.allclose(np.sort_complex(dense.eigenvalues(a)), np.sort_complex(np.linalg.eigvals(a)))
        assert np.allclose(dense.symmetric_eigenvalues(s), np.linalg.eigvalsh(s))
        assert np.allclose(dense.singular_values(m), np.linalg.svd(m, compute_uv=False))
        assert np.allclose(dense.singular_values(m.real), np.linalg.svd(m.real, compute_uv=False))
        assert np.allclose(dense.solve_positive_definite(s, a), np.linalg.solve(s, a))
        assert dense.positive_definite(s) and not dense.positive_definite(-s)
        assert np.isclose(dense.frobenius(a), np.linalg.norm(a))


def test_the_one_pass_input_check_decides_as_the_checks_one_by_one(monkeypatch):
    """Weights at the edges of the semidefinite and definite tests (least eigenvalue -1e-10 ... 1 times the scale,
    scales 1e-6 ... 1e6), symmetric and 1e-14 off, NaN and 1e101 entries: check_problem's one-pass test accepts
    only what the tests one by one accept, and returns the same arrays (a planted fast path that skips R's shift,
    or the symmetry test, fails it)."""
    from ricl.ocp import riccati

    rng = np.random.default_rng(3)

    def decide(fast, *args):
        if not fast:
            monkeypatch.setattr(riccati, "_checked_at_once", lambda *a: None)
        try:
            return riccati.check_problem(*args)
        except InputError as exc:
            return exc.field
        finally:
            monkeypatch.undo()

    seen = set()
    for _ in range(400):
        n, m = int(rng.integers(1, 5)), int(rng.integers(1, 3))
        A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))

        def weight(k):
            U = np.linalg.qr(rng.standard_normal((k, k)))[0]
            lam = rng.uniform(0.5, 2.0, k) * 10.0 ** rng.uniform(-6, 6)
            lam[0] = lam.max() * rng.choice([-1e-10, -1e-13, 0.0, 1e-13, 5e-13, 1.5e-12, 3e-12, 1e-10, 1.0])
            W = U @ np.diag(lam) @ U.T
            W = 0.5 * (W + W.T)
            kind = rng.integers(6)
            if kind == 1 and k > 1:
                W[0, -1] += 1e-14 * abs(W).max()
            elif kind == 2:
                W[0, 0] = np.nan
            elif kind == 3:
                W[-1, -1] = 1e101
            return W

        Q, R = weight(n), weight(m)
        fast, slow = decide(True, A, B, Q, R), decide(False, A, B, Q, R)
        seen.add(isinstance(slow, str))
        if isinstance(slow, str):
            assert fast == slow
        else:
            assert all(np.array_equal(x, y) for x, y in zip(fast, slow, strict=True))
    assert seen == {True, False}
