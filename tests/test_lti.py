"""A user's own LTI plant: python-control systems and [system] tables through lqr, adp and check.

Reference values come from python-control's own ``control.lqr`` (an independent CARE solver's call)."""

import json
import subprocess
import sys

import control
import numpy as np
import pytest

import ricl
from ricl.controllers.adp import AdpSettings
from ricl.ocp.errors import InputError
from ricl.ocp.lti import LinearPlant
from ricl.verify import gain_check
from ricl.verify.adp_world import adapt

#: a DC motor, x = [speed, current], u = voltage (open-loop stable)
MOTOR = control.ss([[-10.0, 1.0], [-0.02, -2.0]], [[0.0], [2.0]], [[1.0, 0.0]], 0.0)
#: a cart-pole linearised about the upright (unstable): x = [position, angle, velocity, angular rate]
CART_POLE = control.ss([[0, 0, 1, 0], [0, 0, 0, 1], [0, -0.98, 0, 0], [0, 21.56, 0, 0]],
                       [[0], [0], [1.0], [-2.0]], np.eye(4), np.zeros((4, 1)))
MOTOR_TOML = """[system]
A = [[-10.0, 1.0], [-0.02, -2.0]]
B = [[0.0], [2.0]]
C = [[1.0, 0.0]]
[weights]
Q = [[1.0, 0.0], [0.0, 0.1]]
R = 1.0
"""


def _rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(np.asarray(b)))


@pytest.mark.parametrize("sys_, Q, R", [(MOTOR, np.diag([1.0, 0.1]), 1.0), (CART_POLE, np.eye(4), 0.1),
                                        (control.tf([1.0], [1.0, 3.0, 2.0]), np.eye(2), 1.0)])
def test_lqr_of_a_control_system_matches_control_lqr(sys_, Q, R):
    """A TransferFunction is converted by control.ss (control.lqr itself takes state space only)."""
    ss = control.ss(sys_)
    K_ref, S_ref, _ = control.lqr(ss, Q, R)
    E_ref = np.linalg.eigvals(ss.A - ss.B @ K_ref)   # control's own E is single precision when slycot gives it
    sol = ricl.lqr(sys_, Q, R)
    K, S, E = sol                                           # unpacks as control.lqr's result
    assert _rel(K, K_ref) < 1e-9 and _rel(S, S_ref) < 1e-9
    assert np.allclose(np.sort_complex(E), np.sort_complex(E_ref), rtol=1e-9)
    assert sol.residual < 1e-12 and sol.crosscheck["kleinman"] < 1e-9


def test_importing_ricl_and_solving_with_arrays_does_not_import_control():
    code = ("import sys, numpy as np, ricl, ricl.ocp.lti\n"
            "ricl.lqr(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))\n"
            "assert 'control' not in sys.modules, 'python-control was imported'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("args, field", [
    ((control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, dt=0.1), 1.0, 1.0), "sys"),     # discrete time
    ((MOTOR, 1.0), "sys"),                                                         # a weight missing
    ((np.eye(2), np.zeros((2, 1)), np.eye(2)), "A"),                               # three matrices
    ((MOTOR, -np.eye(2), 1.0), "Q"),                                               # Q not PSD
    (([[1.0]], [[0.0]], [[1.0]], [[1.0]]), "A, B"),                                # not stabilisable
])
def test_bad_lqr_calls_are_refused_by_name(args, field):
    with pytest.raises(InputError, match=field):
        ricl.lqr(*args)


def test_adp_learns_the_lqr_gain_of_an_unstable_plant_from_data():
    """The cart-pole is unstable: from a stabilising K0 (the LQR gain of other weights), model-free policy
    iteration (2.12)-(2.14) reaches control.lqr's gain; the learner never sees A or B."""
    K0 = np.asarray(control.lqr(CART_POLE, 10 * np.eye(4), 1.0)[0])
    plant = LinearPlant.from_control(CART_POLE, np.eye(4), 0.1, x0=[0.0, 0.05, 0.0, 0.0])
    _, res, _ = adapt(plant, AdpSettings(K0=K0, interval=0.05))
    assert res.converged and _rel(res.K, control.lqr(CART_POLE, np.eye(4), 0.1)[0]) < 1e-6, res.warnings


def test_an_unstable_plant_without_K0_is_refused_by_name():
    with pytest.raises(InputError, match="adp.K0"):
        adapt(LinearPlant.from_control(CART_POLE, np.eye(4), 0.1), AdpSettings())


def _ricl(*args, text=MOTOR_TOML, tmp_path=None):
    f = tmp_path / "plant.toml"
    f.write_text(text)
    return subprocess.run([sys.executable, "-m", "ricl", *args[:1], str(f), *args[1:]], capture_output=True,
                          text=True)


def test_cli_lqr_and_adp_on_a_system_table(tmp_path):
    K_ref = np.asarray(control.lqr(MOTOR, np.diag([1.0, 0.1]), 1.0)[0])
    r = _ricl("lqr", "--json", tmp_path=tmp_path)
    out = json.loads(r.stdout)
    assert r.returncode == 0 and _rel(out["K"], K_ref) < 1e-9 and "impedance" not in out
    r = _ricl("adp", "--json", tmp_path=tmp_path)
    out = json.loads(r.stdout)
    assert r.returncode == 0 and out["converged"] and out["error"] < 1e-6 and "impedance" not in out
    assert _rel(out["K_lqr"], K_ref) < 1e-9


@pytest.mark.parametrize("text, field", [
    (MOTOR_TOML.replace("B = [[0.0], [2.0]]", "B = [[0.0, 1.0, 2.0]]"), "system.B"),
    (MOTOR_TOML.replace("R = 1.0", "R = -1.0"), "weights.R"),
    (MOTOR_TOML.replace("[system]", "[environment]\nkind = \"damping-stiffness\"\n[system]"), "environment"),
    (MOTOR_TOML.replace("A = [[-10.0, 1.0], [-0.02, -2.0]]\n", ""), "system.A"),
    (MOTOR_TOML.replace("-10.0", "nan"), "system.A"),
    ("[system]\nA = [[1.0]]\nB = [[0.0]]\n", "system.A, system.B"),              # not stabilisable
    ("[system]\nA = [[1.0, 0.0], [0.0, -1.0]]\nB = [[1.0], [1.0]]\n[weights]\nQ = [[0.0, 0.0], [0.0, 1.0]]\n",
     "Q"),                                                                      # (Q, A) not detectable
])
def test_cli_refuses_a_bad_system_by_name(tmp_path, text, field):
    r = _ricl("lqr", text=text, tmp_path=tmp_path)
    assert r.returncode == 2 and field in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("gains, holds, field", [
    ({}, True, None),                                   # K0 = 0: the motor is open-loop stable
    ({"K0": [[0.0, -10.0]]}, False, None),              # destabilising
    ({"K0": [[0.0, 1.0, 2.0]]}, None, "gains.K0"),      # wrong shape
])
def test_check_of_K0_and_the_excitation_for_a_system(gains, holds, field):
    doc = {"controller": "impedance-adaptation", "gains": gains,
           "system": {"A": [[-10.0, 1.0], [-0.02, -2.0]], "B": [[0.0], [2.0]]}, "weights": {"Q": 1.0, "R": 1.0}}
    if field:
        with pytest.raises(InputError, match=field):
            gain_check.check(doc)
        return
    out = gain_check.check(doc)
    assert out["holds"] is holds and {c["id"] for c in out["conditions"]} == {"K0-stabilising", "rank-intervals"}


def test_check_of_an_unstable_system_needs_a_K0():
    doc = {"controller": "impedance-adaptation", "system": {"A": [[0.0, 1.0], [2.0, 0.0]], "B": [[0.0], [1.0]]}}
    with pytest.raises(InputError, match="gains.K0"):
        gain_check.check(doc)


def test_scalar_weights_stand_for_multiples_of_the_identity():
    K_ref = np.asarray(control.lqr(CART_POLE, 2.0 * np.eye(4), 0.5 * np.eye(1))[0])
    assert _rel(ricl.lqr(CART_POLE, 2.0, 0.5).K, K_ref) < 1e-9
