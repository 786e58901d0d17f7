"""Chapter-3 speed figures (medians): run ``python benchmarks/bench_ch3.py``.

Targets (issue 3): one 4 s trial of the arm closed loop at dt = 1 ms < 0.3 s; a full 10-trial
learning run < 5 s; the ground truth theta* < 30 s.
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from ricl.controllers import reference_adaptation as ra
from ricl.controllers.reference_adaptation import identified_model
from ricl.ocp.trial_optimum import minimise
from ricl.verify import config
from ricl.verify.parts import arm_trial
from ricl.verify.parts.arm_trial import ArmTrial
from ricl.verify.parts.trial_model import TrialModel
from ricl.verify.scenarios import ch3


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> dict:
    cfg = config.merge(ch3.SCHEMA, {})
    t0 = time.perf_counter()
    trial = ArmTrial(arm_trial.setup(cfg))
    build = time.perf_counter() - t0
    trial.cost([0.2, 0.3])
    one = median_time(lambda: trial.cost([0.2, 0.3]), 20)
    alg1 = median_time(lambda: ra.algorithm1(trial.cost, [0.2, 0.3], 34), 3)
    qm = median_time(lambda: ra.quadratic_model(trial.cost, [0.2, 0.3], 15, radius=0.2), 3)
    bo = median_time(lambda: ra.bayesian(trial.cost, [0.2, 0.3], 15, radius=0.2), 3)
    model = TrialModel(trial)
    im = median_time(lambda: identified_model(trial.measure, model, [0.2, 0.3], 15, radius=0.2), 3)
    gt = cfg["ground_truth"]
    t0 = time.perf_counter()
    minimise(trial.cost, trial.cost_and_gradient, gt["lower"], gt["upper"], grid=gt["grid"])
    truth = time.perf_counter() - t0
    ricl = shutil.which("ricl") or str(Path(sys.executable).with_name("ricl"))
    full = median_time(lambda: subprocess.run([ricl, "simulate", "ch3-ke110", "--json"], check=True,
                                              capture_output=True), 3)
    result = {"build_and_jit_s": build, "one_trial_s": one, "algorithm1_10_iterates_34_runs_s": alg1,
              "quadratic_model_15_runs_s": qm, "bayesian_15_runs_s": bo,
              "identified_model_15_runs_s": im, "ground_truth_s": truth,
              "ricl_simulate_ch3_ke110_process_s (5 learners + ground truth)": full}
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
