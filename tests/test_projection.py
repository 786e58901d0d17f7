"""Parameter projection (ricl.controllers.projection): inside the box the law is the thesis's, bit for bit; at the
box the estimate stays in it whatever the gain; the projected rate never raises the Lyapunov function's estimate
term when the true parameters lie in the box; bad boxes are refused by name."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import ricl
from ricl.controllers import projection
from ricl.ocp.errors import InputError

#: (controller, make's keywords, step's inputs at sample k, the estimate's slice of the state)
ADAPTIVE = {
    "adaptive-impedance": ({}, lambda k: ([0.3 + 1e-3 * k, 1.2], [0.5, -0.3], [0.0, 0.0], [0.05, 0.02])),
    "slotine-li": ({}, lambda k: ([0.1, 0.2], [0.2, -0.1], [0.3, 0.1], [0.0, 0.0], [0.0, 0.0])),
    "redundant-impedance": ({}, lambda k: (np.full(7, 0.1 + 1e-4 * k), np.full(7, 0.05), [0.0, 0.0, 0.0],
                                           [0.02, 0.0, 0.01])),
    "robust-dynamic": ({}, lambda k: ([0.1, -0.2, 0.3], [0.12, 0.01], [0.2, 0.05], [0.0, 0.0])),
}


def _run(c, inputs, n=300):
    out = [c.step(k * 1e-3, *inputs(k), 1e-3) for k in range(n)]
    return np.array(out), c.psi_hat.copy()


@pytest.mark.parametrize("name", sorted(ADAPTIVE))
def test_a_box_the_estimate_never_reaches_leaves_the_law_bit_for_bit(name):
    kw, inputs = ADAPTIVE[name]
    free = ricl.make(name, **kw)
    u, psi = _run(free, inputs)
    wide = ricl.make(name, **kw, psi_bounds=[psi.min() - 1e3 - np.abs(psi).max(), psi.max() + 1e3 + np.abs(psi).max()])
    u2, psi2 = _run(wide, inputs)
    assert np.array_equal(u, u2) and np.array_equal(psi, psi2)


@pytest.mark.parametrize("name", sorted(ADAPTIVE))
def test_the_estimate_stays_in_its_box_and_moves_inside_it(name):
    kw, inputs = ADAPTIVE[name]
    free = ricl.make(name, **kw)
    start = free.psi_hat.copy()
    _, psi = _run(free, inputs)
    moved = np.abs(psi - start) > 0
    assert moved.any()
    width = 0.1 * np.abs(psi - start).max()
    lo, hi = start - width, start + width
    boxed = ricl.make(name, **kw, psi_bounds=[lo, hi])
    for k in range(300):
        boxed.step(k * 1e-3, *inputs(k), 1e-3)
        assert np.all(boxed.psi_hat >= lo) and np.all(boxed.psi_hat <= hi), k
    at = np.isclose(boxed.psi_hat, lo) | np.isclose(boxed.psi_hat, hi)
    assert at[moved & (np.abs(psi - start) > width)].all()   # held at the face it was pushed through
    boxed.reset()
    assert np.array_equal(boxed.psi_hat, start)


def test_the_projected_rate_never_raises_the_estimate_term_when_the_truth_is_inside():
    """psi~' Gamma Proj(tau) <= psi~' Gamma tau for diagonal Gamma, the estimate on or inside the box and the true
    psi inside: 2000 random draws with estimates pushed onto the faces."""
    rng = np.random.default_rng(1)
    n = 4
    w, tau = ca.SX.sym("w", n), ca.SX.sym("tau", n)
    lo, hi = -np.ones(n), np.array([1.0, 2.0, np.inf, 0.5])
    proj = ca.Function("p", [w, tau], [projection.rate(w, tau, lo, hi)])
    for _ in range(2000):
        gamma = np.diag(rng.uniform(0.1, 10, n))
        truth = rng.uniform(lo, np.minimum(hi, 3.0))
        est = rng.uniform(lo, np.minimum(hi, 3.0))
        face = rng.integers(0, 3, n)                      # 0 inside, 1 at lower, 2 at upper (where finite)
        est = np.where(face == 1, lo, np.where((face == 2) & np.isfinite(hi), hi, est))
        t = rng.standard_normal(n)
        p = np.asarray(proj(est, t)).ravel()
        err = est - truth
        assert err @ gamma @ p <= err @ gamma @ t + 1e-12


@pytest.mark.parametrize("bounds, field, says", [
    ([1.0, 0.0], "psi_bounds", "lower < upper"),
    ([0.0, [1.0, 2.0]], "psi_bounds.upper", "a number or 5 numbers"),
    ("wide", "psi_bounds", "a pair [lower, upper]"),
    ([np.nan, 1.0], "psi_bounds.lower", "not NaN"),
    ([1.0, 2.0], "psi_bounds", "starts outside the box"),
    ([True, 2.0], "psi_bounds.lower", ""),
])
def test_a_bad_box_is_refused_by_name(bounds, field, says):
    with pytest.raises(InputError) as e:
        ricl.make("adaptive-impedance", psi_bounds=bounds)
    assert e.value.field == field and says in e.value.message


def test_a_box_needs_a_diagonal_adaptation_gain():
    G = np.eye(5) + 0.1 * (np.eye(5, k=1) + np.eye(5, k=-1))
    with pytest.raises(InputError) as e:
        ricl.make("adaptive-impedance", Gamma_psi=G, psi_bounds=[-10.0, 10.0])
    assert e.value.field == "psi_bounds" and "diagonal Gamma_psi" in e.value.message
    ricl.make("adaptive-impedance", Gamma_psi=G)   # no box: the thesis's law with any SPD gain
