"""Chapter-3 models: arm against textbook closed forms, Properties 1-3, trajectories, the
impedance factorisation (3.26)."""

import numpy as np
import pytest

from ricl.controllers.impedance import factorise, gains
from ricl.ocp.arm import TABLE_3_1, TABLE_3_2, ArmParameters, TwoLinkArm
from ricl.ocp.errors import InputError
from ricl.ocp.trajectory import bezier, minimum_jerk, quadratic_reference, task_trajectory
from ricl.verify.properties.arm import evaluate

ARMS = {"table-3.1": TABLE_3_1, "table-3.2": TABLE_3_2,
        "gravity": ArmParameters(1.0, 2.0, 0.3, 0.5, 0.01, 0.03, lc1=0.1, lc2=0.2, g=9.81)}


@pytest.mark.parametrize("name", list(ARMS))
def test_joint_model_matches_textbook(name, rng):
    # M = [[a1 + 2 a2 c2, a3 + a2 c2], [a3 + a2 c2, a3]], C Christoffel, G from the potential;
    # both sides are exact formulas, so the tolerances are round-off (entries of order 0.1-10)
    p = ARMS[name]
    arm = TwoLinkArm(p)
    a1 = p.I1 + p.I2 + p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2)
    a2, a3 = p.m2 * p.l1 * p.lc2, p.I2 + p.m2 * p.lc2**2
    for _ in range(20):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        M, C, G = (np.array(v) for v in arm.joint_model(q, qd, arm.psi))
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        np.testing.assert_allclose(M, [[a1 + 2 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]], atol=1e-14)
        h = -a2 * s2
        np.testing.assert_allclose(C, [[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]], atol=1e-13)
        g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * np.cos(q[0]) + p.m2 * p.lc2 * p.g * np.cos(q[0] + q[1])
        np.testing.assert_allclose(np.ravel(G), [g1, p.m2 * p.lc2 * p.g * np.cos(q[0] + q[1])], atol=1e-13)


@pytest.mark.parametrize("name", list(ARMS))
def test_properties_1_to_3(name):
    e = evaluate(TwoLinkArm(ARMS[name]))
    assert e["samples"] >= 1000
    assert e["symmetry"] <= 1e-9 and e["min_eigenvalue"] > 0
    assert e["skew"] <= 1e-9
    assert e["regressor"] <= 1e-9


def test_inverse_kinematics_roundtrip():
    arm = TwoLinkArm(TABLE_3_1)
    q0 = np.array([np.pi / 3, -2 * np.pi / 3])
    x = np.asarray(arm.fk(q0)).ravel()
    np.testing.assert_allclose(x, [0.4, 0.0], atol=1e-15)  # 3.4.1's initial configuration
    np.testing.assert_allclose(arm.inverse_kinematics(x, elbow=-1), q0, atol=1e-12)
    with pytest.raises(InputError):
        arm.inverse_kinematics([1.0, 0.0])


def test_bezier_matches_de_casteljau(rng):
    P = rng.normal(size=(5, 2))
    for s in np.linspace(0, 1, 7):
        pts = P.copy()
        while len(pts) > 1:
            pts = (1 - s) * pts[:-1] + s * pts[1:]
        np.testing.assert_allclose(bezier(P, s), pts[0], atol=1e-14)


def test_quadratic_reference_and_task():
    s = np.linspace(0, 1, 11)
    xr = quadratic_reference([0.2, 0.3], [0, 0], [0, 0.5], s)
    np.testing.assert_allclose(xr[0], [0, 0])
    np.testing.assert_allclose(xr[-1], [0, 0.5])
    np.testing.assert_allclose(task_trajectory([0, 0], [0, 0.5], s)[:, 1], 0.5 * s**2)


def test_minimum_jerk_boundary_conditions():
    s = np.array([0.0, 1.0])
    x = minimum_jerk(1.0, [0.55, 0.0], [0.60, 0.0], s)
    np.testing.assert_allclose(x, [[0.55, 0.0], [0.60, 0.0]])
    h = 1e-4  # zero velocity and acceleration at both ends
    for s0 in (h, 1 - h):
        v = (minimum_jerk(1.0, [0.0], [1.0], s0 + h) - minimum_jerk(1.0, [0.0], [1.0], s0 - h)) / (2 * h)
        assert abs(v[0]) < 1e-6


def test_factorisation_of_the_thesis_gains():
    # (3.47): K_C = 7, K_G = 10 -> Lambda = 2, Gamma = 5 as in (3.48)
    g = gains(np.diag([0.1, 0.1]), np.diag([0.7, 0.7]), np.eye(2), 5 * np.eye(2), 0.1 * np.eye(5))
    np.testing.assert_allclose(g.Lambda, 2 * np.eye(2), atol=1e-12)
    np.testing.assert_allclose(g.Gamma, 5 * np.eye(2), atol=1e-12)


def test_factorisation_refuses_underdamped_target():
    with pytest.raises(InputError, match="mode"):
        factorise(np.diag([1.0, 7.0]), np.diag([10.0, 10.0]))


def test_given_factors_are_checked():
    with pytest.raises(InputError, match=r"\(3\.26\)"):
        gains(np.eye(2) * 0.1, np.eye(2) * 0.7, np.eye(2), np.eye(2), np.eye(5), Lambda=np.eye(2), Gamma=np.eye(2))


@pytest.mark.parametrize("kwargs, field", [({"position": 0.1, "stiffness": -1.0}, "wall.stiffness"),
                                           ({"position": "a", "stiffness": 1.0}, "wall.position"),
                                           ({"position": 0.1, "stiffness": 1.0, "axis": 2}, "wall.axis")])
def test_wall_refuses_bad_parameters_by_name(kwargs, field):
    from ricl.ocp.force_field import Wall

    with pytest.raises(InputError) as e:
        Wall(**kwargs)
    assert e.value.field == field
