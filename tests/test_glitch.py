"""A state that one glitch cannot poison: every stateful controller of ricl.make refuses a measurement beyond its
declared physical range (by name, before anything runs), so the next valid step is what a fresh controller's
would be; a NaN or infinite input likewise; and a step whose command or state would not be finite leaves the
state as it was."""

from __future__ import annotations

import numpy as np
import pytest

from ricl import controllers
from ricl.controllers.discrete import DiscreteLaw
from ricl.controllers.specs import SPECS
from ricl.ocp.errors import InputError, NumericalError
from tests.test_factory import NEEDS, STEP_INPUTS, _good

#: the controllers that keep a state between steps (an integrated law, or a learner's data)
STATEFUL = [n for n in STEP_INPUTS if n not in ("cbf-unicycle", "cbf-arm")]


def _step(c, name, inputs, k):
    return c.step(1e-3 * k, **inputs) if not SPECS[name].dt else c.step(1e-3 * k, **inputs, dt=1e-3)


@pytest.mark.parametrize("name,arg", [(n, a) for n in STATEFUL for a in STEP_INPUTS[n]])
@pytest.mark.parametrize("glitch", [1e20, 1e155, np.nan, -np.inf])
def test_a_glitch_is_refused_and_leaves_the_next_step_a_fresh_controllers(name, arg, glitch):
    good = _good(STEP_INPUTS[name])
    c, fresh = (controllers.make(name, **NEEDS.get(name, {})) for _ in range(2))
    bad = good[arg].copy()
    bad[0] = glitch
    with pytest.raises(InputError) as e:
        _step(c, name, {**good, arg: bad}, 0)
    assert e.value.field == arg
    np.testing.assert_array_equal(_step(c, name, good, 0), _step(fresh, name, good, 0))
    for k in (1, 2):   # and so on: nothing of the glitch remains
        np.testing.assert_array_equal(_step(c, name, good, k), _step(fresh, name, good, k))


def test_the_range_is_the_specs_and_can_be_widened_for_one_controller():
    c = controllers.make("robust-dynamic")
    assert c.input_limits == {i.name: i.limit for i in SPECS["robust-dynamic"].inputs}
    args = dict(pose=[0.1, -0.2, 0.3], z=[200.0, 0.0], z_c=[0.12, 0.01], zc_dot=[0.0, 0.0], dt=1e-3)
    with pytest.raises(InputError, match="beyond its physical range"):
        c.step(0.0, **args)
    c.input_limits["z"] = 1e3
    assert np.all(np.isfinite(c.step(0.0, **args)))
    c.input_limits.update(z=150.0)           # a change by update() is seen too
    with pytest.raises(InputError, match="beyond its physical range"):
        c.step(0.0, **args)
    assert controllers.make("robust-dynamic").input_limits["z"] == SPECS["robust-dynamic"].inputs[1].limit


def test_a_step_that_would_not_be_finite_keeps_the_state(monkeypatch):
    c = controllers.make("robust-dynamic")
    good = dict(pose=[0.1, -0.2, 0.3], z=[0.1, 0.0], z_c=[0.12, 0.01], zc_dot=[0.0, 0.0], dt=1e-3)
    c.step(0.0, **good)
    before = c.state.copy()
    fn = c._fn
    monkeypatch.setattr(c, "_native", lambda arg: fn(arg) * np.nan)
    with pytest.raises(NumericalError, match="state is kept"):
        c.step(1e-3, **good)
    np.testing.assert_array_equal(c.state, before)
    assert isinstance(c, DiscreteLaw)
