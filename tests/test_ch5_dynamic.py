"""ch5-sim (section 5.5, 250 nodes per element): position and velocity constraints at every step."""

from verify import ch5_dynamic, config
from verify.claims import evaluate


def test_ch5_sim_keeps_position_and_velocity_constraints():
    r = ch5_dynamic.run(config.merge(ch5_dynamic.SCHEMA, {"horizon": 60.0}))
    v = {x.id: x for x in evaluate(ch5_dynamic.CLAIMS, r)}
    for cid in ("ch5.theorem4-barrier-dynamic", "ch5.theorem5-velocity", "ch5.command-limits", "ch5.theorem5-bounds"):
        assert v[cid].verdict == "holds", v[cid].detail
    assert r.trace.signals["monitor_max"].shape[0] == r.trace.t.size - 1  # every step was monitored
