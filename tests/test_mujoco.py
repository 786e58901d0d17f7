"""The MuJoCo plants (ocp/mujoco_plants.py) and the MuJoCo experiment scenarios: the base follows velocity
commands as a differential drive does (its sensors read in the right frames), the factory's controller drives
MuJoCo and ricl's model through the same loop, ch5-kobuki's claims evaluate on the MuJoCo trace, and without
MuJoCo the scenario is refused in one line."""

import json
import sys

import numpy as np
import pytest

from ricl.ocp import mujoco_plants
from ricl.ocp.errors import InputError
from ricl.verify import scenarios
from ricl.verify.cli import main
from ricl.verify.parts import mobile, tracking
from ricl.verify.scenarios import ch5_kinematic

pytest.importorskip("mujoco")


def test_the_base_follows_a_velocity_command_on_its_heading():
    base = mujoco_plants.DifferentialDrive([1.0, -0.5, 0.7])
    for _ in range(1000):
        base.apply([0.2, 0.0], 1e-3)
    m = base.measure()
    assert abs(m["z"][0] - 0.2) < 2e-3 and abs(m["z"][1]) < 1e-6           # servo lag and rolling: < 1 %
    heading = np.arctan2(m["pose"][1] + 0.5, m["pose"][0] - 1.0)
    # it moved along its heading, to what MuJoCo's soft contacts give off the axes (0.9 mrad here; 0 at theta = 0)
    assert abs(heading - 0.7) < 5e-3 and abs(m["pose"][2] - 0.7) < 5e-3
    assert 0.15 < np.hypot(m["pose"][0] - 1.0, m["pose"][1] + 0.5) < 0.2     # 1 s at 0.2 m/s, less the lag
    assert np.abs(m["slip"]).max() < 1e-3


def test_the_heading_is_continuous_through_a_turn():
    base = mujoco_plants.DifferentialDrive([0.0, 0.0, 3.0])
    thetas = []
    for _ in range(800):
        base.apply([0.0, 1.0], 1e-3)
        thetas.append(base.measure()["pose"][2])
    assert np.all(np.diff(thetas) > -1e-9) and thetas[-1] > np.pi            # past pi without a jump to -pi


@pytest.mark.parametrize("params, field", [({"mass": -1.0}, "kobuki.mass"), ({"tyres": 1.0}, "kobuki.tyres"),
                                           ({"wheel_base": 0.5}, "kobuki.wheel_base")])
def test_bad_base_parameters_are_refused_by_name(params, field):
    with pytest.raises(InputError, match=field):
        mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0], params)


@pytest.fixture(scope="module")
def kobuki_run():
    sc = scenarios.get("mj-ch5-kobuki")
    return sc, sc.run(sc.resolve(["horizon=3"]))


def test_the_factorys_controller_drives_both_plants_and_the_claims_run(kobuki_run):
    sc, r = kobuki_run
    verdicts = {v.id: v.verdict for v in sc.claims(r)}
    assert {"ch5.theorem4-barrier", "ch5.velocity-limits", "ricl.robot-keepout"} <= set(verdicts)
    assert verdicts["ch5.theorem4-barrier"] == "holds" and verdicts["ch5.velocity-limits"] == "holds"
    s = sc.summary(r)
    g = s["gap"]
    assert 0 < g["rms_position_gap"] < 0.05 and g["max_wheel_slip"] > 0          # close, but not the same plant
    assert np.abs(ch5_kinematic.inner_loop_error(r.model)).max() == 0                  # ricl's model: z = z_c exactly
    assert np.abs(ch5_kinematic.inner_loop_error(r.trace)).max() > 1e-3                # MuJoCo's servos lag
    np.testing.assert_allclose(r.trace.signals["z_c"][:-1], r.trace.u, atol=1e-12)   # the loop's law, re-evaluated


def test_without_mujoco_the_scenario_is_refused_in_one_line(monkeypatch, capsys):
    monkeypatch.setattr(mujoco_plants, "available", lambda: False)
    assert main(["simulate", "mj-ch5-kobuki", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ricl: error: mujoco: ") and "pip install 'mujoco>=3.1'" in err and err.count("\n") == 1


def test_a_removed_mujoco_is_not_available(monkeypatch):
    """``pip uninstall mujoco`` leaves a bare ``mujoco`` folder that imports as an empty namespace (seen with
    mujoco 4.2's companion distributions): that is no MuJoCo, nor is a blocked import."""
    import types

    assert mujoco_plants.available()
    monkeypatch.setitem(sys.modules, "mujoco", types.ModuleType("mujoco"))
    assert not mujoco_plants.available()
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert not mujoco_plants.available()


def test_without_mujoco_the_report_runs_the_rest_and_says_how_to_run_the_others(monkeypatch, tmp_path, capsys):
    """A missing package never throws finished work away: the report is written, exit 0, and names each scenario
    it could not run with the command that enables it (installed ricl, and a clone); --strict exits 1 for it."""
    monkeypatch.setattr(mujoco_plants, "available", lambda: False)
    out = tmp_path / "report"
    assert main(["report", "--only", "ch2-ds-plausible,mj-ch5-kobuki", "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "[1/2] ch2-ds-plausible:" in err and "[2/2] mj-ch5-kobuki: not run: mujoco:" in err
    index = json.loads((out / "report.json").read_text())
    assert [e["name"] for e in index["scenarios"]] == ["ch2-ds-plausible"]
    (skipped,) = index["not_run"]
    assert skipped["name"] == "mj-ch5-kobuki" and skipped["commands"] == ["pip install 'mujoco>=3.1'", "pip install ."]
    md, html = (out / "index.md").read_text(), (out / "index.html").read_text()
    assert "could not run" in md and "`mj-ch5-kobuki`: mujoco: " in md and "pip install 'mujoco>=3.1'" in md
    assert "could not run" in html and "<code>mj-ch5-kobuki</code>: mujoco: " in html and "mujoco&gt;=3.1" in html
    assert not (out / "mj-ch5-kobuki").exists() and (out / "ch2-ds-plausible" / "claims.json").exists()
    assert main(["report", "--only", "ch2-ds-plausible,mj-ch5-kobuki", "--out", str(out), "--workers", "1",
                 "--strict"]) == 1


def test_a_timestep_that_does_not_divide_dt_is_refused(capsys):
    assert main(["simulate", "mj-ch5-kobuki", "--set", "kobuki.timestep=0.0003", "--json"]) == 2
    assert capsys.readouterr().err.startswith("ricl: error: kobuki.timestep")


def test_the_scenario_lists_the_mujoco_parameters(capsys):
    assert main(["scenarios", "mj-ch5-kobuki", "--json"]) == 0
    assert "kobuki" in json.loads(capsys.readouterr().out)


def test_the_torque_driven_base_has_the_chapters_mass_and_inertia():
    """tau = [1 N, 0] accelerates the 2 kg base at 0.5 m/s^2 and tau = [0, 0.1 N m] turns I0 = 0.5 kg m^2 at
    0.2 rad/s^2, to the wheels' own inertia (the wheel torques 0.01 and 0.022 N m stay below traction)."""
    base = mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0], actuation="torque")
    for _ in range(500):
        base.apply([1.0, 0.0], 1e-3)
    assert abs(base.measure()["z"][0] - 0.25) < 0.25 * 0.01
    spin = mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0], actuation="torque")
    for _ in range(1000):
        spin.apply([0.0, 0.1], 1e-3)
    assert abs(spin.measure()["z"][1] - 0.2) < 0.2 * 0.01


def test_the_motors_torque_speed_line_bounds_the_speed():
    """Full torque forward on a floor that does not slip: the rim speed approaches the no-load speed, never
    beyond (35 rad/s x 0.02 m = 0.7 m/s)."""
    base = mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0], {"friction": 5.0}, actuation="torque")
    speeds = []
    for _ in range(3000):
        base.apply([100.0, 0.0], 1e-3)
        speeds.append(base.measure()["z"][0])
    assert 0.6 < max(speeds) <= 0.7


def test_the_humans_are_bodies_the_base_does_not_touch():
    base = mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0], actuation="torque", humans=[0.45, 1.2])
    base.move_humans([[0.1, 0.0], [3.0, 0.5]])        # one right over the robot: no contact, no push
    for _ in range(200):
        base.apply([0.0, 0.0], 1e-3)
    np.testing.assert_allclose(base.data.mocap_pos[:, :2], [[0.1, 0.0], [3.0, 0.5]])
    assert np.abs(base.measure()["pose"][:2]).max() < 1e-6


def test_mj_ch4_runs_the_keepout_claims_on_the_mujoco_pose():
    sc = scenarios.get("mj-ch4-lumibot")
    r = sc.run(sc.resolve(["horizon=2"]))
    verdicts = {v.id: v for v in sc.claims(r)}
    assert {"ch4.robot-keepout", "ch4.reference-keepout", "ch4.velocity-limits"} <= set(verdicts)
    assert all(verdicts[c].verdict == "holds" for c in ("ch4.robot-keepout", "ch4.velocity-limits"))
    g = sc.summary(r)["gap"]
    assert g["rms_position_gap"] > 0 and "max_wheel_slip" in g and g["torque_limit"] == 0.5
    assert type(tracking.controllers_of(r.cfg)[1]).__name__ == "RobustDynamicController"     # the factory's


def test_the_arm_bench_is_the_table_3_2_arm_and_its_sensor_reads_the_surfaces_push():
    """The tip starts where ricl's model puts it; pushing +x with 5 N through J'F, the tip stops 5 mm into the
    1000 N/m surface and the sensor reads the surface's force on the tip, -5 N along x."""
    import mujoco

    from ricl.ocp.arm import TABLE_3_2, TwoLinkArm

    arm, q0 = TwoLinkArm(TABLE_3_2), np.array([0.63, -1.26])
    x0 = np.asarray(arm.fk(q0), float).ravel()
    bench = mujoco_plants.PlanarArm(TABLE_3_2, q0, x0[0] + 0.015, 1000.0, {"force_noise": 0.0})
    np.testing.assert_allclose(bench.measure()["x"], x0, atol=1e-12)
    M = np.zeros((3, 3))
    mujoco.mj_fullM(bench.model, bench.data, M)
    M_ricl = np.asarray(arm.joint_model(q0, np.zeros(2), arm.psi)[0])
    assert np.abs(M[:2, :2] - M_ricl).max() < 1e-3 * np.abs(M_ricl).max()     # the sensor's 0.1 g at the tip
    for _ in range(3000):
        m = bench.measure()
        bench.apply(np.asarray(arm.jacobian(m["q"])).T @ [5.0, 0.0] - 2.0 * m["qd"], 1e-3)
    m = bench.measure()
    assert abs(m["x"][0] - x0[0] - 0.020) < 2e-4 and abs(m["f"][0] + 5.0) < 1e-3 and abs(m["f"][1]) < 1e-3


def test_mj_ch3_learns_theta_as_ricls_model_does():
    sc = scenarios.get("mj-ch3-experiment")
    r = sc.run(sc.resolve(["task.duration=5", "trials=3"]))
    assert {v.id: v.verdict for v in sc.claims(r)} == {"mj-ch3.lemma1": "holds", "mj-ch3.identified-model": "holds"}
    s = sc.summary(r)
    g = s["gap"]
    assert g["rms_position_gap"] < 1e-3 and g["rms_force_gap"] < 0.5                # same task, another plant
    assert abs(g["V_at_theta_mujoco"] / g["V_model_at_theta_mujoco"] - 1) < 0.05
    assert s["runs"] == 4 and abs(s["theta"][0] - s["theta_model"][0]) < 1e-3
    im = s["learners"]["identified-model"]                  # ricl's learner, through the sensor's noise
    assert im["runs"] == 15 and abs(im["theta"][0] - im["theta_model"][0]) < 0.01


@pytest.mark.parametrize("model", [False, True])
def test_a_theta_whose_reference_leaves_the_controllers_range_is_a_failed_trial(model):
    """A learner's theta that makes the reference x_r non-finite or beyond the controller's range is that trial's
    failure (V NaN, as a run that diverges), not a refusal of the configuration (found by the simulate property at
    5000 examples: mj-ch3-experiment with mujoco.force_noise = 110 stopped on 'x_r: contains NaN')."""
    from ricl.verify.parts import arm_trial
    from ricl.verify.scenarios.mj_ch3 import FIELDS, MujocoTrial
    from ricl.verify.schema import parse

    sc = scenarios.get("mj-ch3-experiment")
    cfg = parse(sc.resolve(["task.duration=0.2"]), FIELDS)
    st = arm_trial.setup({k: cfg[k] for k in arm_trial.TRIAL_SCHEMA})
    trial = MujocoTrial(cfg, st, model=model)
    assert np.isnan(trial([1e300])) and np.isnan(trial([np.nan]))
    assert np.isfinite(trial(cfg["theta0"]))


def _mj_trial(overrides=()):
    from ricl.verify.parts import arm_trial
    from ricl.verify.scenarios.mj_ch3 import FIELDS, MujocoTrial
    from ricl.verify.schema import parse

    cfg = parse(scenarios.get("mj-ch3-experiment").resolve(["task.duration=0.5", *overrides]), FIELDS)
    return MujocoTrial(cfg, arm_trial.setup({k: cfg[k] for k in arm_trial.TRIAL_SCHEMA})), cfg


@pytest.mark.parametrize("overrides, cut", [((), None), ((), 200), (("mujoco.force_noise=0",), None)])
def test_the_native_arm_loop_gives_the_python_loops_samples_bit_for_bit(overrides, cut, monkeypatch):
    """ricl.ocp.mujoco_loop runs the periods in C with the same operations in the same order as the Python loop
    (the plant's measure, the controller's step and checks, apply): every sample equal, also where it stops at a
    reference the controller refuses (``cut``: x_r NaN from that period) and hands the period back."""
    from ricl.ocp import mujoco_loop

    trial, cfg = _mj_trial(overrides)
    if cut is not None:
        paths = trial._paths

        def cut_paths(T, theta):
            X_r, X_t = (np.array(v, float) for v in paths(T, theta))
            X_r[:, cut:] = np.nan
            return X_r, X_t
        trial._paths = cut_paths
    theta = np.asarray(cfg["theta0"], float)
    calls = []
    native = mujoco_loop.arm_trial
    monkeypatch.setattr(mujoco_loop, "arm_trial", lambda *a: calls.append(native(*a)) or calls[-1])
    a = trial._samples(theta)
    monkeypatch.setattr(mujoco_loop, "arm_trial", lambda *a: None)
    b = trial._samples(theta)
    assert calls == [trial.n + 1 if cut is None else cut]                   # it ran, and stopped where refused
    for key, value in a.items():
        assert np.array_equal(value, b[key], equal_nan=True), key
    assert (cut is None) == np.isfinite(a["V"])


@pytest.mark.parametrize("controller", ["blf", "kanayama"])
def test_the_native_base_loop_gives_the_python_loops_trace_bit_for_bit(controller, monkeypatch):
    """velocity_loop.drive on the MuJoCo base runs its periods in C (ricl.ocp.mujoco_loop.base_velocity) with the
    Python loop's operations: the trace and every measurement equal; a reference the controller refuses mid-run
    (NaN from period 300) stops the C loop there and the Python loop refuses it with the same message."""
    import casadi as ca

    from ricl.ocp import mujoco_loop
    from ricl.verify.parts import barrier_loop, mobile
    from ricl.verify.parts.velocity_loop import drive

    cfg = scenarios.get("mj-ch5-kobuki").resolve(["horizon=1.0", f"controller={controller}"])
    humans = mobile.humans_of(cfg)
    t = ca.SX.sym("t")
    good = ca.vertcat(*mobile.configured_reference(cfg, t))
    cut = ca.Function("cut", [t], [ca.if_else(t < 0.2995, good, np.nan * ca.DM.ones(5))])
    good = ca.Function("reference", [t], [good])
    native = mujoco_loop.base_velocity
    calls = []

    def runs(reference, with_native: bool):
        monkeypatch.setattr(mujoco_loop, "base_velocity",
                            (lambda *a: calls.append(native(*a)) or calls[-1]) if with_native else (lambda *a: None))
        base = mujoco_plants.DifferentialDrive(cfg["initial_pose"], dict(cfg["kobuki"]))
        return drive(base, barrier_loop.controller_of(cfg, humans), reference, 1000, float(cfg["dt"]))

    (a, ma, _), (b, mb, _) = runs(good, True), runs(good, False)
    assert calls == [1001]
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert ma.keys() == mb.keys() and all(np.array_equal(ma[k], mb[k]) for k in ma)
    errors = []
    for with_native in (True, False):
        with pytest.raises(InputError) as exc:
            runs(cut, with_native)
        errors.append(str(exc.value))
    assert calls[-1] == 300 and errors[0] == errors[1] and "reference" in errors[0]


def test_the_native_torque_base_loop_gives_the_python_loops_trace_bit_for_bit(monkeypatch):
    """torque_loop.drive on the MuJoCo torque-driven base (mj-ch4-lumibot: the human a moving body, two controllers,
    the motors' torque-speed lines every MuJoCo step) in C (ricl.ocp.mujoco_loop.base_torque): the same trace, its
    commands and every measurement, bit for bit."""
    from ricl.ocp import mujoco_loop
    from ricl.verify.parts import social, social_loop, torque_loop, tracking

    sc = scenarios.get("mj-ch4-lumibot")
    cfg = sc.run(sc.resolve(["horizon=2.0", "humans.0.velocity=[0.05, 0.02]"])).cfg
    humans = mobile.humans_of(cfg)
    dt = float(cfg["dt"])
    n = int(round(2.0 / dt))
    ref0 = social.initial_reference(cfg, humans)
    pose = ref0[[0, 1, 4]] if cfg["initial_pose"] is None else np.asarray(cfg["initial_pose"], float)
    reference, targets = social_loop.social_targets(cfg, humans, pose, n, dt)
    rb = cfg["robot"]
    params = {**dict(cfg["lumibot"]), "mass": rb["m0"], "yaw_inertia": rb["I0"], "wheel_base": rb["l"],
              "wheel_radius": rb["r"]}
    native = mujoco_loop.base_torque
    calls = []

    def run(with_native: bool):
        monkeypatch.setattr(mujoco_loop, "base_torque",
                            (lambda *a: calls.append(native(*a)) or calls[-1]) if with_native else (lambda *a: None))
        base = mujoco_plants.DifferentialDrive(pose, params, actuation="torque", humans=[h.radius for h in humans])
        return (*torque_loop.drive(base, *tracking.controllers_of(cfg), reference, targets, humans, dt)[:2],
                base.data.mocap_pos.copy())

    (a, ma, ha), (b, mb, hb) = run(True), run(False)
    assert calls == [n + 1] and np.array_equal(ha, hb)                      # the human's body where it walked
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u) and np.array_equal(a.signals["z_c"], b.signals["z_c"])
    assert ma.keys() == mb.keys() and all(np.array_equal(ma[k], mb[k]) for k in ma)


def test_the_native_base_loop_unwraps_the_heading_through_pi_as_python_does(monkeypatch):
    """A base turning through theta = pi: the C loop's heading unwrap (Python's float remainder, whose sign is the
    divisor's, unlike fmod's) gives the Python loop's poses bit for bit."""
    import casadi as ca

    from ricl import controllers
    from ricl.ocp import mujoco_loop
    from ricl.verify.parts.velocity_loop import drive

    t = ca.SX.sym("t")
    w, radius, theta0 = 0.4, 0.5, 3.0                      # a circle whose heading starts at 3.0 rad and grows
    ref = ca.Function("turn", [t], [ca.vertcat(radius * ca.cos(theta0 - np.pi / 2 + w * t),
                                               radius * ca.sin(theta0 - np.pi / 2 + w * t), theta0 + w * t,
                                               w * radius, w)])
    start = np.array(ref(0.0).full().ravel()[:3])
    native = mujoco_loop.base_velocity
    calls = []

    def run(with_native: bool):
        monkeypatch.setattr(mujoco_loop, "base_velocity",
                            (lambda *a: calls.append(native(*a)) or calls[-1]) if with_native else (lambda *a: None))
        return drive(mujoco_plants.DifferentialDrive(start, {}), controllers.make("kanayama"), ref, 3000, 1e-3)[0]

    a, b = run(True), run(False)
    assert calls == [3001] and a.x[-1, 2] > np.pi + 0.5                   # it ran, and the heading crossed pi
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)


def test_mujocos_warnings_are_said_not_written_into_the_working_directory(tmp_path, monkeypatch):
    """An unstable step ("Nan, Inf or huge value in QVEL") is said once as a ricl warning, and no MUJOCO_LOG.TXT
    appears in the working directory (MuJoCo's default writes one there); a handler the process had is kept."""
    import subprocess
    import sys

    code = """
import warnings, mujoco
from ricl.ocp import mujoco_plants
base = mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0])
base.data.qvel[:] = 1e300
with warnings.catch_warnings(record=True) as said:
    warnings.simplefilter("always")
    base.apply([0.1, 0.0], 0.01)
print(sum("ricl: MuJoCo: Nan, Inf or huge value" in str(w.message) for w in said))
mine = lambda message: None
mujoco.set_mju_user_warning(mine)
mujoco_plants.DifferentialDrive([0.0, 0.0, 0.0])
print(mujoco.get_mju_user_warning() is mine)
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1", "True"], r.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
