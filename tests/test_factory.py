"""controllers.make: every controller and filter, its step() against closed forms or the scenario
loops it was taken from, and parameter errors named."""

import casadi as ca
import numpy as np
import pytest

from ricl import controllers
from ricl.controllers.specs import SPECS
from ricl.ocp.errors import InputError
from ricl.ocp.proxemics import Human

NEEDS = {"blf-kinematic": {"humans": [Human.make([1.0, -0.3], radius=0.4)]},
         "cbf-unicycle": {"humans": [Human.make([1.0, -0.3], radius=0.4)]},
         "impedance-adaptation": {"Q": np.eye(3), "R": np.eye(1), "K0": [[-1.0, -1.0, 1.0]]}}


@pytest.mark.parametrize("name", controllers.available())
def test_every_controller_is_made_from_its_documented_defaults(name):
    c = controllers.make(name, **NEEDS.get(name, {}))
    assert hasattr(c, "step") or hasattr(c, "run")
    assert type(c).__doc__ and "Parameters" in type(c).__doc__ or "Parameters:" in type(c).__doc__
    with pytest.raises(InputError) as e:
        controllers.make(name, no_such_gain=1.0)
    assert e.value.field == f"{name}.no_such_gain"


def test_a_missing_required_parameter_is_named():
    with pytest.raises(InputError) as e:
        controllers.make("blf-kinematic")
    assert e.value.field == "blf-kinematic.humans"


BAD = [float("nan"), "abc", [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]]


@pytest.mark.parametrize("name,param", [(n, p) for n in controllers.available()
                                        for p in controllers.factory.parameters(n)])
def test_every_parameter_refuses_nan_text_and_a_3x2_matrix_by_name(name, param):
    """No TypeError, AttributeError or silent acceptance: an InputError whose message names the parameter."""
    for bad in BAD:
        with pytest.raises(InputError) as e:
            controllers.make(name, **{**NEEDS.get(name, {}), param: bad})
        assert param in e.value.field or param in e.value.message, (bad, str(e.value))


#: step()'s measured inputs after t, with their lengths, from each controller's spec (the README table's too)
STEP_INPUTS = {n: {i.name: i.size for i in s.inputs} for n, s in SPECS.items() if s.inputs}
#: a regular posture of each arm (the 7-joint arm's elbow and wrist bent)
GOOD_Q = {2: np.array([0.3, 1.2]), 7: np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])}


def _good(sizes: dict) -> dict:
    return {a: (GOOD_Q[k] if a == "q" else np.full(k, 0.1)) for a, k in sizes.items()}


@pytest.mark.parametrize("name,arg", [(n, a) for n, args in STEP_INPUTS.items() for a in args])
def test_step_refuses_a_wrong_length_or_nan_input_by_name(name, arg):
    sizes = STEP_INPUTS[name]
    good = _good(sizes)
    controllers.make(name, **NEEDS.get(name, {})).step(0.0, **good)
    for bad in (np.full(sizes[arg] + 1, 0.1), np.full(sizes[arg], np.nan), "abc"):
        with pytest.raises(InputError) as e:
            controllers.make(name, **NEEDS.get(name, {})).step(0.0, **{**good, arg: bad})
        assert e.value.field == arg, str(e.value)


@pytest.mark.parametrize("name", list(STEP_INPUTS))
def test_step_takes_lists_and_float_arrays_alike(name):
    """Float arrays of the right sizes are checked in one pass (validate.step_arguments); lists, one by one: the
    same commands and states over a few steps, and an infinite entry of an array is refused by name."""
    good = _good(STEP_INPUTS[name])
    a, b = (controllers.make(name, **NEEDS.get(name, {})) for _ in range(2))
    for k in range(3):
        out_a = a.step(1e-3 * k, **good)
        out_b = b.step(1e-3 * k, **{n: v.tolist() for n, v in good.items()})
        assert np.array_equal(out_a, out_b)
    arg = list(good)[-1]
    with pytest.raises(InputError) as e:
        a.step(0.003, **{**good, arg: np.r_[good[arg][:-1], np.inf]})
    assert e.value.field == arg


@pytest.mark.parametrize("name", list(STEP_INPUTS))
def test_step_refuses_a_bad_clock_by_name(name):
    """t must be a finite number; dt, where step() integrates over it, finite and > 0."""
    import inspect

    good = _good(STEP_INPUTS[name])
    c = controllers.make(name, **NEEDS.get(name, {}))
    uses_dt = "dt" in inspect.signature(c.step).parameters and name != "impedance-adaptation"   # (its dt is unused)
    for kwargs, field in [({"t": float("nan")}, "t"), ({"t": "abc"}, "t")] + \
            ([({"t": 0.0, "dt": 0.0}, "dt"), ({"t": 0.0, "dt": float("nan")}, "dt")] if uses_dt else []):
        with pytest.raises(InputError) as e:
            controllers.make(name, **NEEDS.get(name, {})).step(**kwargs, **good)
        assert e.value.field == field, str(e.value)


def test_impedance_adaptation_needs_increasing_times():
    c = controllers.make("impedance-adaptation", **NEEDS["impedance-adaptation"])
    c.step(0.0, np.full(3, 0.1), [0.0])
    with pytest.raises(InputError, match="must increase"):
        c.step(0.0, np.full(3, 0.1), [0.0])


def test_kanayama_step_is_the_closed_form(rng):
    c = controllers.make("kanayama", k_x=10.0, k_y=64.0, k_theta=16.0)
    for _ in range(5):
        p, p_r, z_r = rng.normal(size=3), rng.normal(size=3), rng.normal(size=2)
        th = p[2]
        ex = np.cos(th) * (p_r[0] - p[0]) + np.sin(th) * (p_r[1] - p[1])
        ey = -np.sin(th) * (p_r[0] - p[0]) + np.cos(th) * (p_r[1] - p[1])
        eth = p_r[2] - p[2]
        expected = [z_r[0] * np.cos(eth) + 10 * ex, z_r[1] + z_r[0] * (64 * ey + 16 * np.sin(eth))]
        np.testing.assert_allclose(c.step(0.0, p, p_r, z_r), expected, rtol=1e-12, atol=1e-12)


def _reference(speed):
    from ricl.ocp.unicycle import sine_reference

    t = ca.SX.sym("t")
    return ca.Function("ref", [t], list(sine_reference(t, speed, 0.0)))


def _unicycle_rk4(pose, z, dt):
    def f(p):
        return np.array([z[0] * np.cos(p[2]), z[0] * np.sin(p[2]), z[1]])
    k1 = f(pose)
    k2 = f(pose + dt / 2 * k1)
    k3 = f(pose + dt / 2 * k2)
    return pose + dt / 6 * (k1 + 2 * k2 + 2 * k3 + f(pose + dt * k3))


def test_blf_controller_in_a_loop_reproduces_the_ch5_kobuki_scenario():
    # same law, same dt; the loop holds the command over each step (the scenario integrates it
    # continuously), so the two differ at O(dt): measured 5e-5 m after 5 s
    from ricl.verify import scenarios

    sc = scenarios.get("ch5-kobuki")
    end = sc.run(sc.resolve(["horizon=5"])).trace.x[-1, :3]
    c = controllers.make("blf-kinematic", humans=[Human.make([1.0, -0.3], radius=0.4)])
    ref, pose, dt = _reference(0.2), np.zeros(3), 1e-3
    for k in range(5000):
        p_r, z_r = (np.asarray(v).ravel() for v in ref(k * dt))
        pose = _unicycle_rk4(pose, c.step(k * dt, pose, p_r, z_r, dt), dt)
    assert np.abs(pose - end).max() < 5e-4


def test_saturated_controller_respects_its_limits_and_runs_eta():
    c = controllers.make("saturated-kinematic", v_max=0.35, omega_max=0.3)
    z = c.step(0.0, np.zeros(3), [5.0, -3.0, 2.0], [1.0, 1.0])
    assert abs(z[0]) < 0.35 and abs(z[1]) < 0.3
    c.eta = np.array([0.1, 0.0, 0.0])                     # outside the dead zone chi = 0.02
    c.step(0.0, np.zeros(3), [0.1, 0.0, 0.0], [0.1, 0.0], dt=1e-3)
    assert c.eta[0] < 0.1                                 # (4.27): eta' = -L1 eta - ... decays


def test_robust_dynamic_with_zero_estimate_is_proportional():
    # psi_hat = 0: tau = -K e_z exactly (4.39)
    c = controllers.make("robust-dynamic", K=15.0)
    tau = c.step(0.0, [0.0, 0.0, 0.3], [0.1, 0.05], [0.12, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(tau, -15.0 * (np.array([0.1, 0.05]) - [0.12, 0.0]), rtol=1e-12)
    assert np.all(c.psi_hat > 0)                          # (4.40) grows psi_hat while e_z != 0


def test_neural_controller_refuses_a_velocity_outside_its_barrier():
    c = controllers.make("neural-dynamic", nodes=10)
    assert np.all(np.isfinite(c.step(0.0, [0.0, 0.0, 0.0], [0.05, 0.0], [0.06, 0.0], [0.0, 0.0])))
    with pytest.raises(InputError) as e:
        c.step(0.0, [0.0, 0.0, 0.0], [0.2, 0.0], [0.06, 0.0], [0.0, 0.0])
    assert e.value.field == "z"


def test_adaptive_impedance_in_a_loop_reproduces_the_chapter3_trial():
    # free space (K_E = 0), the thesis's reference x_r(theta) of (3.45): the controller in a
    # user loop (command held over each step) and the compiled chapter-3 trial agree to O(dt)
    from ricl.ocp.trajectory import quadratic_reference
    from ricl.verify.parts import arm_trial
    from ricl.verify.parts.arm_trial import ArmTrial
    from ricl.verify.scenarios import ch3

    cfg = {**ch3.SCHEMA, "field": {**ch3.SCHEMA["field"], "stiffness": 0.0}}
    trial = ArmTrial(arm_trial.setup(cfg))
    theta = np.array([0.3, 0.25])
    end = trial.run(theta).signals["x"][2000]
    st = trial.setup
    arm = st.arm
    home = np.asarray(arm.fk(st.q0)).ravel()
    c = controllers.make("adaptive-impedance", x_home=home)
    s = ca.SX.sym("s")
    xr = ca.Function("xr", [s], [quadratic_reference(theta, st.x_start, st.x_end, s)])
    q, qd, dt = st.q0.copy(), np.zeros(2), st.dt
    fd = arm.forward_dynamics
    for k in range(2000):
        tau = c.step(k * dt, q, qd, [0.0, 0.0], np.asarray(xr(min(k * dt / st.duration, 1.0))).ravel(), dt)

        def f(x, tau=tau):
            return np.concatenate([x[2:], np.asarray(fd(x[:2], x[2:], tau, [0.0, 0.0], arm.psi)).ravel()])
        x = np.concatenate([q, qd])
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + f(x + dt * k3))
        q, qd = x[:2], x[2:]
    assert np.abs(np.asarray(arm.fk(q)).ravel() - home - end).max() < 1e-3


def test_parameters_lists_defaults_and_refuses_unknown_names():
    assert controllers.factory.parameters("kanayama") == {"k_x": 10.0, "k_y": 64.0, "k_theta": 16.0}
    with pytest.raises(InputError):
        controllers.factory.parameters("pid")


@pytest.mark.parametrize("name", __import__("ricl").controllers.available())
def test_every_factory_class_documents_its_parameters(name, numpydoc_entries):
    """numpydoc: a Parameters section in which every constructor parameter has its own entry ("name : ..." or
    "a, b : ..." at the start of a line)."""
    import importlib
    import inspect

    from ricl.controllers import factory

    module, cls = factory.SPECS[name].module, factory.SPECS[name].cls
    C = getattr(importlib.import_module(module), cls)
    entries = numpydoc_entries(inspect.getdoc(C) or "")
    assert entries is not None, f"{cls}: no numpydoc Parameters section"
    params = [p for p in inspect.signature(C.__init__).parameters if p not in ("self", "kwargs")]
    assert not set(params) - entries, f"{cls}: no entry for {sorted(set(params) - entries)}"


def test_every_controller_has_a_spec_with_step_inputs_and_scenarios_that_judge_it():
    """A controller is its law module and one row of controllers/specs.py: the row names its class, its step's
    inputs (or none, for the trial-based learner), the scenarios whose claims judge it (each claim of which has a
    fault: tests/test_faults.py) and, where ricl check --region searches one, its theorem."""
    import inspect

    from ricl.verify import gain_check, scenarios

    assert controllers.available() == sorted(SPECS)
    for name, spec in SPECS.items():
        c = controllers.make(name, **NEEDS.get(name, {}))
        step = getattr(c, "step", None)
        if spec.inputs:
            params = list(inspect.signature(step).parameters)
            assert params[1:1 + len(spec.inputs)] == [i.name for i in spec.inputs], (name, params)
            assert ("dt" in params) == spec.dt or name == "kanayama" or name == "impedance-adaptation", name
        else:
            assert hasattr(c, "run"), name
        assert spec.scenarios and set(spec.scenarios) <= set(scenarios.names()), name
    assert {n for n, s in SPECS.items() if s.region} == set(gain_check.REGIONS)


def test_the_readme_table_of_controllers_is_the_specs():
    from pathlib import Path

    from ricl.controllers.specs import readme_table

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert "\n".join(readme_table()) in readme


@pytest.mark.parametrize("name", [n for n, s in SPECS.items() if s.inputs and s.dt and n != "impedance-adaptation"])
def test_every_stateful_controller_steps_through_one_wrapper_and_resets(name):
    """The controllers that integrate a state step through ricl.controllers.discrete.DiscreteLaw: ``state`` is
    what a step advances, ``reset()`` puts back the first one, and the same inputs then give the same command."""
    from ricl.controllers.discrete import DiscreteLaw

    c = controllers.make(name, **NEEDS.get(name, {}))
    assert isinstance(c, DiscreteLaw)
    good = _good(STEP_INPUTS[name])
    start = c.state.copy()
    first = c.step(0.0, **good)
    for k in range(1, 4):
        c.step(1e-3 * k, **good)
    c.reset()
    assert np.array_equal(c.state, start) and np.array_equal(c.step(0.0, **good), first)
