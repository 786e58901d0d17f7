"""(5.29)-(5.35): V2' = B_1 e_z' + B_2, checked by differentiation on random states."""

import casadi as ca
import numpy as np
import pytest

from ricl.controllers import asymmetric_blf as ab


def test_derivative_identity(rng):
    t = ca.SX.sym("t")
    k_a = np.array([0.15, 0.25])
    z_c = ca.vertcat(0.05 * ca.sin(t), 0.1 * ca.cos(2 * t))      # a command inside the limits
    e_z = ca.vertcat(0.08 * ca.sin(3 * t + 0.4), -0.1 * ca.cos(t))
    k1, k2 = ab.bounds(k_a, z_c)
    V2 = ab.value(e_z, k1, k2)
    B1, B2 = ab.derivative_terms(e_z, k1, k2, ca.jacobian(k1, t), ca.jacobian(k2, t))
    f = ca.Function("f", [t], [ca.jacobian(V2, t), ca.mtimes(B1, ca.jacobian(e_z, t)) + B2])
    for tt in rng.uniform(0, 10, 50):
        a, b = (float(v) for v in f(tt))
        assert a == pytest.approx(b, rel=1e-10, abs=1e-13)


def test_barrier_grows_without_bound_at_the_limit():
    e = ca.SX.sym("e")
    k1, k2 = ab.bounds([0.2], ca.DM([0.05]))   # e_z may range over (-0.25, 0.15)
    f = ca.Function("V", [e], [ab.value(e, k1, k2)])
    assert float(f(0.15 * (1 - 1e-9))) > 9 and float(f(-0.25 * (1 - 1e-9))) > 9 and float(f(0.0)) == 0.0
