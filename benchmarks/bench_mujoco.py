"""MuJoCo loops against bare stepping: ``python benchmarks/bench_mujoco.py`` (rows in ``results/mujoco.json``).

Issue 42, item 2: a control period of each MuJoCo experiment (measure, the controller's step, apply) against the
floor, MuJoCo's own ``mj_step`` for the same physics steps on the same model with nothing else, interleaved
(3 repeats).  mj-ch3-experiment: one trial of Algorithm 1 on the bench (its periods in C, ricl.ocp.mujoco_loop) and
the same trial through the Python loop of the Plant interface; mj-ch5-kobuki and mj-ch4-lumibot: the scenario's
MuJoCo loop (velocity_loop.drive, torque_loop.drive).  Also the real-time factor of each whole scenario run.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import casadi as ca
import mujoco
import numpy as np
import timing

from ricl.ocp import mujoco_loop, mujoco_plants
from ricl.verify import scenarios, schema
from ricl.verify.parts import arm_trial, barrier_loop, mobile, social_loop, torque_loop, tracking
from ricl.verify.parts.velocity_loop import drive
from ricl.verify.scenarios import mj_ch3


def _bare(plant, steps: int):
    """``steps`` mj_step calls on ``plant``'s model from its start, nothing else."""
    def run():
        data = mujoco.MjData(plant.model)
        mujoco.mj_forward(plant.model, data)
        mujoco.mj_step(plant.model, data, steps)
    return run


def _arm() -> list[dict]:
    cfg = schema.parse(scenarios.get("mj-ch3-experiment").resolve(), mj_ch3.FIELDS)
    st = arm_trial.setup({k: cfg[k] for k in arm_trial.TRIAL_SCHEMA})
    trial = mj_ch3.MujocoTrial(cfg, st)
    theta = np.asarray(cfg["theta0"], float)
    plant = mujoco_plants.PlanarArm(st.arm.params, st.q0, trial.x_home[0] + st.environment.position,
                                    st.environment.stiffness, dict(cfg["mujoco"]))
    native = mujoco_loop.arm_trial

    def python_loop():
        mujoco_loop.arm_trial = lambda *a: None
        try:
            trial(theta)
        finally:
            mujoco_loop.arm_trial = native

    n = trial.n
    s = timing.interleaved({"native": lambda: trial(theta), "python": python_loop,
                            "bare": _bare(plant, n * plant._steps(st.dt))}, 3)
    what = f"mj-ch3-experiment, one trial ({n} periods): per period"
    return [timing.row("2", f"{what}, periods in C", s["native"], s["bare"], "bare mj_step, same steps", unit="us",
                       scale=1e6 / n, goal="<= 2"),
            timing.row("2", f"{what}, Python loop (Plant interface)", s["python"], s["bare"],
                       "bare mj_step, same steps", unit="us", scale=1e6 / n)]


def _kobuki() -> list[dict]:
    sc = scenarios.get("mj-ch5-kobuki")
    cfg = sc.resolve()
    humans = mobile.humans_of(cfg)
    t = ca.SX.sym("t")
    reference = ca.Function("reference", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))])
    dt = float(cfg["dt"])
    n = int(round(float(cfg["horizon"]) / dt))
    plant = mujoco_plants.DifferentialDrive(cfg["initial_pose"], dict(cfg["kobuki"]))

    def loop():
        drive(mujoco_plants.DifferentialDrive(cfg["initial_pose"], dict(cfg["kobuki"])),
              barrier_loop.controller_of(cfg, humans), reference, n, dt)

    s = timing.interleaved({"loop": loop, "bare": _bare(plant, n * plant._steps(dt)),
                            "scenario": lambda: sc.run(cfg)}, 3)
    return [timing.row("2", f"mj-ch5-kobuki loop ({n} periods): per period", s["loop"], s["bare"],
                       "bare mj_step, same steps", unit="us", scale=1e6 / n, goal="<= 2"),
            _real_time("mj-ch5-kobuki", s["scenario"], float(cfg["horizon"]))]


def _lumibot() -> list[dict]:
    sc = scenarios.get("mj-ch4-lumibot")
    given = sc.resolve()
    r = sc.run(given)
    cfg = r.cfg                                   # parsed
    n = r.trace.u.shape[0]
    dt = float(cfg["dt"])
    humans = mobile.humans_of(cfg)
    ref0 = social_loop.social.initial_reference(cfg, humans)
    pose = ref0[[0, 1, 4]] if cfg["initial_pose"] is None else np.asarray(cfg["initial_pose"], float)
    reference, targets = social_loop.social_targets(cfg, humans, pose, n, dt)
    rb = cfg["robot"]
    params = {**dict(cfg["lumibot"]), "mass": rb["m0"], "yaw_inertia": rb["I0"], "wheel_base": rb["l"],
              "wheel_radius": rb["r"]}

    def base():
        return mujoco_plants.DifferentialDrive(pose, params, actuation="torque", humans=[h.radius for h in humans])

    def loop():
        torque_loop.drive(base(), *tracking.controllers_of(cfg), reference, targets, humans, dt)

    plant = base()
    s = timing.interleaved({"loop": loop, "bare": _bare(plant, n * plant._steps(dt)),
                            "scenario": lambda: sc.run(given)}, 3)
    return [timing.row("2", f"mj-ch4-lumibot loop ({n} periods): per period", s["loop"], s["bare"],
                       "bare mj_step, same steps", unit="us", scale=1e6 / n, goal="<= 2"),
            _real_time("mj-ch4-lumibot", s["scenario"], float(cfg["horizon"]))]


def _real_time(name: str, wall: list[float], horizon: float) -> dict:
    """The whole scenario run (its MuJoCo loop, ricl's model beside it, the signals) against its simulated time."""
    return timing.row("2", f"{name}: whole scenario run", wall, [horizon], "simulated time", unit="s", scale=1.0,
                      goal="< 1 (faster than real time)")


def main() -> dict:
    return timing.emit("mujoco", [*_arm(), *_kobuki(), *_lumibot()])


if __name__ == "__main__":
    main()
