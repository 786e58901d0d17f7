"""The velocity-limited kinematic law (4.24)-(4.30) in your own loop: make("saturated-kinematic").

Same task as kanayama_tracking.py (the (4.46) start pose and sine reference), with the command
limits |v| <= 0.35 m/s, |omega| <= 0.3 rad/s of (4.46) held at every step by the soft saturation.
"""

import casadi as ca
import numpy as np

import ricl
from ricl.ocp.unicycle import sine_reference


def main(dt: float = 0.01, duration: float = 60.0) -> tuple[float, float]:
    law = ricl.make("saturated-kinematic", L1=10.0, L2=20.0, L3=20.0, chi=0.02, v_max=0.35, omega_max=0.3)
    tau = ca.SX.sym("t")
    c = 0.1
    reference = ca.Function("reference", [tau], list(sine_reference(tau, c, 0.0)))   # (4.46) by differentiation
    pose, worst = np.array([-0.5, 0.5, np.pi / 3]), 0.0
    for k in range(int(round(duration / dt))):
        t = k * dt
        p_r, z_r = (np.asarray(a).ravel() for a in reference(t))
        v, w = law.step(t, pose, p_r, z_r, dt)
        worst = max(worst, abs(v) / 0.35, abs(w) / 0.3)
        pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
    error = float(np.hypot(c * duration - pose[0], np.sin(c * duration) - pose[1]))
    print(f"largest |command| / limit = {worst:.3f} (< 1); final position error {error:.3f} m "
          "(the least-squares (4.30) leaves a lateral error: docs/deviations.md)")
    return worst, error


if __name__ == "__main__":
    assert main()[0] < 1.0
