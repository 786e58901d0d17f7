"""The adaptive Cartesian impedance controller (3.25)-(3.35) in your own loop: make("adaptive-impedance").

The 2-link arm of Table 3.1 follows a quadratic reference (3.45) in free space while Psi_hat
adapts; the "world" is the arm's rigid-body model (3.1) with its true parameters.
"""

import numpy as np

import ricl
from ricl.ocp.arm import TABLE_3_1, TwoLinkArm
from ricl.ocp.trajectory import quadratic_reference


def main(dt: float = 1e-3, duration: float = 4.0) -> float:
    arm = TwoLinkArm(TABLE_3_1)
    q, qd = np.array([np.pi / 3, -2 * np.pi / 3]), np.zeros(2)
    home = np.asarray(arm.fk(q)).ravel()                  # positions relative to the start (3.4.1)
    law = ricl.make("adaptive-impedance", arm=arm, M_D=0.1, C_D=0.7, G_D=1.0, K=5.0, Gamma_psi=0.1,
                           x_home=home)
    theta, start, end = np.array([0.3, 0.25]), np.zeros(2), np.array([0.0, 0.5])
    for k in range(int(round(duration / dt))):
        x_r = np.asarray(quadratic_reference(theta, start, end, min(k * dt / duration, 1.0))).ravel()
        tau = law.step(k * dt, q, qd, np.zeros(2), x_r, dt)
        qdd = np.asarray(arm.forward_dynamics(q, qd, tau, np.zeros(2), arm.psi)).ravel()
        q, qd = q + dt * qd, qd + dt * qdd                   # semi-implicit Euler would do as well
    error = float(np.linalg.norm(np.asarray(arm.fk(q)).ravel() - home - end))
    print(f"distance to the reference's end point after {duration} s: {error:.3f} m "
          f"(the target impedance M_D, C_D, G_D = 0.1, 0.7, 1 is compliant); Psi_hat = {law.psi_hat.round(3)}")
    return error


if __name__ == "__main__":
    assert main() < 0.2
