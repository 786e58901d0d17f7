"""A user's controller in a scenario: ``Scenario.run(cfg, controller=obj)`` and ``ricl verify NAME --controller
module:factory`` run it in the scenario's plant and reference and judge it by the same claims; the claims about
the thesis's law fail their precondition, saying so."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import ricl
from ricl.ocp.errors import InputError
from ricl.verify import scenarios
from ricl.verify.parts import mobile


class Straight:
    """Drives straight ahead, whatever the reference: through the zone of ch5-kobuki."""

    name = "straight"

    def step(self, t, pose, p_r, z_r, dt=1e-3):
        return np.array([0.3, 0.0])


def _verdicts(controller, sets=("horizon=10",)):
    sc = scenarios.get("ch5-kobuki")
    return {v.id: v for v in sc.claims(sc.run(sc.resolve(list(sets)), controller=controller))}


def test_the_users_controller_is_judged_by_the_claims_that_concern_it():
    v = _verdicts(Straight())
    assert v["ricl.robot-keepout"].verdict == "violated" and "straight" in v["ricl.robot-keepout"].detail
    assert v["ch5.velocity-limits"].verdict == "holds" and v["ch5.velocity-limits"].kind == "ricl"
    law = [c for c in v.values() if c.id.startswith("ch5.") and c.id != "ch5.velocity-limits"]
    assert law and all(c.verdict == "precondition-failed" and "thesis's law" in c.detail for c in law)


def test_the_factorys_own_law_as_a_users_controller_keeps_out_like_the_scenario():
    """The thesis's law, made by the factory and run as a user's controller, keeps the robot out as the scenario's
    own run does (their margins agree to the zero-order hold's first order in dt: within 1 mm here)."""
    sc = scenarios.get("ch5-kobuki")
    cfg = sc.resolve(["horizon=10"])
    own = {v.id: v for v in sc.claims(sc.run(cfg))}["ricl.robot-keepout"]
    g = cfg["gains"]
    user = ricl.make("blf-kinematic", humans=mobile.humans_of(cfg), L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                     v_max=cfg["v_max"], omega_max=cfg["omega_max"])
    mine = _verdicts(user)["ricl.robot-keepout"]
    assert mine.verdict == own.verdict == "holds"
    assert abs(mine.margin - own.margin) < 1e-3


def test_a_scenario_of_its_own_law_refuses_a_controller_by_name():
    with pytest.raises(InputError) as e:
        scenarios.get("ch2-mds").run(None, controller=Straight())
    assert e.value.field == "controller" and "ch5-kobuki" in e.value.message
    with pytest.raises(InputError) as e:
        scenarios.get("ch5-kobuki").run(None, controller=object())
    assert e.value.field == "controller" and "step" in e.value.message


def test_ricl_verify_runs_a_controller_from_the_current_folder(tmp_path):
    (tmp_path / "mine.py").write_text(
        "import numpy as np\n\n\ndef make(parameters):\n    v = parameters['v_max'] / 2\n\n"
        "    class C:\n        def step(self, t, pose, p_r, z_r, dt=1e-3):\n            return np.array([v, 0.0])\n"
        "    return C()\n\n\ndef broken():\n    class B:\n        def step(self, *a):\n"
        "            raise ValueError('boom')\n    return B()\n")

    def run(*args):
        return subprocess.run([sys.executable, "-m", "ricl", "verify", "ch5-kobuki", "--set", "horizon=5", *args],
                              capture_output=True, text=True, cwd=tmp_path)

    r = run("--controller", "mine:make", "--json")
    assert r.returncode in (0, 1), r.stderr
    import json

    out = json.loads(r.stdout)
    assert out["controller"] == "mine:make"
    assert {c["id"]: c["verdict"] for c in out["claims"]}["ch5.theorem4-bound"] == "precondition-failed"
    for bad, field in (("nope:make", "cannot import"), ("mine:absent", "has no"), ("mine", "MODULE:FACTORY"),
                       ("mine:broken", "raised ValueError: boom")):
        r = run("--controller", bad)
        assert r.returncode == 2 and field in r.stderr and "Traceback" not in r.stderr, (bad, r.stderr)


class TowardTheHuman:
    """Drives at the first human of ch4-keepout-a1, whatever the reference."""

    name = "toward-the-human"

    def __init__(self, target):
        self.target = np.asarray(target, float)

    def step(self, t, pose, p_r, z_r, dt=1e-3):
        d = self.target - pose[:2]
        heading = np.arctan2(d[1], d[0]) - pose[2]
        return np.array([0.25, 2.0 * np.arctan2(np.sin(heading), np.cos(heading))])


@pytest.mark.parametrize("inner", ["dynamic", "perfect"])
def test_a_users_controller_runs_in_the_social_scenarios(inner):
    """ch4-keepout-a1 with a user's kinematic controller: the social reference planned as in the scenario, the
    user's z_c through the scenario's robust dynamic law on ricl's model (4.9) (or held, inner = perfect); the
    keep-out claims judge the user's robot, the law's claims fail their precondition.  The factory's own
    saturated law as the user's controller keeps out as the scenario's run does (to the zero-order hold's first
    order in dt: 3e-7 m with the dynamic inner loop, 8e-7 m with the perfect one)."""
    from ricl.verify.parts import tracking

    sc = scenarios.get("ch4-keepout-a1")
    cfg = sc.resolve(["horizon=10", f"inner={inner}"])
    human = cfg["humans"][0]["center"]

    def verdicts(controller=None):
        return {v.id: v for v in sc.claims(sc.run(cfg, controller=controller))}

    toward = verdicts(TowardTheHuman(human))
    assert toward["ch4.robot-keepout"].verdict == "violated"
    assert "toward-the-human" in toward["ch4.robot-keepout"].detail
    assert toward["ch4.reference-keepout"].verdict == "holds"   # the reference does not depend on the robot
    law = [v for v in toward.values() if v.id.startswith(("ch4.gains", "ch4.auxiliary"))]
    assert law and all(v.verdict == "precondition-failed" and "thesis's law" in v.detail for v in law)
    own, mine = verdicts()["ch4.robot-keepout"], verdicts(tracking.controllers_of(cfg)[0])["ch4.robot-keepout"]
    assert mine.verdict == own.verdict == "holds"
    assert abs(mine.margin - own.margin) < 1e-3


@pytest.mark.parametrize("inner", ["dynamic", "perfect"])
def test_a_users_controller_tracks_in_ch4_tracking(inner):
    """ch4-tracking with a user's kinematic controller: Theorem 2's claims about the law fail their precondition,
    the tracking error's convergence becomes ricl's target for the user's robot, and the factory's own saturated
    law as the user's controller converges as the scenario's run does; a controller that ignores the reference
    does not."""
    from ricl.verify.parts import tracking

    sc = scenarios.get("ch4-tracking")
    cfg = sc.resolve(["horizon=20", f"inner={inner}", "region.samples=64", "region.searches=1"])

    def verdicts(controller=None):
        return {v.id: v for v in sc.claims(sc.run(cfg, controller=controller))}

    own, mine, straight = verdicts(), verdicts(tracking.controllers_of(cfg)[0]), verdicts(Straight())
    for claim in ("ch4.theorem2-bound", "ch4.theorem2-region", "ch4.gains-4.33"):
        assert mine[claim].verdict == "precondition-failed" and "thesis's law" in mine[claim].detail
    conv = "ch4.theorem2-convergence"
    assert own[conv].kind == "thesis" and mine[conv].kind == straight[conv].kind == "ricl"
    assert mine[conv].verdict == own[conv].verdict and abs(mine[conv].margin - own[conv].margin) < 1e-3
    assert straight[conv].verdict == "violated"


@pytest.mark.parametrize("name", ["mj-ch4-lumibot", "mj-ch5-kobuki"])
def test_a_users_controller_runs_on_mujoco(name):
    """On the MuJoCo scenarios a user's controller drives the MuJoCo base and then ricl's model (reset between):
    the factory's own law as the user's controller gives the scenario's own numbers for the claims that do not
    concern the law, and an object without reset() is refused by name."""
    pytest.importorskip("mujoco")
    from ricl.verify.parts import barrier_loop, tracking

    sc = scenarios.get(name)
    cfg = sc.resolve(["horizon=3"])
    with pytest.raises(InputError) as e:
        sc.run(cfg, controller=Straight())
    assert e.value.field == "controller" and "reset()" in e.value.message
    mine = (tracking.controllers_of(cfg)[0] if name == "mj-ch4-lumibot" else
            barrier_loop.controller_of(cfg, mobile.humans_of(cfg)))
    own, user = ({v.id: v for v in sc.claims(sc.run(cfg, controller=c))} for c in (None, mine))
    judged = [k for k, v in user.items() if v.verdict != "precondition-failed"]
    assert judged and any(v.verdict == "precondition-failed" for v in user.values())
    for k in judged:
        assert user[k].verdict == own[k].verdict and user[k].margin == pytest.approx(own[k].margin, abs=1e-9), k


def test_a_users_arm_controller_runs_the_chapter3_trials():
    """ch3-ke110 with a user's arm controller: every trial runs the object on ricl's arm model (reset between
    trials), the learners and the ground truth over the measured costs; Theorem 1's claims about the law fail their
    precondition, Lemma 1 and the gap judge the learning on the user's trials.  The factory's own law as the user's
    controller learns nearly what the scenario learns (theta 4.9e-4 m apart: the zero-order hold and the trapezoidal
    V of the robot's loop against the compiled continuous one).  That is plumbing, not equivalence: the learned theta
    hardly depends on the controller (K 10 % off: 8.3e-4 m); the trials themselves are held to the scenario's in
    tests/test_user_objects.py.  identified-model, whose model is the thesis's loop, is not run and the summary says
    why; an object without reset() is refused."""
    from ricl.verify.parts import arm_trial

    sc = scenarios.get("ch3-ke110")
    cfg = sc.resolve(["trials=3", "compare=['identified-model']", "ground_truth.grid=2", "task.duration=1.0"])
    with pytest.raises(InputError) as e:
        sc.run(cfg, controller=Straight())
    assert e.value.field == "controller" and "reset" in e.value.message
    factorys = arm_trial.ArmTrial(arm_trial.setup(cfg)).controller()
    with pytest.raises(InputError) as e:
        sc.run(sc.resolve(["learner=identified-model"]), controller=factorys)
    assert e.value.field == "learner"
    own, mine = sc.run(cfg), sc.run(cfg, controller=factorys)
    np.testing.assert_allclose(mine.primary.result.theta, own.primary.result.theta, atol=2e-3)
    assert "identified-model" in sc.summary(mine)["learners_not_run"]
    v = {c.id: c for c in sc.claims(mine)}
    assert all(v[k].verdict == "precondition-failed" and "thesis's law" in v[k].detail
               for k in v if k.startswith("ch3.theorem1"))
    assert v["ch3.lemma1"].verdict == {c.id: c for c in sc.claims(own)}["ch3.lemma1"].verdict


def test_a_users_arm_controller_runs_on_the_mujoco_bench():
    """mj-ch3-experiment with a user's arm controller: Algorithm 1 over its trials on MuJoCo and on ricl's model
    (PlantTrial), identified-model left out and said so; the factory's own law as the user's controller gives the
    scenario's MuJoCo learning exactly (the same object class, reset where the scenario makes a fresh one)."""
    pytest.importorskip("mujoco")
    from ricl.verify.parts import arm_trial

    sc = scenarios.get("mj-ch3-experiment")
    cfg = sc.resolve(["trials=3", "compare=['identified-model']", "task.duration=2.0"])
    st = arm_trial.setup({k: cfg[k] for k in arm_trial.TRIAL_SCHEMA})
    own, mine = sc.run(cfg), sc.run(cfg, controller=arm_trial.ArmTrial(st).controller())
    np.testing.assert_array_equal(mine.learning.V, own.learning.V)
    assert "identified-model" in mine.skipped and mine.controller
    assert {v.id: v.verdict for v in sc.claims(mine)}["mj-ch3.lemma1"] == \
        {v.id: v.verdict for v in sc.claims(own)}["mj-ch3.lemma1"]


class Push:
    """A dynamic controller that pushes forward with a constant force, whatever the command."""

    name = "push"

    def step(self, t, pose, z, z_c, zc_dot, dt=1e-3):
        return np.array([5.0, 0.0])


def test_a_users_dynamic_controller_runs_in_ch5_sim():
    """ch5-sim with a user's dynamic controller (step(t, pose, z, z_c, zc_dot, dt) -> tau) fed by the scenario's
    barrier-Lyapunov kinematic law: the velocity limits of Theorem 5 become ricl's target for it, the neural law's
    claims fail their precondition.  The factory's own neural law as the user's controller (z_c' by backward
    difference against the scenario's exact one, command_filter = 0) keeps the verdicts, the velocity margin within
    0.01 (measured 3.5e-3 over 10 s); a constant push breaks the limit."""
    from ricl.verify.scenarios import ch5_dynamic

    sc = scenarios.get("ch5-sim")
    cfg = sc.resolve(["horizon=5", "command_filter=0.0"])

    def verdicts(controller=None):
        return {v.id: v for v in sc.claims(sc.run(cfg, controller=controller))}

    own, mine, push = verdicts(), verdicts(ch5_dynamic.controllers_of(cfg, [])[1]), verdicts(Push())
    vel = "ch5.theorem5-velocity"
    assert own[vel].kind == "thesis" and mine[vel].kind == push[vel].kind == "ricl"
    assert mine[vel].verdict == own[vel].verdict == "holds" and abs(mine[vel].margin - own[vel].margin) < 0.01
    assert push[vel].verdict == "violated"
    for claim in ("ch5.theorem5-region", "ch5.theorem5-V3"):
        assert mine[claim].verdict == "precondition-failed" and "thesis's law" in mine[claim].detail
