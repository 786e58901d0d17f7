"""Augmented problems (2.16)-(2.19), (2.25)-(2.27) and the impedance model (2.24)/(2.32)."""

import numpy as np
import pytest

from ricl.ocp.errors import InputError
from ricl.ocp.riccati import solve_care


def test_mds_matrices_match_2_19_and_2_18(problem_factory):
    M, C, G, U, V = 2.0, 0.5, 3.0, -0.7, 1.5
    pr = problem_factory(M=M, C=C, G=G, U=U, V=V, Q1=2.0, Q2=5.0, R=0.3)
    A = np.array([[-C / M, -G / M, 0], [1, 0, 0], [0, 0, U]])
    B = np.array([[-1 / M], [0], [0]])
    Q = np.array([[2.0, 0, 0], [0, 5.0, -5.0 * V], [0, -5.0 * V, 5.0 * V * V]])
    np.testing.assert_allclose(pr.A, A, rtol=1e-14)
    np.testing.assert_allclose(pr.B, B, rtol=1e-14)
    np.testing.assert_allclose(pr.Q, Q, rtol=1e-14)
    np.testing.assert_allclose(pr.R, [[0.3]], rtol=1e-14)


def test_ds_matrices_match_2_27(problem_factory):
    pr = problem_factory(kind="damping-stiffness", C=0.4, G=2.0, U=-1.0)
    np.testing.assert_allclose(pr.A, [[-5.0, 0], [0, -1.0]], rtol=1e-14)
    np.testing.assert_allclose(pr.B, [[-2.5], [0]], rtol=1e-14)


@pytest.mark.parametrize("kind,M,C,G,Q1,Q2,R,U,V", [
    ("mass-damping-stiffness", 0.01, 0.01, 1.0, 1.0, 1.0, 1.0, -18.0, 1.0),
    ("mass-damping-stiffness", 1.0, 1.0, 1.0, 10.0, 1.0, 1.0, -0.5, 1.0),
    ("mass-damping-stiffness", 3.0, 0.2, 5.0, 0.0, 2.0, 0.5, -2.0, 0.7),
    ("damping-stiffness", None, 0.001, 1.0, None, 1.0, 1.0, -18.0, 1.0),
    ("damping-stiffness", None, 2.0, 0.3, None, 4.0, 0.1, -0.2, 2.0),
])
def test_stiffness_closed_form(problem_factory, kind, M, C, G, Q1, Q2, R, U, V):
    # k_x = sqrt(G^2 + Q2/R) - G, independent of M, C, Q1, U, V (scalar case)
    pr = problem_factory(kind=kind, M=M, C=C, G=G, Q1=Q1, Q2=Q2, R=R, U=U, V=V)
    K = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    assert pr.impedance(K).stiffness[0, 0] == pytest.approx(np.sqrt(G**2 + Q2 / R) - G, rel=1e-9)


@pytest.mark.parametrize("kind,M,C,Q1,printed", [
    ("mass-damping-stiffness", 0.01, 0.01, 1.0, (0.99, 0.41, 0.04)),
    ("mass-damping-stiffness", 0.01, 0.01, 10.0, (3.15, 0.41, 0.02)),
    ("damping-stiffness", None, 0.001, None, (None, 0.41, 0.70)),
])
def test_fitted_environment_reproduces_printed_models(problem_factory, kind, M, C, Q1, printed):
    # comparison with the thesis's printed coefficients (2.3.2, 2.3.3), rounded as printed
    pr = problem_factory(kind=kind, M=M, C=C, G=1.0, U=-18.0, Q1=Q1)
    imp = pr.impedance(solve_care(pr.A, pr.B, pr.Q, pr.R).K)
    d, k, ff = printed
    if d is not None:
        assert round(imp.damping[0, 0], 2) == d
    assert round(imp.stiffness[0, 0], 2) == k
    assert round(imp.feedforward[0, 0], 2) == ff


def test_impedance_keeps_B_factor(problem_factory):
    # K = R^-1 B^T P with B = [-1/M; 0; 0]: the physical damping is -K_v = P11 / (M R), not P11 / R
    M, R = 2.0, 0.5
    pr = problem_factory(M=M, R=R)
    sol = solve_care(pr.A, pr.B, pr.Q, pr.R)
    assert pr.impedance(sol.K).damping[0, 0] == pytest.approx(sol.P[0, 0] / (M * R), rel=1e-12)


def test_default_K0_adds_unit_damping_and_stiffness(problem_factory):
    pr = problem_factory(M=1.0, C=0.5, G=0.5)
    imp = pr.impedance(pr.default_K0())
    assert imp.damping[0, 0] == 1.0 and imp.stiffness[0, 0] == 1.0 and imp.feedforward[0, 0] == 1.0
    # the thesis's f0 = -x' - x + x_d, read literally with (2.4) as printed, is unstable here
    K_literal = np.array([[1.0, 1.0, -1.0]])
    assert pr.closed_loop_env_eigenvalues(K_literal).real.max() > 0
    assert pr.closed_loop_env_eigenvalues(pr.default_K0()).real.max() < 0


@pytest.mark.parametrize("kwargs,field", [
    ({"U": 0.0}, "reference.U"),
    ({"U": [[0.0, 1.0], [-1.0, 0.0]], "V": [[1.0, 0.0]], "z0": [0.2, 0.0]}, "reference.U"),
    ({"M": -1.0}, "environment.M"),
    ({"R": 0.0}, "weights.R"),
    ({"Q2": -1.0}, "weights.Q2"),
    ({"kind": "spring"}, "environment.kind"),
    ({"C": [[1.0, 0.0]]}, "environment.C"),
    ({"G": [[1.0, 0.0], [0.0, 1.0]]}, "environment.G"),
    ({"kind": "damping-stiffness", "C": 0.0}, "environment.C"),
])
def test_problem_refuses_bad_input(problem_factory, kwargs, field):
    with pytest.raises(InputError) as exc:
        problem_factory(**kwargs)
    assert exc.value.field == field
