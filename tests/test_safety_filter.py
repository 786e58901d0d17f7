"""CBF safety filter: the QP against closed forms, Lie derivatives against finite differences,
the look-ahead inflation, infeasibility handling, input errors, and the filter scenarios' claims."""

import casadi as ca
import numpy as np
import pytest

from ricl.controllers import make
from ricl.controllers.safety_filter import SafetyFilter
from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
from ricl.ocp.errors import InputError
from ricl.ocp.proxemics import Human
from ricl.verify import config, scenarios
from ricl.verify.claims import evaluate
from ricl.verify.scenarios import cbf


def single_integrator(a, c, u_lim=10.0, gamma=2.0):
    """x' = u in the plane, one half-plane barrier h = a'x - c >= 0."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    h = ca.dot(ca.DM(a), x) - c
    return SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), h, gamma=gamma, u_min=[-u_lim] * 2, u_max=[u_lim] * 2)


@pytest.mark.parametrize("seed", range(5))
def test_qp_equals_the_closed_form_projection_onto_the_half_space(seed):
    # with W = I and an inactive box, the QP's solution is the Euclidean projection of u_nom
    # onto {a'u >= -gamma h}: u = u_nom + max(0, -gamma h - a'u_nom) a / |a|^2
    rng = np.random.default_rng(seed)
    a = rng.normal(size=2)
    f = single_integrator(a, 0.3)
    for _ in range(20):
        x, u_nom = rng.normal(size=2), rng.normal(size=2)
        r = f.filter(x, u_nom)
        h = a @ x - 0.3
        expected = u_nom + max(0.0, -2.0 * h - a @ u_nom) * a / (a @ a)
        np.testing.assert_allclose(r.u, expected, atol=1e-9)  # polished OSQP: exact to ~1e-12
        assert r.violation <= 1e-9
        assert r.active == (not np.allclose(expected, u_nom, atol=0))


@pytest.mark.parametrize("W", [[[2.0, 0.6], [0.6, 1.0]], [[1.0, 0.0], [0.0, 0.01]]], ids=["coupled", "diagonal"])
@pytest.mark.parametrize("seed", range(3))
def test_the_one_row_projection_is_the_qps_solution(seed, W):
    """Three half-planes, a coupled or a diagonal W (the unicycle's; its box-only case is a clip), a box that
    binds: wherever the closed-form step is taken (one broken row, the box faces its projection crosses: no
    OSQP iteration) it equals OSQP's polished solution and the brute-force QP; elsewhere OSQP runs.  Both
    paths are exercised."""
    rng = np.random.default_rng(seed)
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    a = rng.normal(size=(3, 2))
    W = np.array(W)
    kw = dict(gamma=2.0, u_min=[-1.5, -1.0], u_max=[1.5, 1.0], W=W)
    fast = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), ca.mtimes(ca.DM(a), x) + 0.3, **kw)
    osqp_only = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), ca.mtimes(ca.DM(a), x) + 0.3, **kw)
    osqp_only.projection = False
    paths = set()
    for _ in range(300):
        xs, u_nom = rng.normal(size=2) * 0.5, rng.uniform(-2.0, 2.0, 2)   # in and out of the box
        r, ref = fast.filter(xs, u_nom), osqp_only.filter(xs, u_nom)
        if r.status == "solved":
            paths.add("projection" if r.iterations == 0 else "osqp")
            _, A, b = fast.constraints(xs)
            # the closed form and the brute-force KKT solves are exact to round-off, OSQP's polished solution to
            # ~1e-12 (OSQP_SETTINGS): 1e-9 is the bound of the other QP tests of this file
            np.testing.assert_allclose(r.u, ref.u, atol=1e-9)
            np.testing.assert_allclose(r.u, _brute_force_qp(A, b, W, u_nom, fast.u_min, fast.u_max), atol=1e-9)
    assert paths == {"projection", "osqp"}


def test_one_kept_row_is_projected_in_closed_form():
    """u_nom outside the box breaks two rows, one of which every command of the box meets (u_1 >= -2 over the box
    [-1, 1]^2): the QP keeps one row, u_0 >= 0.5, and its closed form is the QP's solution (no OSQP iteration),
    equal to OSQP's and the brute force's."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    h = ca.vertcat(x[0] - 0.5, x[1] + 2.0)
    kw = dict(gamma=1.0, u_min=[-1.0, -1.0], u_max=[1.0, 1.0])
    fast = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), h, **kw)
    osqp_only = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), h, **kw)
    osqp_only.projection = False
    xs, u_nom = np.zeros(2), np.array([0.0, -3.0])
    r, ref = fast.filter(xs, u_nom), osqp_only.filter(xs, u_nom)
    assert r.status == ref.status == "solved" and r.iterations == 0 < ref.iterations
    np.testing.assert_allclose(r.u, [0.5, -1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ref.u, r.u, atol=1e-9)


def _brute_force_qp(A, b, W, u_nom, lo, hi):
    """min (u - u_nom)'W(u - u_nom) s.t. A u >= b, lo <= u <= hi, by enumerating every active set."""
    import itertools

    m = u_nom.size
    E_all = np.vstack([A, np.eye(m), -np.eye(m)])
    e_all = np.concatenate([b, lo, -hi])
    best, cost = None, np.inf
    for r in range(m + 1):
        for act in itertools.combinations(range(E_all.shape[0]), r):
            E, e = E_all[list(act)], e_all[list(act)]
            K = np.block([[2 * W, -E.T], [E, np.zeros((r, r))]])
            try:
                v = np.linalg.solve(K, np.concatenate([2 * W @ u_nom, e]))[:m]
            except np.linalg.LinAlgError:
                continue
            c = (v - u_nom) @ W @ (v - u_nom)
            if (E_all @ v - e_all).min() >= -1e-12 and c < cost:
                best, cost = v, c
    return best


@pytest.mark.parametrize("seed", range(4))
def test_the_face_refinement_returns_the_qps_solution(seed):
    # OSQP's iterate 1e-6 off the solution (its polishing failed): the KKT solve on the active face is exact
    rng = np.random.default_rng(seed)
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 3)
    f = SafetyFilter(x, u, ca.DM.zeros(3), ca.DM.eye(3), ca.vertcat(x[0], x[1]), u_min=[-1.0] * 3, u_max=[1.0] * 3)
    L = rng.normal(size=(3, 3))
    W = L @ L.T + 1e-3 * np.eye(3)
    A, u_in, u_nom = rng.normal(size=(2, 3)), rng.uniform(-0.5, 0.5, 3), rng.normal(size=3) * 2
    b = A @ u_in - rng.uniform(0.0, 0.1, 2)                      # u_in is feasible: so is the QP
    exact = _brute_force_qp(A, b, W, u_nom, f.u_min, f.u_max)
    near = np.clip(exact + rng.normal(size=3) * 1e-6, f.u_min, f.u_max)
    np.testing.assert_allclose(f._face(A, b, u_nom, W, near), exact, atol=1e-12)
    far = exact + 0.1                                   # not the solution's face: returned unchanged
    assert np.array_equal(f._face(A, b, u_nom, W, far), far) or \
        np.abs(f._face(A, b, u_nom, W, far) - exact).max() < 1e-12


def test_inactive_returns_the_nominal_command_bit_for_bit():
    f = single_integrator([1.0, 0.0], 0.0)
    u_nom = np.array([0.123456789, -0.3])
    r = f.filter([1.0, 0.0], u_nom)
    assert r.status == "inactive" and np.array_equal(r.u, u_nom)


def test_box_alone_is_a_clip():
    f = single_integrator([1.0, 0.0], -100.0, u_lim=1.0)  # barrier far away: only the box binds
    r = f.filter([0.0, 0.0], [3.0, -0.5])
    np.testing.assert_allclose(r.u, [1.0, -0.5], atol=1e-9)
    assert r.status == "solved"


def test_infeasible_qp_is_relaxed_and_flagged():
    # a'u >= -gamma h needs u_1 >= 2 but the box allows 1: hard QP infeasible
    f = single_integrator([1.0, 0.0], 1.0, u_lim=1.0, gamma=2.0)
    r = f.filter([0.0, 0.0], [0.0, 0.0])
    assert r.status == "relaxed"
    assert r.slack == pytest.approx(1.0, abs=1e-6)        # least violation: u_1 = 1, slack 2 - 1
    assert r.u[0] == pytest.approx(1.0, abs=1e-9)
    assert r.violation == pytest.approx(1.0, abs=1e-6)   # reported, not hidden


def test_unicycle_rows_match_finite_differences_along_the_kinematics(rng):
    hs = [Human.make([1.0, 0.4], [0.05, -0.02], [[1.0, 0.3], [0.3, 2.0]], 0.4),
          Human.make([-0.8, 1.0], [0.0, 0.0], 1.0, 0.3)]
    f = UnicycleSafetyFilter(hs, lookahead=0.1, gamma=1.5)
    eps = 1e-6
    for _ in range(10):
        pose, z, t = rng.normal(size=3) * [0.3, 0.3, 3], rng.normal(size=2) * 0.2, rng.uniform(0, 5)
        h, A, b = f.qp.constraints(pose, t, f.parameters(t))

        def h_at(tt, pose=pose, z=z, t=t):  # h after tt of motion with command z (humans move too)
            p = pose + tt * np.array([np.cos(pose[2]) * z[0], np.sin(pose[2]) * z[0], z[1]])
            return f.qp.constraints(p, t + tt, f.parameters(t + tt))[0]

        hdot = (h_at(eps) - h_at(-eps)) / (2 * eps)
        # A z - b = h' + gamma h  (the CBF row is A z >= b)
        np.testing.assert_allclose(A @ z - b, hdot + 1.5 * h, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("Q", [1.0, [[2.0, 0.5], [0.5, 0.7]]])
def test_lookahead_barrier_implies_the_robot_is_outside_the_zone(rng, Q):
    hm = Human.make([0.0, 0.0], [0.0, 0.0], Q, 0.5)
    f = UnicycleSafetyFilter([hm], lookahead=0.2)
    n_safe = 0
    for _ in range(2000):
        pose = np.r_[rng.uniform(-1.5, 1.5, 2), rng.uniform(-np.pi, np.pi)]
        h = f.qp.constraints(pose, 0.0, f.parameters(0.0))[0][0]
        if h >= 0:
            n_safe += 1
            assert float(hm.g(ca.DM(pose[:2]), 0.0)) > 0
    assert n_safe > 500


@pytest.mark.parametrize("kwargs, field", [({"gamma": 0.0}, "gamma"), ({"lookahead": -0.1}, "lookahead"),
                                           ({"v_max": 0.0}, "v_max"), ({"n_humans": 2}, "humans")])
def test_bad_unicycle_filter_parameters_name_the_field(kwargs, field):
    with pytest.raises(InputError) as e:
        UnicycleSafetyFilter([Human.make([1.0, 0.0])], **kwargs)
    assert e.value.field == field


def test_bad_command_and_box_are_refused():
    with pytest.raises(InputError) as e:
        single_integrator([1.0, 0.0], 0.0).filter([0.0, 0.0], [1.0, np.nan])
    assert e.value.field == "u_nom"
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    with pytest.raises(InputError) as e:
        SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), x[0], u_min=[1, 1], u_max=[0, 2])
    assert e.value.field == "u_min"


def test_factory_makes_the_unicycle_filter_and_refuses_unknown_parameters():
    f = make("cbf-unicycle", humans=[Human.make([1.0, 0.0], radius=0.3)], v_max=0.4)
    assert f.step(0.0, np.zeros(3), np.array([0.5, 0.0]))[0] == pytest.approx(0.4)
    with pytest.raises(InputError):
        make("cbf-unicycle", speed=1.0)


def _verdicts(name, **sets):
    sc = config_scenario(name)
    cfg = sc.resolve([f"{k}={v}" for k, v in sets.items()])
    r = sc.run(cfg)
    return r, {v.id: v for v in evaluate(cbf.CLAIMS, r)}


def config_scenario(name):
    from ricl.verify.scenarios import get

    return get(name)


def test_keepout_claims_hold_on_the_approach_to_the_zone():
    # 30 s: the robot reaches the personal zone at ~16 s and slides along it
    r, v = _verdicts("cbf-keepout", horizon=30.0)
    assert all(x.verdict == "holds" for x in v.values()), {k: x.detail for k, x in v.items()}
    s = cbf.summary(r)
    assert s["filter_active_steps"] > 1000 and s["filter_infeasible_steps"] == 0
    assert s["min_zone_margin_reference"] < 0 < s["min_zone_margin_robot"]  # the path cuts the zone, the robot not


def test_unfiltered_kanayama_enters_the_zone():
    r, v = _verdicts("cbf-keepout", horizon=30.0, **{"filter.enabled": "false"})
    assert cbf.summary(r)["min_zone_margin_robot"] < 0
    assert "cbf.keepout" not in v   # no filter: its claims do not apply and are not listed


def test_start_inside_a_zone_fails_the_precondition_and_reports_relaxed_steps():
    r, v = _verdicts("cbf-keepout", horizon=0.5, initial_pose="[3.0,0.2,0.0]")
    assert v["cbf.forward-invariance"].verdict == "precondition-failed"
    assert v["cbf.commands"].verdict == "violated" and cbf.summary(r)["filter_infeasible_steps"] > 0


def test_crowd_schema_matches_the_generator():
    # the literal crowd of cbf-crowd is crowd(10, seed=4), rounded as the generator rounds
    sc = config_scenario("cbf-crowd")
    assert sc.parameters()["humans"] == [{**h, "center": list(h["center"]), "velocity": list(h["velocity"])}
                                         for h in cbf.crowd()]
    assert config.merge(cbf.SCHEMA, {})["filter"]["enabled"] is True


def test_native_function_equals_the_casadi_call(rng):
    from ricl.ocp.native import NativeFunction

    x = ca.SX.sym("x", 4)
    f = ca.Function("native_probe", [x], [ca.densify(ca.vertcat(ca.sin(x[0]) * x[1], 0, ca.exp(x[2]) / (1 + x[3]**2)))])
    fast, slow = NativeFunction(f), NativeFunction(f, compile=False)
    assert fast.native and not slow.native
    for _ in range(10):
        v = rng.normal(size=4)
        np.testing.assert_allclose(fast(v), f(v).full().ravel(), rtol=1e-15, atol=0)
        np.testing.assert_array_equal(slow(v), f(v).full().ravel())


def test_arm_filter_changes_the_acceleration_only_across_the_limit(rng):
    # with the default metric W = (J M^-1)'(J M^-1), the QP is the projection of the end
    # effector's acceleration onto the half-space the CBF allows: the tangential part is kept
    from ricl.controllers.arm_cbf import ArmWorkspaceFilter
    from ricl.ocp.arm import TABLE_3_1, TwoLinkArm

    arm = TwoLinkArm(TABLE_3_1)
    n = np.array([1.0, 0.0])
    q0 = np.array([np.pi / 3, -2 * np.pi / 3])
    x_home = np.asarray(arm.fk(q0)).ravel()
    f = ArmWorkspaceFilter(arm, [(n, 0.02)], x_home=x_home, tau_max=1e3)
    n_active = 0
    for _ in range(20):
        q, qd, tau = q0 + rng.normal(0, 0.05, 2), rng.normal(0, 0.2, 2), rng.normal(0, 20, 2)
        r = f.filter(q, qd, tau)
        M = np.asarray(arm.joint_model(q, qd, arm.psi)[0])
        J = np.asarray(arm.jacobian(q))
        da = J @ np.linalg.solve(M, r.u - tau)
        assert abs(da[1]) <= 1e-8 * (1 + np.abs(J @ np.linalg.solve(M, tau)).max())   # tangential: unchanged
        n_active += r.active
    assert n_active >= 5



def test_the_arms_closed_form_step_with_its_state_dependent_metric_is_the_qps_solution(rng):
    """The two-link arm's default metric W(q) = (J M^-1)'(J M^-1) varies with the posture; where one row breaks,
    the closed-form step (its 2 x 2 solve in scalars) is taken, and it equals OSQP's polished solution and the
    brute-force QP of the same W, also where the torque box binds.  The 7-joint arm's regularised metric stays
    with OSQP (projection off)."""
    from ricl.controllers.arm_cbf import ArmWorkspaceFilter
    from ricl.ocp.arm import TABLE_3_1, TwoLinkArm

    arm = TwoLinkArm(TABLE_3_1)
    q0 = np.array([np.pi / 3, -2 * np.pi / 3])
    x_home = np.asarray(arm.fk(q0)).ravel()
    kw = dict(x_home=x_home, tau_max=[30.0, 20.0])
    planes = [(np.array([1.0, 0.0]), 0.02), (np.array([0.0, 1.0]), 0.3)]
    fast, osqp_only = ArmWorkspaceFilter(arm, planes, **kw), ArmWorkspaceFilter(arm, planes, **kw)
    assert fast.qp.projection
    osqp_only.qp.projection = False
    paths = set()
    for _ in range(200):
        q, qd, tau = q0 + rng.normal(0, 0.05, 2), rng.normal(0, 0.5, 2), rng.normal(0, 25, 2)
        r, ref = fast.filter(q, qd, tau), osqp_only.filter(q, qd, tau)
        if r.status != "solved" or not r.active:
            continue
        paths.add("projection" if r.iterations == 0 else "osqp")
        out = fast.qp._rows(np.concatenate([q, qd, [0.0], np.zeros(2), tau]))
        _, A, b = fast.qp._split(out)
        W = fast.qp._rows_W(out)
        scale = 1 + np.abs(tau).max()
        np.testing.assert_allclose(r.u, ref.u, atol=1e-9 * scale)   # polished OSQP, as the file's other QP tests
        np.testing.assert_allclose(r.u, _brute_force_qp(A, b, W, tau, fast.qp.u_min, fast.qp.u_max),
                                   atol=1e-9 * scale)
    assert paths == {"projection", "osqp"}

def test_arm_scenario_keeps_the_workspace_limit_the_reference_crosses():
    from ricl.verify.scenarios import cbf_arm

    sc = config_scenario("cbf-arm")
    r = sc.run(sc.resolve([]))
    v = {x.id: x for x in evaluate(cbf_arm.CLAIMS, r)}
    assert all(x.verdict == "holds" for x in v.values()), {k: x.detail for k, x in v.items()}
    s = cbf_arm.summary(r)
    assert s["max_reference_beyond_limit"] > 0.04 and s["min_workspace_margin"] > -1e-4
    free = sc.run(sc.resolve(["filter.enabled=false"]))
    assert cbf_arm.summary(free)["min_workspace_margin"] < -0.05   # unfiltered, the arm crosses by ~7 cm


def test_the_chapter5_blf_law_can_be_the_nominal():
    # the BLF law keeps the zone by itself on this task: the filter never needs to act
    r, v = _verdicts("cbf-vs-blf", horizon=5.0, nominal="blf", compare_blf="false")
    assert v["cbf.keepout"].verdict == "holds" and v["cbf.inactive"].verdict == "holds"
    assert cbf.summary(r)["filter_active_steps"] == 0
    with pytest.raises(InputError) as e:
        _verdicts("cbf-vs-blf", horizon=1.0, nominal="pid")
    assert e.value.field == "nominal"


def test_the_social_force_reference_can_be_the_nominal():
    # Kanayama tracking the chapter-4 social reference (4.17): the reference stays out, and so
    # does the filtered robot (the desired path cuts the zone)
    r, v = _verdicts("cbf-keepout", horizon=40.0, nominal="social")
    s = cbf.summary(r)
    assert v["cbf.keepout"].verdict == "holds" and s["min_zone_margin_reference"] > 0
    assert r.trace.state_names[:3] == ["x", "y", "theta"]


@pytest.mark.parametrize("name, sets, keep", [("cbf-keepout", ["horizon=40"], "cbf.keepout"),
                                              ("cbf-arm", [], "cbf-arm.workspace")])
def test_a_failing_solver_falls_back_to_certified_commands(name, sets, keep, monkeypatch):
    """OSQP forced to fail on every solve: the filter never passes the nominal command on; each
    returned command satisfies the recomputed CBF rows (cbf.commands) and the constraint holds."""
    from ricl.controllers import safety_filter

    monkeypatch.setattr(safety_filter._FixedPatternQP, "solve",
                        lambda self, A, b, q_u, W=None: (-2, 4000, np.full(self.q.size, np.nan)))
    monkeypatch.setattr(safety_filter.SafetyFilter, "_projection", lambda self, *a: None)   # every step to OSQP
    monkeypatch.setattr(safety_filter.SafetyFilter, "_scalar_step", lambda self, *a: None)  # (one-row filters too)
    sc = scenarios.get(name)
    r = sc.run(sc.resolve(sets))
    s = sc.summary(r)
    assert s["filter_fallback_steps"] > 0 and s["filter_fallback_steps"] + s["filter_failed_steps"] == \
        s["filter_active_steps"] - s["filter_relaxed_steps"]
    v = {x.id: x for x in sc.claims(r)}
    assert v[keep].verdict == "holds", v[keep].detail
    commands = "cbf.commands" if name == "cbf-keepout" else "cbf-arm.commands"
    if s["filter_failed_steps"] == 0:
        assert v[commands].verdict == "holds", v[commands].detail


@pytest.mark.parametrize("seed", range(3))
def test_the_scalar_one_row_path_equals_the_array_path(seed):
    """A one-row, two-command filter with a diagonal W runs its inactive test and closed-form step in scalar
    arithmetic; the array path (the one every other filter takes) gives the same status and command: the same
    arithmetic where both use the closed form, OSQP's answer (to its tolerance) where only the scalar path has one
    (the row with a face the nominal command does not cross, and the relaxed QP)."""
    rng = np.random.default_rng(seed)
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    a = rng.normal(size=2)
    kw = dict(gamma=2.0, u_min=[-1.5, -1.0], u_max=[1.5, 1.0], W=np.diag([1.0, 0.3]))
    fast = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), ca.dot(ca.DM(a), x) + 0.3, **kw)
    array = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), ca.dot(ca.DM(a), x) + 0.3, **kw)
    array._scalar = False
    assert fast._scalar
    seen = set()
    for _ in range(1000):
        xs, u_nom = rng.normal(size=2) * 1.5, rng.uniform(-2.0, 2.0, 2)
        r, ref = fast.filter(xs, u_nom), array.filter(xs, u_nom)
        seen.add((r.status, r.iterations == 0, ref.iterations == 0))
        assert r.status == ref.status and r.iterations == 0 and np.array_equal(r.h, ref.h)
        tol = 1e-15 if ref.iterations == 0 else 1e-6   # the same arithmetic in another order, or OSQP's eps_abs
        np.testing.assert_allclose(r.u, ref.u, rtol=0, atol=tol)
        assert r.violation == pytest.approx(ref.violation, abs=tol)
    assert {("inactive", True, True), ("solved", True, True), ("solved", True, False),
            ("relaxed", True, False)} <= seen


def test_rows_whose_sum_overflows_are_not_taken_for_non_finite():
    """Two barriers near 1e308 (finite): the sum of the rows, the compiled call's fast test, overflows, and the
    exact test then finds every number finite; the filter runs on."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    h = ca.vertcat(1e308 + x[0], 1e308 + x[1])
    f = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), h, gamma=1.0, u_min=[-1.0] * 2, u_max=[1.0] * 2)
    r = f.filter(np.array([0.0, 1.0]), np.array([0.1, 0.1]))
    assert r.status == "inactive" and np.array_equal(r.u, [0.1, 0.1])


@pytest.mark.parametrize("rows", [1, 2])
def test_rows_that_are_not_finite_are_refused(rows):
    """At x_0 = 0 the barrier log(x_0) and its Lie derivative are not finite: refused, naming the state, on the
    scalar path (one row) and the array path (two rows)."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    h = ca.log(x[0]) if rows == 1 else ca.vertcat(ca.log(x[0]), x[1] + 5.0)
    f = SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), h, gamma=1.0, u_min=[-1.0] * 2, u_max=[1.0] * 2)
    assert f._scalar == (rows == 1)
    with pytest.raises(InputError) as e:
        f.filter(np.array([0.0, 1.0]), np.array([0.1, 0.1]))
    assert e.value.field == "x"


def test_the_invariance_tolerance_comes_from_the_model_not_from_the_trace():
    """A relaxed step that lets the look-ahead point 5 cm into a zone leaves a kink in h, whose second difference
    widened the old tolerance dt max|h''| / (2 gamma) to hide the entry (cbf-crowd held at h = -0.090 m with a
    0.18 m tolerance).  The model's bound on |h''| over a step does not move with the trace: the entry is violated."""
    import copy
    import dataclasses

    from ricl.verify import scenarios
    from ricl.verify.scenarios import cbf

    sc = scenarios.get("cbf-keepout")
    r = sc.run(sc.resolve(["horizon=5"]))
    clean = cbf._invariance(r)
    assert clean.margin >= 0
    kept = r.zones["h_filter"]
    h = kept.step_min.copy()                                     # the one zone's h at each step
    h[len(h) // 2] = -0.05                                       # one step 5 cm inside, then out again
    kinked = copy.copy(r)
    kinked.zones = {**r.zones, "h_filter": dataclasses.replace(kept, step_min=h,
                                                              zone_min=np.minimum(kept.zone_min, -0.05))}
    old_tol = r.cfg["dt"] * np.abs(np.diff(h, 2, axis=0)).max() / r.cfg["dt"] ** 2 / (2 * r.cfg["filter"]["gamma"])
    assert old_tol > 0.05                                        # the trace-based tolerance would have hidden it
    c = cbf._invariance(kinked)
    assert c.margin < 0 and c.numbers["tolerance"] < 1e-3, c.detail


def test_a_call_inside_a_zone_says_so_whatever_its_status():
    """After a relaxed step has let the robot in, the next calls may well be "solved" or "inactive" (the command
    asks h to recover): FilterResult.inside and the summary's filter_steps_inside tell the truth."""
    from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
    from ricl.ocp.proxemics import Human

    f = UnicycleSafetyFilter([Human.make([1.0, 0.0], [0.0, 0.0], radius=0.5)], lookahead=0.1, gamma=1.0)
    inside = f.filter([0.8, 0.0, np.pi], [0.3, 0.0], 0.0)      # at 0.2 m from the centre, heading out
    assert inside.inside and inside.status in ("solved", "inactive", "relaxed")
    assert not f.filter([-2.0, 0.0, 0.0], [0.0, 0.0], 0.0).inside


def test_through_is_refused_without_zones():
    """``through`` passes the state to the zones' mapped rows; without zones it is refused by name."""
    x, u, y = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("y", 2)
    with pytest.raises(InputError) as e:
        SafetyFilter(x, u, ca.DM.zeros(2), ca.DM.eye(2), y[0] + 1.0, u_min=[-1.0] * 2, u_max=[1.0] * 2,
                     through=(y, x))
    assert e.value.field == "through"


def test_a_claim_about_steps_a_run_never_made_is_not_a_hold():
    """cbf.inactive over a run that starts inside the zone (no step with a safe nominal command) and cbf.solver over
    one whose zone is never near (no active step) judge nothing: precondition-failed with the reason, not "holds"
    from an empty set of steps.  Where those steps exist, the claims are judged."""
    _, inside = _verdicts("cbf-keepout", horizon=5, humans="[{center=[0.05,0.0],velocity=[0,0],Q=1.0,radius=1.2}]")
    assert inside["cbf.inactive"].verdict == "precondition-failed", inside["cbf.inactive"]
    assert "no step of 5000 had a safe nominal command" in inside["cbf.inactive"].detail
    _, far = _verdicts("cbf-keepout", horizon=5, humans="[{center=[50,50],velocity=[0,0],Q=1.0,radius=0.3}]")
    assert far["cbf.solver"].verdict == "precondition-failed" and "never ran" in far["cbf.solver"].detail
    assert far["cbf.inactive"].verdict == "holds" and inside["cbf.solver"].verdict == "holds"
