"""Chapter 4 (tracking part): robot model, Kanayama error, the rho of (4.33), controllers."""

import numpy as np
import pytest

from ricl.controllers.kinematic import rho_condition
from ricl.ocp.unicycle import RobotParameters, Unicycle
from ricl.verify import config
from ricl.verify.claims import evaluate
from ricl.verify.parts import mobile
from ricl.verify.properties import unicycle as unicycle_properties
from ricl.verify.scenarios import ch4


def test_reduced_model_of_section_5_5():
    u = Unicycle()
    M1, C1, G1, F1, B1, _ = (np.asarray(v) for v in u.reduced([0.3, -0.2, 0.7], [0.1, 0.2]))
    np.testing.assert_allclose(M1, np.diag([2.0, 0.5]), atol=1e-15)      # H'MH = diag(m0, I0)
    np.testing.assert_allclose(C1, 0.0, atol=1e-15)
    np.testing.assert_allclose(B1, [[50.0, 50.0], [2.25, -2.25]], atol=1e-12)  # H'B = [[1, 1], [l/2, -l/2]] / r


def test_friction_reduces_to_body_velocities():
    u = Unicycle(RobotParameters(friction_v=0.3, friction_omega=0.1))
    F1 = np.asarray(u.reduced([0.0, 0.0, 1.1], [0.2, -0.4])[3]).ravel()
    np.testing.assert_allclose(F1, [0.06, -0.04], atol=1e-15)


def test_properties_and_kanayama_dynamics():
    e = unicycle_properties.evaluate(Unicycle(RobotParameters(friction_v=0.2, slope=0.1)))
    assert e["samples"] >= 1000 and e["min_eigenvalue"] > 0 and e["skew"] <= 1e-12 and e["kanayama"] <= 1e-12


def test_rho_of_the_thesis_gains_closed_form():
    # L1 = 10 I, L2 = L3 = 20 I: (4.33) needs 10 - 200/s > 0 and 20 - s/2 > 0, i.e. s in (20, 40);
    # rho(s) = min(20 - 400/s, 40 - s) is largest where both are equal: s = 10 + sqrt(500)
    I = np.eye(3)
    r = rho_condition(10 * I, 20 * I, 20 * I)
    assert r["holds"]
    assert r["sigma_best"] == pytest.approx(10 + np.sqrt(500), rel=1e-6)
    assert r["rho"] == pytest.approx(30 - np.sqrt(500), rel=1e-6)
    assert r["sigma_interval"] == pytest.approx([20.0, 40.0], rel=1e-9)
    # (4.34) as printed (factor 1) needs s > 40 and s < 20: no sigma
    assert not rho_condition(10 * I, 20 * I, 20 * I, factor=1.0)["holds"]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("factor", [0.5, 1.0])
def test_rho_condition_is_the_maximum_over_a_dense_grid(seed, factor):
    """Random SPD L1, L2 and any L3: no sigma of a 20,001-point log grid beats the closed form's rho, the
    best sigma attains it, and the interval's ends are where the first positive grid point begins."""
    rng = np.random.default_rng(seed)
    A1, A2 = rng.standard_normal((2, 3, 3))
    L1, L2 = A1 @ A1.T + rng.uniform(0.1, 5) * np.eye(3), A2 @ A2.T * 10 + rng.uniform(0.1, 5) * np.eye(3)
    L3 = rng.standard_normal((3, 3)) * rng.uniform(0.1, 3)
    S = L3.T @ L3

    def rho(s):
        return 2 * min(np.linalg.eigvalsh(L1 - factor / s * S)[0], np.linalg.eigvalsh(L2)[0] - factor * s)

    grid = np.logspace(-6, 6, 20001)
    vals = np.array([rho(s) for s in grid])
    r = rho_condition(L1, L2, L3, factor)
    assert r["rho"] >= vals.max() - 1e-12 * max(1.0, abs(vals.max()))
    assert r["holds"] == bool((vals > 0).any())
    if r["holds"]:
        assert rho(r["sigma_best"]) == pytest.approx(r["rho"], rel=1e-12)
        lo, hi = r["sigma_interval"]
        inside = grid[vals > 0]
        assert lo <= inside[0] and hi >= inside[-1] and rho(lo * 0.999) <= 0 < rho(lo * 1.001)


@pytest.mark.parametrize("nominal", ["least-squares", "kanayama"])
def test_velocity_limits_hold(nominal):
    cfg = config.merge(ch4.SCHEMA, {"horizon": 20.0, "nominal": nominal})
    r = ch4.run(cfg)
    zc = r.trace.signals["z_c"]
    assert np.abs(zc[:, 0]).max() < cfg["v_max"] and np.abs(zc[:, 1]).max() < cfg["omega_max"]


def test_least_squares_4_30_leaves_a_lateral_offset():
    # G_e is 3x2: with e_x = 0 the least-squares omega ignores e_y, so e_y cannot be corrected
    r = ch4.run(config.merge(ch4.SCHEMA, {"horizon": 20.0}))
    e = r.trace.signals["e"][-1]
    assert abs(e[0]) < 1e-2 and abs(e[2]) < 1e-2 and abs(e[1]) > 0.1


def test_kanayama_nominal_converges():
    r = ch4.run(config.merge(ch4.SCHEMA, {"nominal": "kanayama"}))
    verdicts = {v.id: v.verdict for v in evaluate(ch4.CLAIMS, r)}
    assert verdicts["ch4.theorem2-convergence"] == "holds" and verdicts["ch4.theorem3"] == "holds"


def test_keepout_field_is_repulsive_and_blocks_the_reference():
    import casadi as ca

    from ricl.ocp.proxemics import Human, interaction_force

    h = Human.make([0.0, 0.0], radius=1.0)
    xi = ca.SX.sym("xi", 2)
    f = ca.Function("f", [xi], [interaction_force([h], xi, 0.0, 1.0)])
    assert float(f([1.5, 0.0])[0]) > 0  # pushes away from the human (the repulsive reading of (4.16))
    from ricl.verify.scenarios import ch4_social

    cfg = config.merge(ch4_social.SCHEMA, {"horizon": 40.0, "social": {"alpha": 1.0}, "compare": []})
    r = ch4_social.run(cfg)
    assert r.trace.signals["margin_reference"].min() > 0
    cfg0 = config.merge(ch4_social.SCHEMA, {"horizon": 40.0, "social": {"alpha": 0.0}, "compare": []})
    assert ch4_social.run(cfg0).trace.signals["margin_reference"].min() < 0  # without the field it cuts through


def test_humans_input_is_validated():
    from ricl.ocp.errors import InputError

    with pytest.raises(InputError, match="humans.0.radius"):
        mobile.humans_of({"humans": [{"center": [0, 0], "radius": -1.0}]})
    with pytest.raises(InputError, match="humans.0.size"):
        mobile.humans_of({"humans": [{"center": [0, 0], "size": 1.0}]})


def test_theorem2_region_counterexample_breaks_the_bound_when_simulated():
    """The region check's worst state, turned into a start (initial_pose, eta0) with a perfect inner loop:
    V1 grows from there, so the trace claim ch4.theorem2-bound is violated too (it holds nowhere near)."""
    import shlex

    from ricl.verify import scenarios

    sc = scenarios.get("ch4-tracking")
    v = {x.id: x for x in sc.claims(sc.run(sc.resolve(["horizon=0.05", "inner=perfect"])))}["ch4.theorem2-region"]
    assert v.verdict == "violated" and "ricl verify ch4-tracking" in v.detail
    sets = [a for a in shlex.split(v.detail.split("t = 0): ")[1]) if "=" in a]
    assert "horizon=0.05" in sets                                # the line carries the run's settings
    r = sc.run(sc.resolve(sets))
    V1 = r.trace.signals["V1"]
    assert V1[-1] > V1[0]                                        # V1 grows: V1' > 0 > -rho V1
    bound = {x.id: x for x in sc.claims(r)}["ch4.theorem2-bound"]
    assert bound.verdict == "violated", bound.detail


#: Theorem 2 on the e_x axis (e_y = e_theta = eta = 0, the reference nearly at rest), where (4.30) is exact,
#: from a start 1 cm behind the reference, as in tests/test_faults.py's EXACT_REGION but over |e_x| <= 0.5 m
LINE = ("horizon=1", "inner=perfect", "reference.speed=0.0001", "region.e=[0.5, 0.0, 0.0]", "region.eta=0.0",
        "initial_pose=[-0.007071067811865476, -0.0070710678118654745, 0.7853981633974483]")


@pytest.mark.parametrize("v_max, region_holds", [(20.0, True), (0.35, False)])
def test_a_velocity_limit_fails_theorem2_off_the_nominal_run(v_max, region_holds):
    """The done-when case of issue 22: the gains (L1, L2, L3) pass (4.33) and the nominal run from 1 cm
    meets V1 <= V1(0) e^(-rho t) with either velocity limit; with |v_c| <= 0.35 m/s the law saturates
    beyond e_x ~ 1.75 cm, so the region check fails, and the run from its counterexample breaks the bound."""
    import shlex

    from ricl.verify import scenarios

    sc = scenarios.get("ch4-tracking")
    v = {x.id: x for x in sc.claims(sc.run(sc.resolve([*LINE, f"v_max={v_max}", "omega_max=20"])))}
    assert v["ch4.gains-4.33"].verdict == "holds" and v["ch4.theorem2-bound"].verdict == "holds"
    assert (v["ch4.theorem2-region"].verdict == "holds") is region_holds, v["ch4.theorem2-region"].detail
    if not region_holds:
        line = shlex.split(v["ch4.theorem2-region"].detail.split("t = 0): ")[1])
        assert line[:3] == ["ricl", "verify", "ch4-tracking"]
        sets = line[4::2]
        assert "omega_max=20" in sets and "reference.speed=0.0001" in sets   # the run's own settings
        bound = {x.id: x for x in sc.claims(sc.run(sc.resolve(sets)))}["ch4.theorem2-bound"]
        assert bound.verdict == "violated", bound.detail


def test_theorem3_region_needs_the_squared_norm_in_4_40():
    """(4.42) over Theorem 3's default region fails with (4.40) as printed (the finding) and holds with ||e_z||^2,
    the form (4.41) needs (the thesis's statement)."""
    from ricl.verify import scenarios

    sc = scenarios.get("ch4-tracking")
    v = {x.id: x for x in sc.claims(sc.run(sc.resolve(["horizon=0.1"])))}
    assert v["ch4.theorem3-region"].verdict == "holds", v["ch4.theorem3-region"].detail
    assert v["ch4.theorem3-region-printed"].verdict == "violated", v["ch4.theorem3-region-printed"].detail
    assert v["ch4.theorem3-region-printed"].kind == "finding"
