"""Property: whatever a user sets, ``ricl`` answers with an exit code and at most a one-line message,
never a traceback.  For every scenario and every gain file, hypothesis draws a leaf key (or an element
path, or an unknown key) and a value of every JSON kind, extremes included (1e308, 5e-324, -0.0, a
400-digit integer, 2^63, [], [[]], {}, "", null, true).

The budget is small by default; ``RICL_FUZZ_EXAMPLES=10000`` runs a long search.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ricl.verify import config, scenarios
from ricl.verify.cli import main

EXAMPLES = int(os.environ.get("RICL_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize="RICL_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

#: overrides that keep each scenario's run short (the fuzzed key may undo them: then the run is long)
SHORT = {"ch2": ["adp.explore_time=1.0", "horizon=1.5"], "ch2-mds-2d": ["adp.explore_time=3.5", "horizon=4.0"],
         "ch3": ["compare=[]", "trials=2", "ground_truth.grid=2", "task.duration=0.5"],
         "ch3-trends": ["ground_truth.grid=2", "stiffness_values=[0.0, 10.0]", "Q_values=[1.0]", "R_values=[1.0]",
                        "task.duration=0.5"],
         "ch5-sim": ["horizon=0.2", "neural.nodes=20"], "cbf-arm": ["task.duration=0.5"]}
LENGTHS = {"horizon", "dt", "every", "trials", "explore_time", "interval", "duration", "nodes", "grid",
           "alpha_values", "stiffness_values", "Q_values", "R_values", "max_iter"}

EXTREMES = ["1e308", "-1e308", "5e-324", "-0.0", "0", "1e12", "-1e12", "1e-15", "9" * 400, str(2**63), str(-2**63),
            "nan", "inf", "-inf", "[]", "[[]]", "{}", '""', "true", "false", "null", '"text"', "[1e308, 0.0]",
            "[0.0, 0.0]", "[1e12, -1e12]", "[[1e12, 0.0], [0.0, 1e12]]", "[[]]", "[{}]", "{center = [0.0, 0.0]}",
            '[{center = [1e308, 0.0]}]', "1.5", "-1", "2", "[1, 2, 3, 4, 5, 6, 7]", '["a", "b"]', "[[1, 2], [3]]"]
VALUES = st.one_of(st.sampled_from(EXTREMES), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.integers(min_value=-(2**70), max_value=2**70).map(str))


def _short(name: str) -> list[str]:
    """The overrides of :data:`SHORT` that this scenario has keys for (a family's list may name a key one member
    lacks: ch3-7dof has no ``compare``, mj-ch3-experiment no ``horizon``)."""
    sets = SHORT.get(name) or SHORT.get(name.split("-")[0]) or ["horizon=0.2"]
    have = set(_paths(scenarios.get(name).parameters()))
    return [s for s in sets if s.split("=", 1)[0] in have]


#: refusals that name the knob fixing them rather than the key set: ADP's rank condition (2.11) after a reference or
#: an environment that does not excite the regressor names ``adp`` (its exploration) and says what to change; the
#: cap on a run's recorded size names ``horizon`` whatever made the step small (a stiff environment)
CONSEQUENCES = {"adp", "horizon"}


def _names_the_key(code: int, err: str, key: str) -> None:
    """A refusal (exit 2) names the key set, a key of its table, or (:data:`CONSEQUENCES`) the knob that fixes it."""
    if code != 2:
        return
    field = err.strip().removeprefix("ricl: error: ").split(": ")[0]
    named = {f.strip().split(".")[0] for f in field.split(",")}
    assert key.split(".")[0] in named or key in err or named & CONSEQUENCES, (key, err)


def _paths(tree, prefix: str = "") -> list[str]:
    """Every key ``--set`` can name in ``tree``: the leaves, and the elements of its lists."""
    if isinstance(tree, dict) and tree:
        return [p for k, v in tree.items() for p in _paths(v, f"{prefix}{k}.")]
    key = prefix.rstrip(".")
    if isinstance(tree, list) and tree:
        return [key, *[p for i, v in enumerate(tree[:2]) for p in _paths(v, f"{key}.{i}.")]]
    return [key]


def _keys(tree: dict) -> list[str]:
    out = [k for k in _paths(tree) if not LENGTHS & set(k.split("."))]
    return out + ["unknown_key", "gains.unknown", "initial_pose.-1", "initial_pose.7", "humans.0.nothing"]


NAMES = scenarios.names()
GAIN_FILES = sorted(str(p) for p in Path("examples/gains").glob("*.toml"))


def _assert_one_line(code: int, err: str) -> None:
    assert code in (0, 1, 2), code
    lines = [x for x in err.splitlines() if x.strip()]
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("ricl: error: "), err
    assert "Traceback" not in err, err


@FUZZ
@given(data=st.data())
def test_simulate_never_shows_a_traceback(data, capsys):
    name = data.draw(st.sampled_from(NAMES), label="scenario")
    key = data.draw(st.sampled_from(_keys(scenarios.get(name).parameters())), label="key")
    value = data.draw(VALUES, label="value")
    code = main(["simulate", name, *[a for s in _short(name) for a in ("--set", s)], "--set", f"{key}={value}"])
    err = capsys.readouterr().err
    _assert_one_line(code, err)
    _names_the_key(code, err, key)


@FUZZ
@given(data=st.data())
def test_check_never_shows_a_traceback(data, capsys):
    path = data.draw(st.sampled_from(GAIN_FILES), label="file")
    key = data.draw(st.sampled_from(_keys(config.load(path))), label="key")
    value = data.draw(VALUES, label="value")
    code = main(["check", path, "--set", f"{key}={value}"])
    err = capsys.readouterr().err
    _assert_one_line(code, err)
    _names_the_key(code, err, key)


from test_cli import MDS  # noqa: E402  (the tests' own input files)
from test_lti import MOTOR_TOML  # noqa: E402

#: the inputs of ``ricl lqr`` / ``ricl adp``: an interaction problem of chapter 2 and a user's LTI plant, each
#: with the keys the fuzz sets (every key of its tables, list elements, a key of the other kind, an unknown one)
LQR_INPUTS = {
    "interaction": (MDS, ["environment.kind", "environment.M", "environment.C", "environment.G", "reference.U",
                            "reference.V", "reference.z0", "weights.Q1", "weights.Q2", "weights.R", "adp.K0",
                            "adp.exploration_scale", "adp.noise_std", "adp.tol", "adp.seed", "adp.dt", "adp.window",
                            "system.A", "unknown"]),
    "system": (MOTOR_TOML, ["system.A", "system.B", "system.C", "system.D", "system.x0", "system.A.0", "weights.Q",
                              "weights.R", "adp.K0", "adp.interval", "adp.noise_std", "environment.G", "reference.U",
                              "unknown"]),
}


@pytest.mark.parametrize("kind", LQR_INPUTS)
@pytest.mark.parametrize("command", ["lqr", "adp"])
@FUZZ
@given(data=st.data())
def test_lqr_and_adp_never_show_a_traceback(command, kind, data, tmp_path_factory, capsys):
    text, keys = LQR_INPUTS[kind]
    path = tmp_path_factory.mktemp("fuzz") / "input.toml"
    path.write_text(text + "[adp]\nexplore_time = 1.0\n")
    key = data.draw(st.sampled_from(keys), label="key")
    value = data.draw(VALUES, label="value")
    code = main([command, str(path), "--set", f"{key}={value}"])
    err = capsys.readouterr().err
    _assert_one_line(code, err)
    _names_the_key(code, err, key)
