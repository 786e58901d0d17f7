"""The barrier-Lyapunov kinematic law (5.9)-(5.17) in your own loop: make("blf-kinematic").

The Kobuki task of 5.6: reference x_r = 0.2 t, y_r = sin(x_r), a keep-out zone of radius 0.4 m
around [1.0, -0.3], limits |v|, |omega| <= 0.4; the robot obeys the commands exactly.
"""

import casadi as ca
import numpy as np

import ricl
from ricl.ocp.proxemics import Human
from ricl.ocp.unicycle import sine_reference


def main(dt: float = 0.005, duration: float = 30.0) -> float:
    human = Human.make(center=[1.0, -0.3], radius=0.4)
    law = ricl.make("blf-kinematic", humans=[human], L1=114.0, L2=3.3, L3=0.4, chi=0.001,
                           v_max=0.4, omega_max=0.4)
    tau = ca.SX.sym("t")
    reference = ca.Function("reference", [tau], list(sine_reference(tau, 0.2, 0.0)))  # x_r = 0.2 t, y_r = sin x_r
    pose, closest = np.zeros(3), np.inf
    for k in range(int(round(duration / dt))):
        t = k * dt
        p_r, z_r = (np.asarray(a).ravel() for a in reference(t))
        v, w = law.step(t, pose, p_r, z_r, dt)
        pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
        closest = min(closest, float(np.linalg.norm(pose[:2] - human.center)) - human.radius)
    print(f"closest approach to the zone {closest:.3f} m (> 0: g(xi(t)) > 0 throughout, Theorem 4)")
    return closest


if __name__ == "__main__":
    assert main() > 0.0
