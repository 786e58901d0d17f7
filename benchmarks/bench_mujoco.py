"""MuJoCo experiment speed figures (medians of 3): run ``python benchmarks/bench_mujoco.py``.

Target (issue 24): each MuJoCo experiment scenario runs faster than real time.  For each: the real-time
factor of the whole scenario run (the MuJoCo loop, the same controller on ricl's model for the comparison,
and the claims' signals), of the MuJoCo loop alone, and where the loop's time goes: MuJoCo's physics
(``mj_step``, its sensors read), the controller's ``step`` (compiled), and the Python glue around them.  For
mj-ch3-experiment, simulated trial time (all trials on MuJoCo) per wall second, and one MuJoCo trial alone.
"""

from __future__ import annotations

import json
import time

import casadi as ca
from bench_ch3 import median_time  # the sibling script's timer (benchmarks run from this folder)

from ricl.ocp import mujoco_plants
from ricl.verify import scenarios
from ricl.verify.parts import arm_trial, barrier_loop, mobile
from ricl.verify.parts.velocity_loop import drive
from ricl.verify.scenarios import mj_ch3


def _kobuki() -> dict:
    sc = scenarios.get("mj-ch5-kobuki")
    cfg = sc.resolve()
    sc.run(cfg)                                           # warm: compiled code cached
    horizon = float(cfg["horizon"])
    out = {"real_time_factor_scenario": horizon / median_time(lambda: sc.run(cfg), 3)}
    humans = mobile.humans_of(cfg)
    t = ca.SX.sym("t")
    reference = ca.Function("reference", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))])
    n, dt = int(round(horizon / cfg["dt"])), float(cfg["dt"])
    parts = []

    def loop():
        base = mujoco_plants.DifferentialDrive(cfg["initial_pose"], dict(cfg["kobuki"]))
        t0 = time.perf_counter()
        _, _, (plant, ctrl) = drive(base, barrier_loop.controller_of(cfg, humans), reference, n, dt)
        parts.append((time.perf_counter() - t0, plant, ctrl))

    loop()
    wall = median_time(loop, 3)
    total, plant, ctrl = sorted(parts)[len(parts) // 2]
    out.update({"real_time_factor_mujoco_loop": horizon / wall, "physics_and_sensors_s": plant,
                "controller_s": ctrl, "glue_s": total - plant - ctrl, "loop_s": total, "control_steps": n,
                "us_per_step": 1e6 * total / n})
    return out


def _lumibot() -> dict:
    sc = scenarios.get("mj-ch4-lumibot")
    cfg = sc.resolve()
    sc.run(cfg)
    horizon = float(cfg["horizon"])
    runs = []

    def once():
        runs.append(sc.run(cfg))

    wall = median_time(once, 3)
    r = sorted(runs, key=lambda x: x.wall_time_s)[len(runs) // 2]
    n = r.trace.u.shape[0]
    return {"real_time_factor_scenario": horizon / wall, "physics_and_sensors_s": r.physics_s,
            "controller_s": r.controller_s, "real_time_factor_mujoco_loop": horizon / (r.physics_s + r.controller_s),
            "control_steps": n, "us_per_step_physics": 1e6 * r.physics_s / n,
            "us_per_step_controller": 1e6 * r.controller_s / n}


def _arm() -> dict:
    sc = scenarios.get("mj-ch3-experiment")
    cfg = sc.resolve()
    r = sc.run(cfg)
    simulated = len(r.learning.V) * float(cfg["task"]["duration"])
    wall = median_time(lambda: sc.run(cfg), 3)
    trial = mj_ch3.MujocoTrial(cfg, arm_trial.setup({k: cfg[k] for k in arm_trial.TRIAL_SCHEMA}))
    one = median_time(lambda: trial(r.learning.theta), 3)
    return {"real_time_factor_scenario": simulated / wall, "real_time_factor_one_mujoco_trial":
            float(cfg["task"]["duration"]) / one, "mujoco_trials": len(r.learning.V),
            "us_per_step_mujoco_trial": 1e6 * one / trial.n}


def main() -> dict:
    return {"mj-ch3-experiment": _arm(), "mj-ch5-kobuki": _kobuki(), "mj-ch4-lumibot": _lumibot()}


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
