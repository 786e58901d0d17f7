"""``--set`` parsing and unknown-key refusal."""

import pytest

from ricl.ocp.errors import InputError
from ricl.verify import config

SCHEMA = {"a": {"b": 1.0, "c": None}, "humans": [{"center": [0.0, 0.0]}], "dt": 0.001}


def test_set_parses_toml_values():
    cfg = config.resolve(SCHEMA, sets=["a.b=2.5", "a.c=[1.0, -0.3]", "humans.0.center=[1.0,-0.3]", "dt=1e-4"])
    assert cfg["a"]["b"] == 2.5 and cfg["a"]["c"] == [1.0, -0.3]
    assert cfg["humans"][0]["center"] == [1.0, -0.3] and cfg["dt"] == 1e-4


@pytest.mark.parametrize("text", ['[{center = [1.8, 0.9]}, {center = [0.9, 1.1]}]',
                                  '[{"center": [1.8, 0.9]}, {"center": [0.9, 1.1]}]'])
def test_set_takes_a_list_of_tables_in_toml_or_json(text):
    cfg = config.resolve(SCHEMA, sets=[f"humans={text}"])
    assert cfg["humans"] == [{"center": [1.8, 0.9]}, {"center": [0.9, 1.1]}]


def test_set_takes_a_matrix_for_a_scalar_and_a_scalar_for_a_list():
    cfg = config.resolve(SCHEMA, sets=["a.b=[[1, 0], [0, 2]]", "humans.0.center=0.5"])
    assert cfg["a"]["b"] == [[1, 0], [0, 2]] and cfg["humans"][0]["center"] == 0.5


@pytest.mark.parametrize("assignment,field", [
    ("a.x=1", "a.x"), ("zz=1", "zz"), ("humans.3.center=[0,0]", "humans.3"), ("novalue", "--set"),
    ("humans=[{center: [1, 0]}]", "humans"), ("horizon=[1, 2", "horizon"), ("dt=nan", "dt"), ("a.b=inf", "a.b"),
    ("humans.0.center=abc", "humans.0.center"), ("humans.0.center=[0, nan]", "humans.0.center"),
    ('humans=[{center = [0, 0]}, {center = "x"}]', "humans.1.center"),
])
def test_set_refuses(assignment, field):
    with pytest.raises(InputError) as exc:
        config.resolve(SCHEMA, sets=[assignment])
    assert exc.value.field == field


def test_a_scenario_runs_its_defaults_or_a_dict_of_overrides_checked_by_name():
    """``run()`` is the defaults; a plain dict overrides them (nested tables as dicts); a bad key or value is refused
    naming the field, before any work; anything else is refused as ``cfg``."""
    import ricl

    sc = ricl.scenario("ch5-kobuki")
    short = sc.run({"horizon": 0.5})
    assert short.scenario_name == "ch5-kobuki" and sc.summary(short)["final_tracking_error"] >= 0
    with pytest.raises(InputError, match=r"^horizon: "):
        sc.run({"horizon": "long"})
    with pytest.raises(InputError, match=r"^gains\.L9: unknown key"):
        sc.run({"gains": {"L9": 1.0}})
    with pytest.raises(InputError, match=r"^cfg: must be a dict"):
        sc.run([("horizon", 1.0)])
    assert ricl.scenario("ch2-ds-plausible").run() is not None


@pytest.mark.parametrize("name, sets, field, message", [
    ("ch5-kobuki", ["kobuki.mass=3.0"], "kobuki", "plant = 'model' here (set plant = 'mujoco'"),
    ("ch4-keepout-a1", ["lumibot.friction=0.5"], "lumibot", "plant = 'model' here (set plant = 'mujoco'"),
    ("ch3-ke110", ["wall.stiffness=500.0"], "wall", "environment = 'field' here (set environment = 'wall'"),
])
def test_a_table_the_run_does_not_read_is_refused_by_name(name, sets, field, message):
    """A table set away from its defaults where the run ignores it (the MuJoCo base on ricl's model, the other
    environment) is refused, naming it and the switch that would use it, before anything runs."""
    from ricl.verify import scenarios

    sc = scenarios.get(name)
    with pytest.raises(InputError) as err:
        sc.run(sc.resolve(sets))
    assert err.value.field == field and message in err.value.message


#: values no key of any scenario takes: text where numbers go, NaN, beyond validate.MAGNITUDE, nesting past DEPTH
_NOT_NUMBERS = ['"abc"', "nan", "1e300", "[" * 40 + "1" + "]" * 40]


def test_every_key_is_checked_at_the_boundary_before_any_run():
    """Each key of each scenario, given a value of the wrong kind, is refused by ``resolve`` naming the key (not
    later, by the law or library that reads it): a quantity's kind, nesting and magnitude, a flag's, a choice's.
    Only names checked against a file (a URDF link's) take any text here."""
    from ricl.verify import scenarios

    takes_text = {"arm.base", "arm.tip"}
    for name in scenarios.names():
        sc = scenarios.get(name)
        for key in sc.fields():
            for value in _NOT_NUMBERS:
                if value == '"abc"' and key in takes_text:
                    continue
                with pytest.raises(InputError) as err:
                    sc.resolve([f"{key}={value}"])
                assert key in err.value.field, (name, key, value, err.value.field)
