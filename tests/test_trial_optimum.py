"""The ground-truth minimiser on closed forms: BFGS (2-D) and Brent (scalar theta)."""

import numpy as np
import pytest

from ricl.ocp.errors import NumericalError
from ricl.ocp.trial_optimum import minimise, spread, stencil


def with_gradient(f, h=1e-6):
    def vg(th):
        th = np.atleast_1d(np.asarray(th, float))
        g = np.array([(f(th + e) - f(th - e)) / (2 * h) for e in np.eye(th.size) * h])
        return f(th), g
    return vg


def test_scalar_theta_two_basins_finds_the_deeper_one():
    # V = (t^2 - 1)^2 + 0.3 t: minima near t = -1.04 (deeper) and t = 0.96; stationary points solve
    # 4 t^3 - 4 t + 0.3 = 0, whose smallest root is the global minimum
    def V(th):
        t = float(np.atleast_1d(th)[0])
        return (t * t - 1) ** 2 + 0.3 * t
    t_star = min(np.roots([4.0, 0.0, -4.0, 0.3]).real)
    opt = minimise(V, with_gradient(V), [-2.0], [2.0], grid=7, extra_starts=[[0.9]])
    assert abs(opt.theta[0] - t_star) < 1e-7            # Brent's xtol 1e-10 relative; FD gradient unused
    assert abs(opt.V - V([t_star])) < 1e-12 and opt.gradient_norm < 1e-5


def test_two_dimensional_theta_by_bfgs():
    A = np.array([[3.0, 1.0], [1.0, 2.0]])
    c = np.array([0.3, -0.2])

    def V(th):
        d = np.asarray(th, float) - c
        return float(d @ A @ d) + 0.5
    opt = minimise(V, lambda th: (V(th), 2 * A @ (np.asarray(th, float) - c)), [-1.0, -1.0], [1.0, 1.0])
    np.testing.assert_allclose(opt.theta, c, atol=1e-8)   # BFGS stops at |grad| <= 1e-8; lambda_min(2A) = 2.76
    assert abs(opt.V - 0.5) < 1e-14
    # smooth minimum: spread = h^2 max_d d'Ad / V*, max over the 8 directions at (1, 1)/sqrt 2: 3.5
    h = 1e-5 * np.sqrt(8.0)
    assert opt.spread_step == pytest.approx(h)
    # |theta - c| <= 1e-8 / 2.76 (BFGS's gtol) adds at most 2 |theta - c| |A| h, ~3e-4 of it
    assert opt.spread == pytest.approx(3.5 * h**2 / 0.5, rel=1e-3)


def test_spread_is_linear_at_a_kink_and_infinite_where_a_run_fails():
    def V(th):
        return 1.0 + 2.0 * abs(th[0]) + th[1] ** 2
    assert len(stencil(2)) == 8 and len(stencil(1)) == 2 and len(stencil(3)) == 18
    assert spread(V, np.zeros(2), 1.0, 1e-4) == pytest.approx(2e-4, rel=1e-9)   # d = e_1: 2 h
    assert spread(lambda th: np.nan if th[1] > 0 else V(th), np.zeros(2), 1.0, 1e-4) == np.inf
    assert spread(lambda th: abs(th[0]), np.zeros(1), 0.0, 1e-4) == pytest.approx(1e-4)   # V* = 0: absolute


def test_nowhere_finite_is_refused():
    with pytest.raises(NumericalError):
        minimise(lambda th: np.nan, lambda th: (np.nan, np.zeros(1)), [0.0], [1.0])


def test_an_extra_start_below_the_best_is_kept_however_close():
    """A narrow dip 0.5 mm from the grid point at 0: BFGS from 0 never sees it, and the extra start
    (a learner's result) lies within the 1e-3 box diagonals that mark a start as explored already.
    It is still taken, being below every minimum found: V* is never above a point that was run."""
    dip = np.array([5e-4, 0.0])

    def V(th):
        th = np.asarray(th, float)
        return 1.0 + float(th @ th) - 0.1 * float(np.exp(-np.sum((th - dip) ** 2) / 1e-8))
    opt = minimise(V, with_gradient(V, 1e-7), [-1.0, -1.0], [1.0, 1.0], extra_starts=[dip])
    assert opt.V <= V(dip) and opt.V < 0.91
    np.testing.assert_allclose(opt.theta, dip, atol=1e-5)
