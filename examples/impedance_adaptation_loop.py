"""Impedance adaptation in your own loop: ricl.make("impedance-adaptation") + step().

The environment below stands in for the real one; the adapter only sees xi and f.
"""

import numpy as np

import ricl
from ricl.ocp.environment import Environment
from ricl.ocp.interaction import InteractionProblem, Weights
from ricl.ocp.reference import decaying
from ricl.ocp.riccati import solve_care


def main(dt: float = 1e-3, duration: float = 4.0) -> float:
    env = Environment("damping-stiffness", C=0.8, G=1.5)
    problem = InteractionProblem(env, decaying([0.2], rate=0.5), Weights(Q2=1.0, R=1.0))
    adapter = ricl.make("impedance-adaptation", Q=problem.Q, R=problem.R,
                               K0=problem.default_K0(), explore_time=2.0, interval=0.1)
    xi, f = problem.xi0.copy(), np.zeros(problem.q)
    for k in range(int(round(duration / dt))):
        f = adapter.step(k * dt, xi, f, dt)           # f acts over the next sample period
        k1 = np.asarray(problem.ode(xi, f)).ravel()    # the "world": one RK4 step
        k2 = np.asarray(problem.ode(xi + dt / 2 * k1, f)).ravel()
        k3 = np.asarray(problem.ode(xi + dt / 2 * k2, f)).ravel()
        k4 = np.asarray(problem.ode(xi + dt * k3, f)).ravel()
        xi = xi + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    K_star = solve_care(problem.A, problem.B, problem.Q, problem.R).K
    error = float(np.linalg.norm(adapter.K - K_star) / np.linalg.norm(K_star))
    print("learned K =", adapter.K, " LQR K* =", K_star, f" relative error {error:.1e}")
    print("warnings:", adapter.result.warnings or "none")
    return error


if __name__ == "__main__":
    main()
