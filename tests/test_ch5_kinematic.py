"""Chapter 5 kinematic part: barrier terms (5.13)/(5.15), the continuous (5.8), Theorem 4's claims."""

import casadi as ca
import numpy as np
import pytest

from ricl.controllers import kinematic
from ricl.ocp.errors import InputError
from ricl.ocp.unicycle import H_matrix, kanayama_terms
from ricl.verify import config, scenarios
from ricl.verify.claims import evaluate
from ricl.verify.scenarios import ch5_kinematic


def test_sine_saturation_is_continuous_and_bounded():
    z = ca.SX.sym("z")
    f = ca.Function("f", [z], [kinematic.sine_saturation(z, 0.4)])
    lim = 0.4
    assert float(f(lim - 1e-9)) == pytest.approx(lim, abs=1e-9) and float(f(lim + 1e-9)) == pytest.approx(lim)
    assert all(abs(float(f(x))) <= lim for x in np.linspace(-5, 5, 101))


def test_barrier_terms_reproduce_the_derivative_of_V1(rng):
    # V1 = (1/2 + 1/(2g)) e'e: its derivative along z must equal e'(h z + n) + eta-terms (5.14)
    e, z, zr = ca.SX.sym("e", 3), ca.SX.sym("z", 2), ca.SX.sym("zr", 2)
    xi, th, t = ca.SX.sym("xi", 2), ca.SX.sym("th"), ca.SX.sym("t")
    xi_p = ca.vertcat(1.0 + 0.1 * t, -0.3)
    d = xi - xi_p
    g = ca.dot(d, d) - 0.16
    F_e, G_e = kanayama_terms(e, zr)
    S = ca.mtimes(ca.horzcat(ca.DM.eye(2), ca.DM.zeros(2, 1)), H_matrix(th))
    h, n = kinematic.barrier_terms(e, G_e, F_e, [(g, ca.jacobian(g, xi), ca.jacobian(g, t))], S)
    V = (0.5 + 0.5 / g) * ca.dot(e, e)
    e_dot = F_e + ca.mtimes(G_e, z)
    dV = ca.jtimes(V, ca.vertcat(e, xi, t), ca.vertcat(e_dot, ca.mtimes(S, z), 1))
    fn = ca.Function("f", [e, z, zr, xi, th, t], [dV, ca.mtimes(e.T, ca.mtimes(h, z) + n)])
    for _ in range(20):
        args = [rng.normal(size=3), rng.normal(size=2), rng.normal(size=2), rng.normal(size=2) + [3, 0],
                rng.normal(), rng.normal()]
        a, b = (float(v) for v in fn(*args))
        assert a == pytest.approx(b, rel=1e-10, abs=1e-12)


def test_blf_keeps_the_robot_out_and_respects_limits():
    r = ch5_kinematic.run(config.merge(ch5_kinematic.SCHEMA, {"horizon": 15.0}))
    v = {x.id: x for x in evaluate(ch5_kinematic.CLAIMS, r)}
    assert v["ch5.theorem4-barrier"].verdict == "holds" and v["ch5.velocity-limits"].verdict == "holds"


def test_start_inside_a_zone_is_refused():
    with pytest.raises(InputError, match="initial_pose"):
        ch5_kinematic.run(config.merge(ch5_kinematic.SCHEMA, {"initial_pose": [1.0, -0.3, 0.0], "horizon": 1.0}))


def test_zone_on_the_unconstrained_path():
    from ricl.verify import scenarios

    verdicts = {}
    for name in ("ch5-kobuki-cut", "ch5-kobuki-cut-unconstrained"):
        sc = scenarios.get(name)
        verdicts[name] = {v.id: v for v in sc.claims(sc.run(sc.resolve(["horizon=5.0"])))}
    assert verdicts["ch5-kobuki-cut"]["ricl.robot-keepout"].verdict == "holds"
    assert verdicts["ch5-kobuki-cut-unconstrained"]["ricl.robot-keepout"].verdict == "violated"


@pytest.mark.parametrize("scenario,sets,field", [
    ("ch5-kobuki", ["initial_pose=[1.0, -0.3, 0.0]"], "initial_pose, humans.0"),
    ("ch5-kobuki", ['humans=[{center = [1.0, 0.84], radius = 0.3}]'], "humans.0"),
    ("ch5-kobuki", ['humans=[{center = [1.0, -0.3], radius = 0.4}, {center = [3.0, 0.1], radius = 0.3}]'], "humans.1"),
    ("ch5-sim", ['humans=[{center = [-0.2, 1.0], radius = 0.3}]'], "initial_pose, humans.0"),
    ("ch5-sim", ['humans=[{center = [1.5, 0.07], radius = 0.3}]'], "humans.0"),
    ("ch5-sim", ["k_a=[0.15, -0.1]"], "k_a"),
])
def test_a_failed_precondition_is_refused_before_the_run(scenario, sets, field):
    # Theorem 4 needs g(xi(0)) > 0 and Assumption 1 (the reference outside every zone, at every step)
    from ricl.verify.cli import main

    sc = scenarios.get(scenario)
    with pytest.raises(InputError) as exc:
        sc.run(sc.resolve(sets))
    assert exc.value.field == field
    assert main(["simulate", scenario, *[a for s in sets for a in ("--set", s)]]) == 2


def test_theorem4_region_counterexample_breaks_the_bound_when_simulated():
    """Theorem 4's worst state (robot and reference outside the zone), turned into a start with the zone moved
    rigidly with the robot: the run from there violates V1(t) <= V1(0) e^(-rho t)."""
    import shlex

    from ricl.verify import scenarios

    sc = scenarios.get("ch5-kobuki")
    v = {x.id: x for x in sc.claims(sc.run(sc.resolve(["horizon=0.05"])))}["ch5.theorem4-region"]
    assert v.verdict == "violated" and "ricl verify ch5-kobuki" in v.detail, v.detail
    line = shlex.split(v.detail.split("with the robot): ")[1])
    sets = line[4::2]
    assert "horizon=0.05" in sets and any(s.startswith("humans=") for s in sets)
    bound = {x.id: x for x in sc.claims(sc.run(sc.resolve(sets)))}["ch5.theorem4-bound"]
    assert bound.verdict == "violated", bound.detail
