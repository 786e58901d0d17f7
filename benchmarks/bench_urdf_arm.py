"""URDF-arm speed figures (medians of 5): run ``python benchmarks/bench_urdf_arm.py``.

Target (issue 23): the 7-joint closed loop of ch3-7dof (plant + joint-space adaptive impedance law,
compiled as today's arm) runs faster than real time.  Reported: the size of each model (CasADi
instructions), the time to build it from the URDF, the RK4 steps per second of the continuous closed loop
(interpreted and compiled with ``jit``) against the 2-link ch3 trial loop of the same dt, the real-time
factor of the ch3-7dof run (claims' signals included; its learner's trials timed apart) and of cbf-arm-7dof
(the filter every step, the torque held, and its dt/2 re-run for the workspace claim included), and the
filter's median call time.
"""

from __future__ import annotations

import copy
import json
import time

import numpy as np
from bench_ch3 import median_time  # the sibling script's timer (benchmarks run from this folder)

from ricl.ocp.simulate import Simulator
from ricl.ocp.urdf import SerialArm, shipped
from ricl.verify import scenarios
from ricl.verify.parts import arm_trial
from ricl.verify.scenarios import urdf_arm

STEPS = 2000


def _steps_per_s(ode, s0, p, jit: bool) -> tuple[float, float]:
    t0 = time.perf_counter()
    sim = Simulator(ode, 1e-3, jit=jit)
    sim.run(s0, 10, p=p)                                 # build (and compile) outside the timing
    build = time.perf_counter() - t0
    return STEPS / median_time(lambda: sim.run(s0, STEPS, p=p), 5), build


def main() -> dict:
    out = {}
    t0 = time.perf_counter()
    arm = SerialArm(shipped("ricl_7dof"))
    out["urdf_build_s"] = time.perf_counter() - t0
    out["instructions"] = {f.name(): f.n_instructions() for f in (arm.inverse_dynamics, arm.joint_model,
                                                                  arm.regressor, arm.forward_dynamics)}
    sc = scenarios.get("ch3-7dof")
    cfg = sc.resolve()
    ode, *_ = urdf_arm._functions(cfg, urdf_arm.arm_of(cfg))
    out["instructions"]["closed_loop_7"] = ode.n_instructions()
    s0 = np.concatenate([cfg["q0"], np.zeros(arm.n + 3), 0.5 * arm.psi, [0.0]])
    trial = arm_trial.ArmTrial(arm_trial.setup(copy.deepcopy(arm_trial.TRIAL_SCHEMA)))   # ch3-ke110's trial
    out["instructions"]["closed_loop_2"] = trial._ode.n_instructions()
    p2 = trial.parameters(np.array([0.0, 0.25]))
    for name, f, s, p in (("7_joint", ode, s0, [0.0]), ("2_link", trial._ode, trial.s0, p2)):
        for jit in (False, True):
            rate, build = _steps_per_s(f, s, p, jit)
            out[f"steps_per_s_{name}_{'jit' if jit else 'vm'}"] = rate
            out[f"build_s_{name}_{'jit' if jit else 'vm'}"] = build
    for name in ("ch3-7dof", "cbf-arm-7dof"):
        s = scenarios.get(name)
        c = s.resolve(["trials=0"])                       # the run alone, without the learner's trials
        s.run(c)                                          # warm: compiled code cached
        wall = median_time(lambda s=s, c=c: s.run(c), 3)
        out[f"real_time_factor_{name}"] = c["horizon"] / wall
    s = scenarios.get("ch3-7dof")
    c = s.resolve()
    out["ch3-7dof_with_learning_s"] = median_time(lambda: s.run(c), 3)
    out["ch3-7dof_trials"] = len(s.run(c).learning.V)
    r = scenarios.get("cbf-arm-7dof").run(scenarios.get("cbf-arm-7dof").resolve())
    out["filter_median_us"] = float(np.median(r.trace.signals["filter_time_us"]))
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
