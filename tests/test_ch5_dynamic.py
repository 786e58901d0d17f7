"""ch5-sim (section 5.5, 250 nodes per element): position and velocity constraints at every step."""

import numpy as np

from ricl.verify import config
from ricl.verify.claims import evaluate
from ricl.verify.scenarios import ch5_dynamic


def test_ch5_sim_keeps_position_and_velocity_constraints():
    r = ch5_dynamic.run(config.merge(ch5_dynamic.SCHEMA, {"horizon": 60.0}))
    v = {x.id: x for x in evaluate(ch5_dynamic.CLAIMS, r)}
    for cid in ("ch5.theorem4-barrier-dynamic", "ch5.theorem5-velocity", "ch5.command-limits", "ch5.theorem5-V3"):
        assert v[cid].verdict == "holds", v[cid].detail
    assert r.trace.signals["monitor_max"].shape[0] == r.trace.t.size - 1  # every step was monitored


def test_pd_guard_raises_the_symmetric_part_and_keeps_the_rest(rng):
    import casadi as ca

    from ricl.controllers.neural_dynamic import pd_guard

    A = ca.SX.sym("A", 2, 2)
    f = ca.Function("guard", [A], [pd_guard(A, 0.3)])
    for scale in (1e-3, 1.0, 30.0):
        for _ in range(50):
            M = rng.normal(size=(2, 2)) * scale
            G = np.asarray(f(M))
            assert np.linalg.eigvalsh(0.5 * (G + G.T)).min() >= 0.3 - 1e-12
            # exact algebra on entries <= ~100: round-off is ~1e-14, so 1e-12 only admits round-off
            np.testing.assert_allclose(G - G.T, M - M.T, atol=1e-12)          # skew part kept
            if np.linalg.eigvalsh(0.5 * (M + M.T)).min() >= 0.3:
                np.testing.assert_allclose(G, M, rtol=1e-12)                   # already safe: unchanged


def test_the_guard_keeps_the_velocity_barrier_where_tikhonov_lost_it():
    # weight seed 3: the estimate of M_1^-1 passes through singularity at t ~ 0.13 s; the
    # Tikhonov-regularised (5.40) then reverses the torque and |v| crosses k_a (measured 1.08 k_a
    # by 0.16 s); with the symmetric part kept >= 0.3 I the run stays inside
    from ricl.verify import scenarios

    sc = scenarios.get("ch5-sim")
    guarded = sc.summary(sc.run(sc.resolve(["seed=3", "horizon=2", "every=10"])))
    tikhonov = sc.summary(sc.run(sc.resolve(["seed=3", "horizon=2", "every=10", "neural.floor=0"])))
    assert guarded["max_velocity_ratio"] < 1.0 < tikhonov["max_velocity_ratio"]


def test_the_command_filter_keeps_the_velocity_barrier_near_a_singular_5_17():
    # a second zone at [0.9, 1.1]: at t ~ 35 s the least squares of (5.17) nears rank loss and the
    # differentiated z_c' grows e-fold every ~1.5 ms; at dt = 1 ms the loop steps across |v| = k_a
    # (measured 7.4 k_a; dt = 0.1 ms stays at 0.90). Filtering z_c (omega_f = 50/s) keeps it inside.
    from ricl.verify import scenarios

    sc = scenarios.get("ch5-sim")
    zones = 'humans=[{"center": [1.8, 0.9], "radius": 0.4}, {"center": [0.9, 1.1], "radius": 0.25}]'
    sets = [zones, "horizon=36"]
    filtered = sc.summary(sc.run(sc.resolve(sets)))
    raw = sc.summary(sc.run(sc.resolve([*sets, "command_filter=0"])))
    assert filtered["max_velocity_ratio"] < 1.0 < raw["max_velocity_ratio"]
    assert filtered["min_barrier_g"] > 0


def test_without_zones_the_margins_are_null_and_theorem4_is_not_asserted():
    r = ch5_dynamic.run(config.merge(ch5_dynamic.SCHEMA, {"horizon": 1.0, "humans": []}))
    s = ch5_dynamic.summary(r)
    assert s["min_zone_margin_robot"] is None and s["min_barrier_g"] is None and s["max_velocity_ratio"] < 1
    v = {x.id: x for x in evaluate(ch5_dynamic.CLAIMS, r)}
    assert "ch5.theorem4-barrier-dynamic" not in v   # no zone: the barrier theorem says nothing, it is not listed
    assert v["ch5.theorem5-velocity"].verdict == "holds"
