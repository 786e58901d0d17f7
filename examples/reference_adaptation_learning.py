"""Reference adaptation (section 3.2) on your own trials: make("reference-adaptation").run(trial).

Each trial is one closed-loop run of the chapter-3 arm in the radial force field (3.49) under
adaptive impedance control; the learner sees only the measured cost V(theta) of (3.9).  The
thesis's Algorithm 1, the quadratic-model learner and Bayesian optimisation get the same 15 runs.
"""

import controllers
from verify import ch3
from verify.ch3_loop import ArmTrial


def main() -> dict:
    trial = ArmTrial(ch3.setup(ch3.SCHEMA))        # ch3-ke110: K_E = 110 N/m, Q = R = 1, 4 s per run
    out = {}
    for learner in ("algorithm1", "quadratic-model", "bayesian"):
        res = controllers.make("reference-adaptation", learner=learner, theta0=[0.2, 0.3], trials=15,
                               radius=0.2).run(trial.cost)
        out[learner] = res.V_final
        print(f"{learner:16s} {len(res.V)} runs, V: {res.V[0]:.4f} -> {res.V_final:.4f}, theta = {res.theta.round(3)}")
    return out


if __name__ == "__main__":
    V = main()
    assert max(V["quadratic-model"], V["bayesian"]) < V["algorithm1"]
