"""Kanayama's tracking law [77] in your own loop: ricl.make("kanayama") + step().

The robot starts off the sine reference of (4.46) and converges onto it; the "world" is the
unicycle kinematics (4.1), integrated with Euler steps, and the commands are unlimited.
"""

import numpy as np

import ricl


def reference(t: float, c: float = 0.1):
    """x_r = c t, y_r = sin(c t): pose and velocities (4.18)-(4.20) in closed form."""
    xd, yd, ydd = c, c * np.cos(c * t), -c * c * np.sin(c * t)
    v = np.hypot(xd, yd)
    return np.array([c * t, np.sin(c * t), np.arctan2(yd, xd)]), np.array([v, xd * ydd / v**2])


def main(dt: float = 0.01, duration: float = 30.0) -> float:
    law = ricl.make("kanayama", k_x=10.0, k_y=64.0, k_theta=16.0)
    pose, peak = np.array([-0.5, 0.5, np.pi / 3]), 0.0
    for k in range(int(round(duration / dt))):
        p_r, z_r = reference(k * dt)
        v, w = law.step(k * dt, pose, p_r, z_r)
        peak = max(peak, abs(v), abs(w))
        pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
    error = float(np.linalg.norm(reference(duration)[0][:2] - pose[:2]))
    print(f"final position error {error:.2e} m; largest command {peak:.2f} (no limits: compare saturated_tracking.py)")
    return error


if __name__ == "__main__":
    assert main() < 1e-2
