"""The continuous-time laws the factory's objects step and the closed loops the scenarios build from them
(:mod:`ricl.ocp.loop`)."""

import importlib

import casadi as ca
import numpy as np
import pytest

from ricl import controllers
from ricl.controllers.discrete import DiscreteLaw
from ricl.controllers.specs import SPECS
from ricl.ocp.errors import InputError
from ricl.ocp.loop import Loop
from ricl.ocp.proxemics import Human
from ricl.ocp.simulate import Simulator

#: what a controller needs beyond its defaults
REQUIRED = {"blf-kinematic": {"humans": [Human.make([1.0, -0.3], radius=0.4)]}}
STEPPED = [n for n, s in SPECS.items() if issubclass(getattr(importlib.import_module(s.module), s.cls), DiscreteLaw)]


def test_the_stepped_controllers_are_the_ones_expected():
    # a controller that stops stepping a law would leave the loop checks below without it
    assert set(STEPPED) >= {"adaptive-impedance", "slotine-li", "kanayama", "saturated-kinematic", "robust-dynamic",
                            "blf-kinematic", "neural-dynamic", "redundant-impedance"}


@pytest.mark.parametrize("name", STEPPED)
def test_a_law_takes_its_inputs_by_the_names_and_sizes_step_takes(name):
    law = controllers.make(name, **REQUIRED.get(name, {})).law
    assert law.input_names == [i.name for i in SPECS[name].inputs]
    assert [int(x.numel()) for x in law.inputs] == [i.size for i in SPECS[name].inputs]


@pytest.mark.parametrize("name", ["robust-dynamic", "saturated-kinematic", "slotine-li", "neural-dynamic"])
def test_a_law_in_a_loop_with_its_inputs_held_advances_as_the_object_steps(name):
    """The loop's RK4 of the law's state with the inputs held (constants of the loop) equals one step of the
    factory's object: the two are one law.  Distinct inputs, so that a wiring that swaps two fails.  The neural
    law's step evaluates its bases once per step (``held``), the loop at every stage from the held inputs."""
    c = controllers.make(name)
    rng = np.random.default_rng(3)
    scale = 0.05 if name == "neural-dynamic" else 0.3   # inside the neural law's velocity barrier
    values = {i.name: scale * rng.standard_normal(i.size) for i in SPECS[name].inputs}
    c.state = c.state + 0.05 * rng.standard_normal(c.state.size)   # eta outside the dead zone: its law acts
    w0 = c.state.copy()
    dt = 1e-3
    loop = Loop()
    u, _ = loop.law("w", c.law, **{k: ca.DM(v) for k, v in values.items()})
    loop.signal(command=u)
    ode, sig = loop.functions("held")
    tr = Simulator(ode, dt, loop.state_names, signals=sig).run(loop.initial(w=w0), 1)
    command = c.step(0.0, **values, dt=dt)
    # the same operations, compiled to C against CasADi's virtual machine: equal here; a compiler that fuses
    # a*b + c changes each of a step's few hundred operations by at most one rounding, far inside 1e-13 relative
    np.testing.assert_allclose(tr.signals["command"][0], command, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(tr.x[-1], c.state, rtol=1e-13, atol=1e-15)
    assert np.abs(c.state - w0).max() > 1e-9                       # the state moved: its rate is compared too


def test_a_law_refuses_missing_and_unknown_inputs_by_name():
    law = controllers.make("robust-dynamic").law
    with pytest.raises(InputError, match=r"missing \['zc_dot'\].*unknown \['zcdot'\]"):
        law(ca.SX.sym("t"), ca.SX.sym("w", 4), pose=ca.SX.sym("p", 3), z=ca.SX(2, 1), z_c=ca.SX(2, 1),
            zcdot=ca.SX(2, 1))


def test_a_derivative_along_the_loop_needs_the_rates_it_reads():
    loop = Loop()
    x = loop.state("x", ["a", "b"])
    y = loop.state("y", ["c"])
    loop.rate("x", ca.vertcat(x[1], -x[0]))
    d = loop.derivative(x[0] ** 2 + loop.t)          # 2 a b + 1
    f = ca.Function("d", [loop.t, loop.vector()], [d])
    assert float(f(0.0, [2.0, 3.0, 5.0])) == 13.0
    with pytest.raises(ValueError, match="block 'y'"):
        loop.derivative(y * x[0])


def test_a_loop_names_its_blocks_and_refuses_a_bad_one():
    loop = Loop()
    loop.state("p", ["x", "y"], rate=ca.SX.zeros(2))
    with pytest.raises(ValueError, match="already"):
        loop.state("p", ["z"])
    with pytest.raises(ValueError, match="2 components, its rate 3"):
        Loop().state("q", ["x", "y"], rate=ca.SX.zeros(3))
    with pytest.raises(InputError, match="p: needs 2 components"):
        loop.initial(p=[1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="no blocks \\['r'\\]"):
        loop.initial(p=[1.0, 2.0], r=[0.0])
    assert loop.state_names == ["x", "y"]
