"""The adaptive robust dynamic controller (4.39)-(4.40) in your own loop: make("robust-dynamic").

A kinematic law gives the velocity command z_c; the dynamic controller turns it into the torque
tau that drives the robot's actual velocities z onto z_c.  The "world" is the reduced model
(4.9) of the chapter-5 robot, M_1 z' + C_1 z + G_1 + F_1 = tau, with friction the controller
does not know; z_c' is taken by a backward difference, as a robot loop would.
"""

import numpy as np

import ricl
from ricl.ocp.unicycle import RobotParameters, Unicycle


def main(dt: float = 1e-3, duration: float = 10.0) -> float:
    robot = Unicycle(RobotParameters(m0=2.0, I0=0.5, l=0.09, r=0.02, friction_v=0.5, friction_omega=0.1))
    kinematic = ricl.make("kanayama")
    dynamic = ricl.make("robust-dynamic", K=15.0, b=0.01, a0=1.0, decay=0.01)
    pose, z, zc_prev, worst_late = np.array([0.0, -0.2, 0.0]), np.zeros(2), None, 0.0
    for k in range(int(round(duration / dt))):
        t = k * dt
        p_r, z_r = np.array([0.1 * t, 0.0, 0.0]), np.array([0.1, 0.0])      # a straight line at 0.1 m/s
        z_c = kinematic.step(t, pose, p_r, z_r)
        zc_dot = np.zeros(2) if zc_prev is None else (z_c - zc_prev) / dt
        tau = dynamic.step(t, pose, z, z_c, zc_dot, dt)
        M1, C1, G1, F1, _, _ = (np.asarray(m) for m in robot.reduced(pose, z))
        z = z + dt * np.linalg.solve(M1, tau - C1 @ z - G1.ravel() - F1.ravel())
        pose = pose + dt * np.array([z[0] * np.cos(pose[2]), z[0] * np.sin(pose[2]), z[1]])
        zc_prev = z_c
        if t > duration / 2:
            worst_late = max(worst_late, float(np.abs(z - z_c).max()))
    psi = np.array2string(dynamic.psi_hat, precision=2)
    print(f"max |z - z_c| over the second half: {worst_late:.2e}; psi_hat = {psi}")
    return worst_late


if __name__ == "__main__":
    assert main() < 0.05
