"""Kriging model and expected improvement of the Bayesian reference-adaptation learner."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import norm

from ricl.controllers.reference_adaptation import kriging


@pytest.fixture
def model():
    rng = np.random.default_rng(1)
    U = rng.uniform(-1, 1, (12, 2))
    y = np.sin(3 * U[:, 0]) + U[:, 1] ** 2
    return kriging.Kriging(U, y, mean=y.max()), U, y


def test_interpolates_its_data(model):
    gp, U, y = model
    mu, sd = gp.predict(U)
    # nugget 1e-8 of the unit kernel: the posterior passes through the data to ~1e-6
    assert np.max(np.abs(mu - y)) < 1e-5 and np.max(sd) < 1e-3 * np.sqrt(gp.s2)


def test_reverts_to_the_prior_far_from_data(model):
    gp, U, y = model
    mu, sd = gp.predict(np.array([[50.0, 50.0]]))
    assert mu[0] == pytest.approx(y.max(), abs=1e-9) and sd[0] == pytest.approx(np.sqrt(gp.s2), rel=1e-9)


@pytest.mark.parametrize("mu,sd,best", [(0.0, 1.0, 0.0), (1.0, 0.3, 0.5), (-2.0, 0.5, 0.0)])
def test_expected_improvement_against_quadrature(mu, sd, best):
    ref, _ = quad(lambda y: (best - y) * norm.pdf(y, mu, sd), -np.inf, best)
    ei = kriging.expected_improvement(np.array([mu]), np.array([sd]), best)[0]
    assert ei == pytest.approx(ref, rel=1e-8, abs=1e-14)
