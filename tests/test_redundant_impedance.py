"""The joint-space reading of (3.25)-(3.35) on the 7-joint arm (controllers/redundant_impedance.py):
W' = -s'K_q s identically (the analogue of (3.42), by differentiation along the closed loop), J s = z of
(3.33), and along a short run W is non-increasing while the arm presses into a spring."""

import casadi as ca
import numpy as np
import pytest

from ricl.controllers import redundant_impedance as ri
from ricl.controllers.slotine_li import lyapunov
from ricl.ocp.simulate import Simulator
from ricl.ocp.urdf import SerialArm, shipped

Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])


@pytest.fixture(scope="module")
def loop():
    return _loop()


def _loop(rate: float = 1.0):
    """The closed loop of the 7-joint arm at z = [q, q', x_l, Psi_hat - Psi, x_r]: (x', W, W', s'K s,
    the size of the terms that cancel, J s - z) as one Function, and the ODE of [q, q', x_l, Psi_hat - Psi] with
    x_r held."""
    arm = SerialArm(shipped("ricl_7dof"))
    n, npsi = arm.n, arm.psi.size
    x_home = np.array(arm.fk(Q0)).ravel()
    # K_q / lambda_min(M) ~ 300 1/s: RK4 at 1 ms is stable
    c = ri.RedundantImpedanceController(arm, M_D=0.5, C_D=8.0, G_D=20.0, K_q=0.5, Gamma_psi=0.5, posture=2.0, q0=Q0,
                                        x_home=x_home)
    g, Kq = c.gains, c.gains.K
    z = ca.SX.sym("z", 2 * n + 3 + npsi + 3)
    q, qd, x_l, pt, x_r = z[:n], z[n:2 * n], z[2 * n:2 * n + 3], z[2 * n + 3:2 * n + 3 + npsi], z[-3:]
    x = arm.fk(q) - ca.DM(x_home)
    f = -200.0 * ca.fmax(x[2] - 0.02, 0) * ca.DM([0, 0, 1])               # a spring above x_3 = 2 cm
    psi = ca.DM(arm.psi)
    tau, w_dot, sig = c.law(0, ca.vertcat(x_l, psi + pt), q=q, qd=qd, f=f, x_r=x_r)   # the factory object's law
    xl_dot, psi_dot, s, e = w_dot[:3], w_dot[3:], sig["s"], sig["z"]
    psi_dot = rate * psi_dot                                                  # rate != 1: a planted fault
    qdd = arm.forward_dynamics(q, qd, tau, f, psi)
    M = arm.joint_model(q, qd, psi)[0]
    W = lyapunov(s, M, pt, g.Gamma_psi)
    W_dot = ca.jtimes(W, z[:-3], ca.vertcat(qd, qdd, xl_dot, psi_dot))
    scale = ca.norm_2(s) * ca.norm_2(tau) + ca.sumsqr(s) * ca.norm_fro(M)   # the size of the cancelled terms
    terms = ca.Function("terms", [z], [W, W_dot, ca.mtimes([s.T, ca.DM(Kq), s]), scale,
                                       ca.mtimes(arm.jacobian(q), s) - e])
    state = z[:-3]
    ode = ca.Function("ode", [ca.SX.sym("t"), state, ca.SX.sym("w", 1), x_r],
                      [ca.vertcat(qd, qdd, xl_dot, psi_dot)])
    return arm, terms, ode, W, z


def _state(arm, k):
    rng = np.random.default_rng(k)
    n, npsi = arm.n, arm.psi.size
    return np.concatenate([Q0 + rng.uniform(-0.5, 0.5, n), rng.uniform(-1, 1, n), rng.uniform(-0.1, 0.1, 3),
                           rng.uniform(-0.5, 0.5, npsi) * arm.psi, rng.uniform(-0.1, 0.1, 3)])


def _identity_gap(terms, z) -> float:
    W, W_dot, sKs, scale, _ = (np.array(v) for v in terms(z))
    return abs((W_dot + sKs).item()) / (sKs.item() + scale.item() + 1.0)


@pytest.mark.parametrize("k", range(8))
def test_W_dot_is_minus_sKs_and_Js_is_z(loop, k):
    arm, terms, *_ = loop
    z = _state(arm, k)
    Js_minus_z = np.array(terms(z)[4])
    assert _identity_gap(terms, z) <= 1e-9
    assert np.abs(Js_minus_z).max() < 1e-12


def test_the_identity_fails_with_the_adaptation_at_half_rate():
    arm, terms, *_ = _loop(rate=0.5)
    assert max(_identity_gap(terms, _state(arm, k)) for k in range(8)) > 1e-3


def test_a_short_run_keeps_W_non_increasing(loop):
    arm, terms, ode, *_ = loop
    n = arm.n
    s0 = np.concatenate([Q0, np.zeros(n + 3), -0.5 * arm.psi])      # Psi_hat(0) = Psi / 2
    x_r = np.array([0.0, 0.05, 0.05])                   # 5 cm up (into the spring) and sideways
    tr = Simulator(ode, 1e-3, jit=False).run(s0, 150, p=x_r)
    W = np.array([np.array(terms(np.concatenate([s, x_r]))[0]).item() for s in tr.x])
    assert np.isfinite(W).all() and np.max(np.diff(W)) <= 1e-9 * W[0]
    assert W[-1] < W[0] - 1e-3 * W[0]                   # the loop moved: s != 0 made W decrease
