"""The online adapter in a user's loop: second-order accurate integrals, learned K vs CARE."""

import numpy as np
import pytest

from ricl import controllers
from ricl.ocp.errors import InputError
from ricl.ocp.riccati import solve_care


def run_loop(problem, dt, duration=3.0):
    adapter = controllers.make("impedance-adaptation", Q=problem.Q, R=problem.R, K0=problem.default_K0())
    xi, f = problem.xi0.copy(), np.zeros(problem.q)
    step = lambda x, u: np.asarray(problem.ode(x, u)).ravel()  # noqa: E731
    for k in range(int(round(duration / dt))):
        f = adapter.step(k * dt, xi, f, dt)
        k1 = step(xi, f)
        k2 = step(xi + dt / 2 * k1, f)
        k3 = step(xi + dt / 2 * k2, f)
        k4 = step(xi + dt * k3, f)
        xi = xi + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return adapter


def test_learned_gain_converges_at_second_order(problem_factory):
    pr = problem_factory(M=0.8, C=0.6, G=1.2)
    K_star = solve_care(pr.A, pr.B, pr.Q, pr.R).K
    errs = []
    for dt in (2e-3, 1e-3):
        a = run_loop(pr, dt)
        assert not a.learning
        errs.append(np.linalg.norm(a.K - K_star) / np.linalg.norm(K_star))
    assert errs[1] < 1e-5          # trapezoidal integrals: O(dt^2) ~ 1e-6 at 1 ms
    assert errs[0] / errs[1] > 3   # halving dt divides the error by ~4


def test_factory_rejects_unknown_parameter(problem_factory):
    pr = problem_factory()
    with pytest.raises(InputError, match="gamma"):
        controllers.make("impedance-adaptation", Q=pr.Q, R=pr.R, K0=pr.default_K0(), gamma=1.0)
    with pytest.raises(InputError, match="available"):
        controllers.make("no-such-controller")
    assert "impedance-adaptation" in controllers.available()
