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

SHORT = ["horizon=0.4", "task.duration=0.4"]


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
