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
        scenarios.get("ch4-tracking").run(None, controller=Straight())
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
