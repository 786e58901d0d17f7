"""The adaptive neural dynamic controller (5.29)-(5.52) in your own loop: make("neural-dynamic").

RBF networks learn M_1^-1 and the drift of the reduced model (4.9) online while the asymmetric
barrier keeps the actual velocities inside |v| < 0.15 m/s, |omega| < 0.25 rad/s (5.5).  The
kinematic command comes from the velocity-limited law at 0.8 of those limits (beta of (5.6)),
passed through a first-order filter whose derivative is known exactly (as ch5-sim does).
"""

import numpy as np

import ricl
from ricl.ocp.unicycle import RobotParameters, Unicycle


def main(dt: float = 1e-3, duration: float = 2.0, omega_f: float = 50.0) -> float:
    robot = Unicycle(RobotParameters(m0=2.0, I0=0.5, l=0.09, r=0.02))
    k_a = np.array([0.15, 0.25])
    kinematic = ricl.make("saturated-kinematic", L1=114.0, L2=3.3, L3=0.4, chi=0.001,
                                 v_max=0.8 * k_a[0], omega_max=0.8 * k_a[1])
    dynamic = ricl.make("neural-dynamic", k_a=k_a, nodes=250, seed=0)
    pose, z, z_f, ratio = np.array([-0.2, 1.0, np.pi / 3]), np.zeros(2), np.zeros(2), 0.0
    for k in range(int(round(duration / dt))):
        t = k * dt
        p_r, z_r = np.array([0.03 * t, 1.0, 0.0]), np.array([0.03, 0.0])
        z_c = kinematic.step(t, pose, p_r, z_r, dt)
        zf_dot = omega_f * (z_c - z_f)                            # command filter, z_f(0) = 0
        tau = dynamic.step(t, pose, z, z_f, zf_dot, dt)           # refuses z outside the barrier
        M1, C1, G1, F1, _, _ = (np.asarray(m) for m in robot.reduced(pose, z))
        z = z + dt * np.linalg.solve(M1, tau - C1 @ z - G1.ravel() - F1.ravel())
        pose = pose + dt * np.array([z[0] * np.cos(pose[2]), z[0] * np.sin(pose[2]), z[1]])
        z_f = z_f + dt * zf_dot
        ratio = max(ratio, float(np.max(np.abs(z) / k_a)))
    print(f"max |z_i| / k_a,i = {ratio:.3f} (< 1: Theorem 5 (iii)); |W| = {np.linalg.norm(dynamic.W):.3f}")
    return ratio


if __name__ == "__main__":
    assert main() < 1.0
