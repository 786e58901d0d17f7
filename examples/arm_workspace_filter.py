"""A CBF workspace limit for the arm in your own loop: make("cbf-arm") guarding make("adaptive-impedance").

The reference of (3.45) bulges to x1 = 0.15 m; the filter keeps the end effector at x1 <= 0.1 m
by changing the joint torques as little as possible (in the end effector's acceleration metric).
"""

import numpy as np

import ricl
from ricl.ocp.arm import TABLE_3_1, TwoLinkArm
from ricl.ocp.trajectory import quadratic_reference


def main(dt: float = 1e-3, duration: float = 4.0) -> float:
    arm = TwoLinkArm(TABLE_3_1)
    q, qd = np.array([np.pi / 3, -2 * np.pi / 3]), np.zeros(2)
    home = np.asarray(arm.fk(q)).ravel()
    nominal = ricl.make("adaptive-impedance", arm=arm, x_home=home)
    guard = ricl.make("cbf-arm", arm=arm, planes=[([1.0, 0.0], 0.1)], x_home=home, tau_max=50.0)
    theta, worst = np.array([0.3, 0.25]), -np.inf
    for k in range(int(round(duration / dt))):
        x_r = np.asarray(quadratic_reference(theta, np.zeros(2), np.array([0.0, 0.5]), k * dt / duration)).ravel()
        tau = guard.step(k * dt, q, qd, nominal.step(k * dt, q, qd, np.zeros(2), x_r, dt))
        qdd = np.asarray(arm.forward_dynamics(q, qd, tau, np.zeros(2), arm.psi)).ravel()
        qd = qd + dt * qdd
        q = q + dt * qd
        worst = max(worst, float(np.asarray(arm.fk(q)).ravel()[0] - home[0]))
    print(f"largest x1 = {worst:.5f} m (limit 0.1 m; the reference reaches 0.15 m)")
    return worst


if __name__ == "__main__":
    assert main() <= 0.1 + 1e-4
