"""The verdicts concern the objects users import: each controller of ``ricl.make`` (the last test holds the list
to the specs), driven through a plant of :mod:`ricl.ocp.plant` in a user's loop (measure, ``step``,
hold the command for dt), follows the scenario's own closed loop.

The two loops differ by the scheme, not by the law: the user's loop holds each command over its period (zero-order
hold) and differentiates z_c by a backward difference, where the scenario integrates the continuous loop; both
are first-order errors in dt, whose constant grows with how fast the command moves (Kanayama's unbounded law on
ch4-tracking-kanayama reaches 6.8 rad/s: 0.4 m apart at 1 ms, 0.06 m at 0.125 ms).  So the test asks for no
number picked to pass: the gap must halve (to within 0.4-0.6) at each of two halvings of dt, which two
implementations of the same law do and two different laws do not (their gap tends to a constant: blf-kinematic
with L2 1 % off gave ratios 0.97 and 0.99).  The learner of chapter 2 is second order (its integrals are exact for
the held force): its gap must quarter.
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


def _first_order(gap, dts=(1e-3, 5e-4, 2.5e-4), order: int = 1) -> None:
    """The gap halves with dt (``order`` 2: quarters): each ratio g(dt/2) / g(dt) within 0.8-1.2 of 2^-order."""
    g = [gap(dt) for dt in dts]
    ratios = [b / a for a, b in zip(g[:-1], g[1:], strict=True)]
    assert all(0.8 < r * 2**order < 1.2 for r in ratios), (g, ratios)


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
    """adaptive-impedance (3.25)-(3.35) on the 2-link arm (3.1) in the 110 N/m field of ch3-ke110 (plant.serial_arm,
    the measured force fed back) against one trial of the scenario's compiled loop, along x_r(theta) of (3.45)."""
    from ricl.ocp.plant import serial_arm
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
        plant = serial_arm(st.arm, st.q0, st.environment, home, dt)
        worst = 0.0
        for k in range(own.shape[0] - 1):
            m = plant.measure()
            worst = max(worst, float(np.abs(m["x"] - home - own[k]).max()))
            ref = np.asarray(x_r(min(k * dt / st.duration, 1.0))).ravel()
            plant.apply(c.step(k * dt, m["q"], m["qd"], m["f"], ref, dt), dt)
        return worst
    _first_order(gap)


def test_the_impedance_adaptation_object_learns_what_ch2_mds_learns():
    """impedance-adaptation (Steps 1-3 of 2.3.1) in a user's loop on the interaction system (2.5) (plant.linear of
    the scenario's A, B from its xi(0)), the prescribed force held over each period, learns the gain ch2-mds learns
    from its continuous run.  The object's interval integrals (2.13) are trapezoidal in xi with the force held,
    exact to O(dt^2), and the scenario's are integrated with the loop (its K within 4e-7 of K* at 1 ms), so the
    gap in K quarters with dt (measured 2.5e-4, 6.2e-5, 1.6e-5 from 1 ms; Q 1 % off in the object: 6.1e-3 at each)."""
    from ricl.ocp.plant import linear

    sc = scenarios.get("ch2-mds")

    def gap(dt: float) -> float:
        r = sc.run(sc.resolve([f"adp.dt={dt}"]))
        pr, st = r.problem, r.settings
        obj = controllers.make("impedance-adaptation", Q=pr.Q, R=pr.R, K0=r.K0, explore_time=r.explore_time,
                               interval=st.interval, exploration_scale=st.exploration_scale)
        plant, f, k = linear(pr.A, pr.B, pr.xi0, dt), np.zeros(pr.q), 0
        while obj.learning:
            f = obj.step(k * dt, plant.measure()["x"], f)
            plant.apply(f, dt)
            k += 1
        return float(np.linalg.norm(obj.K - r.result.K))
    _first_order(gap, order=2)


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


def test_the_slotine_li_object_on_the_arm_follows_ch2_mds_arm():
    """slotine-li (2.3.1) on the chapter-2 arm (plant.serial_arm) against the exploration phase of ch2-mds-arm, fed
    the scenario's desired joint trajectory q_d, q_d', q_d'' (the outer impedance loop's, sampled as a user's loop
    receives it).  The scenario compensates the measured contact force (tau = tau_0 + J'f), so its arm moves as in
    free space under the law's tau_0: the user's arm is the free arm.  The sampled loop needs dt <= 0.5 ms with these
    gains (SlotineLiController's docstring), and the gap is first order below ~0.1 ms (ratios 0.36, 0.43 from
    0.25 ms; 0.43, 0.47 from 0.125 ms), so the halvings start there.  Gamma 10 % off in the object: 0.97, 1.03."""
    from ricl.ocp.plant import serial_arm

    sc = scenarios.get("ch2-mds-arm")

    def gap(dt: float) -> float:
        cfg = sc.resolve([f"adp.dt={dt}", "horizon=3"])
        tr = sc.run(cfg).explore
        sig, inner = tr.signals, cfg["inner"]
        c = controllers.make("slotine-li", arm=cfg["arm"], **inner)
        plant = serial_arm(c.arm, cfg["q0"], None, np.zeros(2), dt)
        worst = 0.0
        for k in range(tr.t.size - 1):
            m = plant.measure()
            worst = max(worst, float(np.abs(m["q"] - tr.x[k, :2]).max()))
            plant.apply(c.step(tr.t[k], m["q"], m["qd"], sig["q_d"][k], sig["qd_d"][k], sig["qdd_d"][k], dt), dt)
        return worst
    _first_order(gap, (1.25e-4, 6.25e-5, 3.125e-5))


def test_the_redundant_impedance_object_on_the_urdf_arm_follows_ch3_7dof():
    """redundant-impedance on the shipped 7-joint arm in ch3-7dof's radial field (plant.serial_arm, the measured
    force fed back) against the scenario's continuous loop at its theta, along x_r(theta) of (3.45) in 3-D (ratios
    0.49, 0.50; Gamma_psi 10 % off in the object: 0.97, 0.99)."""
    from ricl.ocp.force_field import RadialField
    from ricl.ocp.plant import serial_arm
    from ricl.ocp.trajectory import quadratic_reference
    from ricl.verify.scenarios import urdf_arm

    sc = scenarios.get("ch3-7dof")

    def gap(dt: float) -> float:
        cfg = sc.resolve([f"dt={dt}", "trials=0", "horizon=1.0"])
        own = sc.run(cfg).trace.signals["x"]
        arm, imp, fe = urdf_arm.arm_of(cfg), cfg["impedance"], cfg["field"]
        home = np.asarray(arm.fk(np.asarray(cfg["q0"], float))).ravel()
        c = controllers.make("redundant-impedance", arm=arm, q0=cfg["q0"], x_home=home,
                             psi_hat0_scale=cfg["psi_hat0_scale"], **imp)
        s = ca.SX.sym("s")
        x_f = np.asarray(cfg["task"]["end"], float)
        x_r = ca.Function("x_r", [s], [quadratic_reference(np.asarray(cfg["theta"], float), np.zeros(3), x_f, s)])
        plant = serial_arm(arm, cfg["q0"], RadialField(fe["center"], fe["radius"], fe["stiffness"]), home, dt)
        worst = 0.0
        for k in range(own.shape[0] - 1):
            m = plant.measure()
            worst = max(worst, float(np.abs(m["x"] - home - own[k]).max()))
            ref = np.asarray(x_r(min(k * dt / cfg["task"]["duration"], 1.0))).ravel()
            plant.apply(c.step(k * dt, m["q"], m["qd"], m["f"], ref, dt), dt)
        return worst
    _first_order(gap)


#: the test of this module that holds each spec's object to its scenario; the safety filters are the objects their
#: scenarios call (cbf-keepout's loop and cbf-arm construct ``UnicycleSafetyFilter`` and ``ArmWorkspaceFilter``)
COVERED = {
    "kanayama": test_a_kinematic_controller_object_follows_its_scenario,
    "saturated-kinematic": test_a_kinematic_controller_object_follows_its_scenario,
    "blf-kinematic": test_a_kinematic_controller_object_follows_its_scenario,
    "robust-dynamic": test_the_chapter4_controller_objects_on_the_dynamic_robot_follow_the_social_scenario,
    "neural-dynamic": test_the_neural_controller_object_follows_ch5_sim,
    "adaptive-impedance": test_the_adaptive_impedance_object_on_the_arm_follows_the_chapter3_trial,
    "slotine-li": test_the_slotine_li_object_on_the_arm_follows_ch2_mds_arm,
    "redundant-impedance": test_the_redundant_impedance_object_on_the_urdf_arm_follows_ch3_7dof,
    "impedance-adaptation": test_the_impedance_adaptation_object_learns_what_ch2_mds_learns,
    "reference-adaptation": test_the_reference_adaptation_object_learns_what_the_chapter3_scenario_learns,
    "cbf-unicycle": None,
    "cbf-arm": None,
}


def test_every_controller_of_the_factory_is_held_to_its_scenario():
    from ricl.controllers.specs import SPECS

    assert sorted(COVERED) == sorted(SPECS), "a controller without a test here: add one, or say why it needs none"
    import importlib

    for name, module in (("cbf-unicycle", "ricl.verify.parts.filter_loop"),
                         ("cbf-arm", "ricl.verify.scenarios.cbf_arm")):
        assert SPECS[name].cls in vars(importlib.import_module(module)), name   # the filter's class runs there
