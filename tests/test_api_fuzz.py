"""Property: the Python API and the files it reads answer every input with a result or a named refusal.

- ``ricl.make(name, **{parameter: value})`` for every controller and every parameter, with a value of every kind a
  caller can pass (extreme floats and integers, complex, bool, text, None, nested and ragged lists, dicts, numpy
  masked, complex, object and boolean arrays, deep nesting): the controller, or an InputError naming the
  parameter; no other exception.
- ``step`` with such a value in one entry of one input of every controller: a finite command, or an InputError
  naming that input (NumericalError where the law itself fails), the state bit-for-bit as it was.
- the gain files and the shipped URDF with their bytes mutated (other encodings, a byte order mark, NUL and
  invalid UTF-8 bytes, truncation, a deep nesting): ``ricl check`` exits 0, 1 or 2 with at most one line and no
  traceback; the URDF loads or is refused by InputError.

The budget is small by default; ``RICL_FUZZ_EXAMPLES=10000`` runs a long search (tests/test_boundary_fuzz.py
drives the command line's keys the same way).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ricl import controllers
from ricl.controllers.specs import SPECS
from ricl.ocp.errors import InputError, NumericalError
from ricl.verify.cli import main
from tests.test_boundary_fuzz import _assert_one_line
from tests.test_factory import NEEDS, STEP_INPUTS, _good

EXAMPLES = int(os.environ.get("RICL_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize="RICL_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

#: numbers at the edges of what a float or an integer can hold
EDGES = [1e308, -1e308, 5e-324, -0.0, 0.0, 1e20, 1e155, -1e155, float("nan"), float("inf"), float("-inf"),
         10**400, -(2**63), 2**64, 1, -1]


def _nested(depth: int):
    out = 1.0
    for _ in range(depth):
        out = [out]
    return out


SCALARS = st.one_of(st.sampled_from(EDGES), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=-(2**80), max_value=2**80), st.complex_numbers(max_magnitude=1e3),
                    st.booleans(), st.text(max_size=8), st.none(), st.binary(max_size=4))
#: what a caller can pass: scalars of every kind, (ragged) lists and dicts of them, numpy arrays of odd dtypes
VALUES = st.one_of(
    SCALARS,
    st.lists(SCALARS, max_size=8),
    st.lists(st.lists(st.floats(allow_nan=False, width=32), max_size=4), max_size=4),
    st.dictionaries(st.text(max_size=4), SCALARS, max_size=3),
    st.integers(1, 5000).map(_nested),
    st.sampled_from([np.ma.masked_array([1.0, 2.0], mask=[True, False]), np.array([1 + 1j, 2.0]),
                     np.array(["1", "2"]), np.array([True, False]), np.array([1.0, None], dtype=object),
                     np.zeros((0,)), np.zeros((2, 2, 2)), np.float32(1e38), np.int64(2**62)]),
)


@FUZZ
@given(data=st.data())
def test_make_answers_every_value_of_every_parameter_with_a_controller_or_a_named_refusal(data):
    name = data.draw(st.sampled_from(controllers.available()), label="controller")
    param = data.draw(st.sampled_from(sorted(controllers.factory.parameters(name))), label="parameter")
    value = data.draw(VALUES, label="value")
    try:
        controllers.make(name, **{**NEEDS.get(name, {}), param: value})
    except InputError as e:   # this parameter, or the one it does not fit with (K0's shape against a new Q's)
        named = {p for p in controllers.factory.parameters(name) if p in e.field.replace(",", " ").split()
                 or e.field.startswith(f"{p}.") or e.field == p}
        assert param in e.field or param in e.message or named, (param, e.field, e.message)


@functools.cache
def _made(name: str):
    return controllers.make(name, **NEEDS.get(name, {}))


_CLOCK = iter(range(10**9))   # a time that increases from call to call (the ADP learner's integrals step by it)


def _step(c, name, inputs):
    t = 1e-3 * next(_CLOCK)
    return c.step(t, **inputs) if not SPECS[name].dt else c.step(t, **inputs, dt=1e-3)


@FUZZ
@given(data=st.data())
def test_step_answers_a_glitch_with_a_finite_command_or_a_refusal_that_keeps_the_state(data):
    name = data.draw(st.sampled_from(sorted(STEP_INPUTS)), label="controller")
    c = _made(name)
    if hasattr(c, "reset"):
        c.reset()
    else:   # a learner that keeps its data (the ADP's): a fresh one, so that no example inherits another's
        c = controllers.make(name, **NEEDS.get(name, {}))
    good = _good(STEP_INPUTS[name])
    arg = data.draw(st.sampled_from(sorted(good)), label="input")
    whole = data.draw(st.booleans(), label="the whole input")
    value = data.draw(VALUES, label="value")
    if whole:
        bad = value
    else:
        bad = list(good[arg])
        bad[data.draw(st.integers(0, len(bad) - 1), label="entry")] = value
    before = None if getattr(c, "state", None) is None else np.array(c.state, copy=True)
    try:
        out = _step(c, name, {**good, arg: bad})
    except InputError as e:
        assert e.field == arg, (arg, e.field, e.message)
    except NumericalError:
        pass
    else:
        assert np.all(np.isfinite(np.asarray(out, float)))
        return
    if before is not None:
        assert np.array_equal(np.asarray(c.state), before)


GAIN_FILES = sorted(Path("examples/gains").glob("*.toml"))


def _mutated(data, raw: bytes) -> bytes:
    kind = data.draw(st.sampled_from(["encoding", "bom", "bytes", "truncate", "nesting"]), label="mutation")
    text = raw.decode("utf-8")
    if kind == "encoding":
        return text.replace("=", "= \u00e9 #", 1).encode(data.draw(st.sampled_from(["utf-16", "utf-32", "latin-1",
                                                                                   "cp1252"]), label="encoding"))
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw
    if kind == "bytes":
        at = data.draw(st.integers(0, len(raw)), label="at")
        return raw[:at] + data.draw(st.sampled_from([b"\x00", b"\xff\xfe", b"\xc3\x28", b"\xed\xa0\x80", b"\r"]),
                                    label="bytes") + raw[at:]
    if kind == "truncate":
        return raw[:data.draw(st.integers(0, len(raw)), label="length")]
    depth = data.draw(st.integers(1, 3000), label="depth")
    return raw + f"\n[deep]\nx = {'[' * depth}1{']' * depth}\n".encode()


@FUZZ
@given(data=st.data())
def test_check_answers_a_mutated_gain_file_with_at_most_one_line(data, tmp_path_factory, capsys):
    src = data.draw(st.sampled_from(GAIN_FILES), label="file")
    path = tmp_path_factory.mktemp("mutated") / src.name
    path.write_bytes(_mutated(data, src.read_bytes()))
    _assert_one_line(main(["check", str(path)]), capsys.readouterr().err)


@FUZZ
@given(data=st.data())
def test_a_mutated_urdf_loads_or_is_refused_by_name(data, tmp_path_factory):
    from ricl.ocp import urdf

    src = Path(urdf.__file__).parent / "robots" / "ricl_7dof.urdf"
    path = tmp_path_factory.mktemp("urdf") / "arm.urdf"
    path.write_bytes(_mutated(data, src.read_bytes()))
    try:
        urdf.load(str(path))
    except InputError:
        pass
