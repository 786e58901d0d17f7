"""The verdicts concern the objects users import: each mobile-robot controller of ``ricl.make``, driven through a
plant of :mod:`ricl.ocp.plant` in a user's loop (measure, ``step``, hold the command for dt), follows the
scenario's own closed loop.

The two loops differ by the scheme, not by the law: the user's loop holds each command over its period (zero-order
hold) and differentiates z_c by a backward difference, where the scenario integrates the continuous loop; both
are first-order errors in dt, whose constant grows with how fast the command moves (Kanayama's unbounded law on
ch4-tracking-kanayama reaches 6.8 rad/s: 0.4 m apart at 1 ms, 0.06 m at 0.125 ms).  So the test asks for no
number picked to pass: the gap must halve (to within 0.4-0.6) at each of two halvings of dt, which two
implementations of the same law do and two different laws do not (their gap tends to a constant: blf-kinematic
with L2 1 % off gave ratios 0.97 and 0.99).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ricl import controllers
from ricl.ocp.plant import unicycle_dynamics, unicycle_kinematics
from ricl.ocp.unicycle import RobotParameters
from ricl.verify import scenarios
from ricl.verify.parts import barrier_loop, mobile, social, social_loop, tracking
from ricl.verify.parts.torque_loop import drive as torque_drive
from ricl.verify.parts.velocity_loop import drive


def _first_order(gap, dts=(1e-3, 5e-4, 2.5e-4)) -> None:
    """The gap halves with dt: each ratio g(dt/2) / g(dt) within 0.4-0.6."""
    g = [gap(dt) for dt in dts]
    ratios = [b / a for a, b in zip(g[:-1], g[1:], strict=True)]
    assert all(0.4 < r < 0.6 for r in ratios), (g, ratios)


def _kinematic(name: str, sets: list[str], make, horizon: float):
    """The gap in pose between ``name``'s run and ``make(cfg)`` on the perfect inner loop z = z_c (5.6)."""
    def gap(dt: float) -> float:
        sc = scenarios.get(name)
        cfg = sc.resolve([*sets, f"horizon={horizon}", f"dt={dt}"])
        own = sc.run(cfg).trace.x[:, :3]
        t = ca.SX.sym("t")
        p_r, z_r = mobile.configured_reference(cfg, t)
        pose = np.asarray(cfg["initial_pose"], float)
        tr, _, _ = drive(unicycle_kinematics(pose, dt), make(cfg), ca.Function("ref", [t], [ca.vertcat(
            p_r, z_r)]), int(round(horizon / dt)), dt)
        return float(np.abs(tr.x[:, :3] - own).max())
    return gap


KINEMATIC = {
    "kanayama": ("ch4-tracking-kanayama", ["inner=perfect"], lambda cfg: tracking.controllers_of(cfg)[0]),
    "saturated-kinematic": ("ch4-tracking", ["inner=perfect"], lambda cfg: tracking.controllers_of(cfg)[0]),
    "blf-kinematic": ("ch5-kobuki", [], lambda cfg: barrier_loop.controller_of(cfg, mobile.humans_of(cfg))),
}


@pytest.mark.parametrize("controller", sorted(KINEMATIC))
def test_a_kinematic_controller_object_follows_its_scenario(controller):
    name, sets, make = KINEMATIC[controller]
    _first_order(_kinematic(name, sets, make, 5.0))


def test_the_chapter4_controller_objects_on_the_dynamic_robot_follow_the_social_scenario():
    """saturated-kinematic and robust-dynamic (z_c' by backward difference) on (4.9) against ch4-keepout-a1."""
    def gap(dt: float) -> float:
        sc = scenarios.get("ch4-keepout-a1")
        cfg = sc.resolve(["horizon=10", f"dt={dt}", "compare=[]"])
        own = sc.run(cfg).trace.x
        humans = mobile.humans_of(cfg)
        pose = social.initial_reference(cfg, humans)[[0, 1, 4]]
        reference, targets = social_loop.social_targets(cfg, humans, pose, int(round(10 / dt)), dt)
        tr, _, _ = torque_drive(unicycle_dynamics(RobotParameters(**cfg["robot"]), pose, dt),
                                *tracking.controllers_of(cfg), reference, targets, humans, dt)
        return float(np.abs(tr.x[:, 5:17] - own[:, 5:17]).max())   # pose, z, eta, psi_hat
    _first_order(gap)


def test_the_neural_controller_object_follows_ch5_sim():
    """blf-kinematic (limits beta k_a) -> the command filter z_f' = omega_f (z_c - z_f) -> neural-dynamic, on
    (4.9), against ch5-sim's continuous loop (its state [p, z, eta, W_M, W_P, z_f])."""
    horizon = 1.0

    def gap(dt: float) -> float:
        sc = scenarios.get("ch5-sim")
        cfg = sc.resolve([f"horizon={horizon}", f"dt={dt}", "every=1", "neural.nodes=20"])
        own = sc.run(cfg).trace.x
        g, nn, k_a, beta = cfg["gains"], cfg["neural"], np.asarray(cfg["k_a"], float), float(cfg["beta"])
        kin = controllers.make("blf-kinematic", humans=mobile.humans_of(cfg), L1=g["L1"], L2=g["L2"], L3=g["L3"],
                               chi=g["chi"], v_max=beta * k_a[0], omega_max=beta * k_a[1])
        dyn = controllers.make("neural-dynamic", k_a=k_a, seed=cfg["seed"], **{k: nn[k] for k in (
            "L_ez", "c", "Gamma", "Lambda", "gamma", "beta", "s_M", "s_P", "mu", "floor", "nodes", "low", "high",
            "init_scale")})
        pose = np.asarray(cfg["initial_pose"], float)
        plant = unicycle_dynamics(RobotParameters(**cfg["robot"]), pose, dt)
        t = ca.SX.sym("t")
        ref = ca.Function("ref", [t], [ca.vertcat(*mobile.configured_reference(cfg, t))])
        w_f, z_f, worst = float(cfg["command_filter"]), np.zeros(2), 0.0
        for k in range(int(round(horizon / dt))):
            m = plant.measure()
            worst = max(worst, float(np.abs(m["pose"] - own[k, :3]).max()), float(np.abs(m["z"] - own[k, 3:5]).max()))
            r = np.asarray(ref(k * dt)).ravel()
            z_c = kin.step(k * dt, m["pose"], r[:3], r[3:], dt)
            zf_dot = w_f * (z_c - z_f)
            tau = dyn.step(k * dt, m["pose"], m["z"], z_f, zf_dot, dt)
            z_f = z_f + dt * zf_dot
            plant.apply(tau, dt)
        return worst
    _first_order(gap)


def test_the_adaptive_impedance_object_on_the_arm_follows_the_chapter3_trial():
    """adaptive-impedance (3.25)-(3.35) on the 2-link arm (3.1) in the 110 N/m field of ch3-ke110 (plant.planar_arm,
    the measured force fed back) against one trial of the scenario's compiled loop, along x_r(theta) of (3.45)."""
    from ricl.ocp.plant import planar_arm
    from ricl.ocp.trajectory import quadratic_reference
    from ricl.verify.parts import arm_trial

    theta = np.array([0.3, 0.25])

    def gap(dt: float) -> float:
        cfg = scenarios.get("ch3-ke110").resolve([f"dt={dt}"])
        st = arm_trial.setup(cfg)
        own = arm_trial.ArmTrial(st).run(theta).signals["x"]
        home = np.asarray(st.arm.fk(st.q0)).ravel()
        imp = cfg["impedance"]
        c = controllers.make("adaptive-impedance", arm=st.arm, x_home=home, psi_hat0_scale=cfg["psi_hat0_scale"],
                             **{k: imp[k] for k in ("M_D", "C_D", "G_D", "K", "Gamma_psi")})
        s = ca.SX.sym("s")
        x_r = ca.Function("x_r", [s], [quadratic_reference(theta, st.x_start, st.x_end, s)])
        plant = planar_arm(st.arm, st.q0, st.environment, home, dt)
        worst = 0.0
        for k in range(own.shape[0] - 1):
            m = plant.measure()
            worst = max(worst, float(np.abs(m["x"] - home - own[k]).max()))
            ref = np.asarray(x_r(min(k * dt / st.duration, 1.0))).ravel()
            plant.apply(c.step(k * dt, m["q"], m["qd"], m["f"], ref, dt), dt)
        return worst
    _first_order(gap)


@pytest.mark.parametrize("learner", ["algorithm1", "quadratic-model"])
def test_the_reference_adaptation_object_learns_what_the_chapter3_scenario_learns(learner):
    """reference-adaptation (Algorithm 1, or one of ricl's learners) made by ricl.make with the scenario's theta0,
    budget and trust radius, run on the scenario's own trial (theta -> V of one closed-loop run of the arm), asks
    for the same thetas and gets the same costs as ch3-ke110's learner: the same law, so equal to the last bit."""
    from ricl.verify.parts import arm_trial

    sc = scenarios.get("ch3-ke110")
    cfg = sc.resolve([f"learner={learner}", "compare=[]", "ground_truth.grid=2", "trials=4", "learner_radius=0.2"])
    own = sc.run(cfg).primary
    trial = arm_trial.ArmTrial(arm_trial.setup(cfg))
    obj = controllers.make("reference-adaptation", learner=learner, theta0=cfg["theta0"], trials=own.runs,
                           radius=0.2)
    mine = obj.run(trial.cost)
    assert len(mine.thetas) == len(own.result.thetas) > 2
    np.testing.assert_array_equal(np.array(mine.thetas), np.array(own.result.thetas))
    np.testing.assert_array_equal(mine.V, own.result.V)
