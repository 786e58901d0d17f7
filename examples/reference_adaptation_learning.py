"""Reference adaptation (section 3.2) on your own trials: make("reference-adaptation").run(trial).

Each trial is one closed-loop run of the chapter-3 arm in the radial force field (3.49) under
adaptive impedance control.  The thesis's Algorithm 1, the quadratic-model learner and Bayesian
optimisation see only the measured cost V(theta) of (3.9); the identified-model learner also sees
the run's positions, forces, joint angles, velocities and torques, identifies the field and the
arm's dynamic parameters from them and learns on the identified closed loop.  All get the same
15 runs, on ch3-r100 (R = 100), where V* sits at a cliff.
"""

import ricl
from ricl.verify import config
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import ArmTrial
from ricl.verify.parts.trial_model import TrialModel
from ricl.verify.scenarios import ch3


def main() -> dict:
    trial = ArmTrial(arm_trial.setup(config.merge(ch3.SCHEMA, {"weights": {"R": 100.0}})))   # 4 s per run
    out = {}
    for learner in ("algorithm1", "quadratic-model", "bayesian", "identified-model"):
        make = ricl.make("reference-adaptation", learner=learner, theta0=[0.2, 0.3], trials=15, radius=0.2)
        if learner == "identified-model":   # trial.measure returns V and the samples of the run
            res = make.run(trial.measure, model=TrialModel(trial))
        else:
            res = make.run(trial.cost)
        out[learner] = res.V_final
        print(f"{learner:16s} {len(res.V)} runs, V: {res.V[0]:.4f} -> {res.V_final:.4f}, theta = {res.theta.round(3)}")
    return out


if __name__ == "__main__":
    V = main()
    assert V["identified-model"] < min(V["quadratic-model"], V["bayesian"]) < V["algorithm1"]
