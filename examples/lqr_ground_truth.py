"""Interaction LQR ground truth for a mass-damping-stiffness environment (2.19)-(2.24)."""

import numpy as np

from ricl.ocp.environment import Environment
from ricl.ocp.interaction import InteractionProblem, Weights
from ricl.ocp.reference import decaying
from ricl.ocp.riccati import solve_care


def main() -> None:
    env = Environment("mass-damping-stiffness", M=1.0, C=1.0, G=1.0)
    problem = InteractionProblem(env, decaying([0.2], rate=0.5), Weights(Q1=1.0, Q2=1.0, R=1.0))
    sol = solve_care(problem.A, problem.B, problem.Q, problem.R)
    imp = problem.impedance(sol.K)
    print("K =", sol.K, " residual =", f"{sol.residual:.1e}")
    print(f"impedance: damping {imp.damping[0, 0]:.4f}, stiffness {imp.stiffness[0, 0]:.4f}, "
          f"feed-forward {imp.feedforward[0, 0]:.4f}")
    # closed form of the stiffness gain: sqrt(G^2 + Q2/R) - G
    assert np.isclose(imp.stiffness[0, 0], np.sqrt(2.0) - 1.0, rtol=1e-9)


if __name__ == "__main__":
    main()
