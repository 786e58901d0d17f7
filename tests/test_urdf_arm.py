"""Chapter 3 on a URDF arm (verify/scenarios/urdf_arm.py): ch3-7dof's Theorem-1 claims hold on a short run,
the factory's controller gives the scenario's torque, the CLI takes the user's own URDF file, base and tip,
and bad arm settings exit 2 naming the key."""

import json
import shutil

import numpy as np
import pytest

from ricl.controllers import make
from ricl.ocp.errors import InputError
from ricl.ocp.urdf import shipped
from ricl.verify import scenarios
from ricl.verify.cli import main

SHORT = ["horizon=0.4", "task.duration=0.4", "trials=0"]


@pytest.fixture(scope="module")
def short_run():
    sc = scenarios.get("ch3-7dof")
    return sc, sc.run(sc.resolve(SHORT))


def test_theorem1_claims_hold_on_the_7_joint_arm(short_run):
    sc, r = short_run
    verdicts = {v.id: v for v in sc.claims(r)}
    assert {"ch3-urdf.theorem1-W", "ch3-urdf.theorem1-identity", "ch3-urdf.theorem1-L2",
            "ch3-urdf.theorem1-bounded"} == set(verdicts)
    assert all(v.verdict == "holds" for v in verdicts.values()), [v.detail for v in verdicts.values()]
    s = r.trace.signals
    assert s["W"][-1] < s["W"][0]                                        # the loop moved
    assert np.abs(s["x"][0]).max() < 1e-12                                # positions relative to the start


def test_the_factorys_controller_gives_the_scenarios_torque(short_run):
    _, r = short_run
    cfg = r.cfg
    imp = cfg["impedance"]
    c = make("redundant-impedance", M_D=imp["M_D"], C_D=imp["C_D"], G_D=imp["G_D"], K_q=imp["K_q"],
             Gamma_psi=imp["Gamma_psi"], posture=imp["posture"], q0=cfg["q0"], psi_hat0_scale=cfg["psi_hat0_scale"])
    n, s = r.arm.n, r.trace.signals
    tau = c.step(0.0, r.trace.x[0, :n], r.trace.x[0, n:2 * n], s["f"][0], s["x_r"][0])
    np.testing.assert_allclose(tau, s["tau"][0], rtol=1e-12, atol=1e-12)
    assert c.psi_hat.shape == (r.arm.psi.size,)


def test_a_2_joint_chain_is_refused_by_name():
    with pytest.raises(InputError, match="arm: the chain has 2 moving joint"):
        make("redundant-impedance", arm="table_3_1")


def test_the_cli_runs_a_users_urdf_file_with_base_and_tip(tmp_path, capsys):
    own = tmp_path / "my_arm.urdf"
    shutil.copy(shipped("ricl_7dof"), own)
    sets = [f"arm.urdf={own}", "arm.base=base", "arm.tip=link6", "q0=[0.0, 0.6, 0.0, -1.2, 0.0, 0.8]",
            "horizon=0.1", "task.duration=0.1", "field.stiffness=300"]
    assert main(["verify", "ch3-7dof", *sum((["--set", s] for s in sets), []), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {c["id"] for c in out["claims"]} >= {"ch3-urdf.theorem1-W"}
    assert all(c["verdict"] == "holds" for c in out["claims"])
    assert main(["simulate", "ch3-7dof", *sum((["--set", s] for s in sets), []), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["joints"] == 6


@pytest.mark.parametrize("setting, field", [
    ("arm.urdf=/no/such/arm.urdf", "arm.urdf"),
    ("arm.tip=nowhere", "arm.tip"),
    ("q0=[0.0, 0.1]", "q0"),
    ("arm.urdf=table_3_1", "arm.urdf"),            # 2 joints: the 3-D task needs 3
    ("field.center=[0.0, 0.1]", "field.center"),
    ("workspace.upper=[-0.2, 0.35, 0.03]", "workspace"),
])
def test_bad_arm_settings_exit_2_naming_the_key(setting, field, capsys):
    extra = ["--set", "filter.enabled=true"] if field == "workspace" else []
    assert main(["simulate", "ch3-7dof", "--set", setting, "--set", "horizon=0.01", *extra, "--json"]) == 2
    err = capsys.readouterr()
    assert err.out == "" and err.err.startswith(f"ricl: error: {field}"), err.err


def test_the_gain_check_fails_a_chain_too_short_for_the_task_and_an_underdamped_target():
    from ricl.verify.gain_check import check

    ok = check({"controller": "redundant-impedance", "gains": {"q0": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]}})
    assert ok["holds"] and {c["id"] for c in ok["conditions"]} >= {"task-rank", "factorisation"}
    short = check({"controller": "redundant-impedance", "gains": {"tip": "link2", "q0": [0.0, 0.6]}})
    assert not short["holds"] and [c["id"] for c in short["conditions"] if not c["holds"]] == ["task-rank"]
    soft = check({"controller": "redundant-impedance", "gains": {"C_D": 1.0, "q0": [0.0, 0.6, 0.0, -1.2, 0.0, 0.8,
                                                                                    0.0]}})
    assert [c["id"] for c in soft["conditions"] if not c["holds"]] == ["factorisation"]


def test_a_model_based_learner_lowers_the_cost_on_the_urdf_arm(capsys):
    sets = ["learner=cobyqa", "trials=2", "horizon=0.5", "task.duration=0.5"]
    assert main(["simulate", "ch3-7dof", *sum((["--set", s] for s in sets), []), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["learner"] == "cobyqa" and out["trial_runs"] == 15 and out["V"][-1] < out["V"][0]
    assert abs(out["V_run"] - out["V"][-1]) <= 1e-12 * out["V"][0]     # the run shown is the learned theta's


@pytest.mark.parametrize("sets", [["trials=1"], ["trials=2", "filter.enabled=true"]])
def test_learning_settings_that_cannot_run_exit_2_naming_trials(sets, capsys):
    assert main(["simulate", "ch3-7dof", *sum((["--set", s] for s in sets), []), "--set", "horizon=0.01",
                 "--json"]) == 2
    assert capsys.readouterr().err.startswith("ricl: error: trials")


def test_slotine_li_tracks_a_joint_trajectory_on_the_7_joint_arm():
    """2.3.1's inner loop on the URDF arm, in a user's loop: the controller's step() and the plant's
    forward dynamics (RK4 with the torque held, 1 ms); the tracking error falls from 0.1 rad.  K_D is 50 diag(M(q0))
    [N m s/rad]: one rate (50/s) for joints whose inertias span 1.8e-3 to 2.5 kg m^2."""
    from ricl.ocp.urdf import SerialArm

    q_home = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])
    seven = SerialArm(shipped("ricl_7dof"))
    K_D = 50 * np.diag(np.diag(np.asarray(seven.joint_model(q_home, np.zeros(7), seven.psi)[0])))
    c = make("slotine-li", arm=seven, Lambda_q=10.0, K_D=K_D, Gamma=5.0)
    arm = c.arm
    q, qd, dt = q_home + 0.1, np.zeros(7), 1e-3

    def acc(q, qd, tau):
        return np.asarray(arm.forward_dynamics(q, qd, tau, np.zeros(3), arm.psi), float).ravel()

    errors = []
    for k in range(400):
        t = k * dt
        q_d = q_home + 0.05 * np.sin(2 * t)
        qd_d, qdd_d = 0.1 * np.cos(2 * t) * np.ones(7), -0.2 * np.sin(2 * t) * np.ones(7)
        tau = c.step(t, q, qd, q_d, qd_d, qdd_d, dt)
        k1 = (qd, acc(q, qd, tau))
        k2 = (qd + dt / 2 * k1[1], acc(q + dt / 2 * k1[0], qd + dt / 2 * k1[1], tau))
        k3 = (qd + dt / 2 * k2[1], acc(q + dt / 2 * k2[0], qd + dt / 2 * k2[1], tau))
        k4 = (qd + dt * k3[1], acc(q + dt * k3[0], qd + dt * k3[1], tau))
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        errors.append(np.abs(q - q_d).max())
    assert np.isfinite(errors).all() and errors[-1] < 0.2 * errors[0], errors[::50]   # 0.1 -> 0.013 rad here
    assert c.psi_hat.shape == (seven.psi.size,)


@pytest.mark.parametrize("setting, field", [("task.end=[0.0, 2.0, 0.0]", "task.end"),
                                            ("theta=[0.0, 3.0, 0.1]", "theta")])
def test_an_unreachable_task_is_refused_before_the_run(setting, field, capsys):
    """A task end or reference beyond the ball the tip can reach (the sum of the links after the first joint) is
    refused as a precondition, naming the key (the run used to diverge and advise a smaller dt)."""
    assert main(["verify", "ch3-7dof", "--set", setting, "--set", "trials=0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ricl: error: {field}") and "beyond its reach" in err


def test_the_reach_bounds_every_sampled_tip_position():
    from ricl.ocp.urdf import load

    arm = load("ricl_7dof")
    center, radius = arm.reach
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (7, 2000))
    x = np.asarray(arm.fk.map(2000)(q), float)
    assert np.linalg.norm(x - center[:, None], axis=0).max() <= radius


def test_a_singular_posture_is_refused_before_the_run(monkeypatch, capsys):
    """q0 where J has rank < 3 (the law's J+ does not exist) is refused by name before anything runs; planted here
    by the rank function's answer, the condition being ricl check's task-rank."""
    from ricl.controllers import redundant_impedance as ri

    monkeypatch.setattr(ri, "task_singular_values", lambda arm, q0: np.array([1.0, 0.5, 0.0]))
    assert main(["verify", "ch3-7dof", "--set", "trials=0"]) == 2
    assert capsys.readouterr().err.startswith("ricl: error: q0: the tip's Jacobian there has singular values")
