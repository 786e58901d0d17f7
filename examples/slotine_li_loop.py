"""Slotine-Li adaptive joint-space control in your own loop: make("slotine-li").

The chapter-2 arm of 2.3.1 (m = 2 kg, l = 0.2 m) tracks a joint-space sinusoid from 0.05 rad
off its start; the estimate Psi_hat starts at half the true value and adapts as
Psi_hat' = -Gamma^-1 Y' s (Gamma = 1 here: ch2-mds-arm's 0.05 suits a start on the trajectory).
"""

import numpy as np

import ricl
from ricl.ocp.arm import resolve


def main(dt: float = 1e-3, duration: float = 6.0) -> tuple[float, float]:
    arm = resolve("chapter-2")
    law = ricl.make("slotine-li", arm=arm, Lambda_q=20.0, K_D=2.0, Gamma=1.0, psi_hat0_scale=0.5)
    q, qd = np.array([0.55, 0.45]), np.zeros(2)          # 0.05 rad off the desired start
    errors = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        w = np.array([1.0, 1.5])
        q_d, qd_d, qdd_d = 0.5 + 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t), -0.2 * w**2 * np.sin(w * t)
        tau = law.step(t, q, qd, q_d, qd_d, qdd_d, dt)
        qdd = np.asarray(arm.forward_dynamics(q, qd, tau, np.zeros(2), arm.psi)).ravel()
        qd = qd + dt * qdd                                   # semi-implicit Euler
        q = q + dt * qd
        errors.append(float(np.abs(q - q_d).max()))
    first, last = max(errors[:1000]), max(errors[-1000:])
    print(f"max joint error: {first:.3f} rad in the first second, {last:.2e} rad in the last")
    return first, last


if __name__ == "__main__":
    first, last = main()
    assert last < 0.1 * first
