"""RBF networks (5.1)-(5.5): approximation, vectorised GL operator, CasADi = numpy."""

import casadi as ca
import numpy as np

from ricl.controllers.rbf import RBFLayer, gl_product


def test_least_squares_weights_approximate_a_smooth_function():
    # (5.1)/(5.3): a smooth function on a compact set is approximated by w' phi; least-squares
    # weights on 400 samples reproduce it on 200 fresh points (measured 3.5e-4; tolerance 1e-3)
    layer = RBFLayer.grid(64, 2, -2.0, 2.0, seed=1)
    f = lambda k: np.sin(k[0]) * np.cos(0.5 * k[1])  # noqa: E731
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.5, 1.5, (400, 2))
    Phi = np.array([layer.phi(x) for x in X])
    w, *_ = np.linalg.lstsq(Phi, np.array([f(x) for x in X]), rcond=None)
    Xt = rng.uniform(-1.5, 1.5, (200, 2))
    err = max(abs(layer.phi(x) @ w - f(x)) for x in Xt)
    assert err < 1e-3


def test_casadi_and_numpy_agree_and_gl_operator():
    layer = RBFLayer.grid(250, 3, seed=2)
    k = ca.SX.sym("k", 3)
    fn = ca.Function("phi", [k], [layer.phi(k)])
    x = np.array([0.3, -1.2, 4.0])
    np.testing.assert_allclose(np.asarray(fn(x)).ravel(), layer.phi(x), rtol=1e-14)
    rng = np.random.default_rng(3)
    W, Phi = rng.normal(size=(4, 250)), rng.normal(size=(4, 250))
    A = gl_product(W, Phi, (2, 2))
    np.testing.assert_allclose([A[0, 1], A[1, 0]], [W[1] @ Phi[1], W[2] @ Phi[2]], rtol=1e-14)
    Ws = ca.SX.sym("W", 4, 250)
    As = ca.Function("A", [Ws], [gl_product(Ws, ca.DM(Phi), (2, 2))])
    np.testing.assert_allclose(np.asarray(As(W)), A, rtol=1e-13)
