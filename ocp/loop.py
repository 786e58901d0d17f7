r"""Continuous-time laws and the closed loops built from them (docs/design.md, "Controllers are continuous-time
systems").

A :class:`Law` is what a controller is before it is discretised: its output u = h(t, inputs, w) and the derivative
w' = f(t, inputs, w) of its own state w (an auxiliary system, estimates, weights), CasADi SX expressions of named
input symbols.  The factory's objects step a law (:class:`ricl.controllers.discrete.DiscreteLaw`); the scenarios
put the same law into a :class:`Loop`.

A :class:`Loop` stacks named state blocks (the plant's, each law's, a reference's) into one ODE, in the spirit of
python-control's ``interconnect`` and do-mpc's named variables: a block is declared with its components' names and
given its rate once; :meth:`Loop.law` wires a law's inputs to expressions of the loop and makes its state a block;
:meth:`Loop.derivative` is d/dt of an expression along the rates given so far (how a kinematic command's derivative
reaches a dynamic law); :meth:`Loop.functions` gives the ODE and its named signals for
:class:`ricl.ocp.simulate.Simulator`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .errors import InputError


class Law:
    """u = h(t, inputs, w), w' = f(t, inputs, w), with named signals s(t, inputs, w) (e.g. a Lyapunov function).

    Parameters
    ----------
    name : str
        Its name (the compiled step's, e.g. ``"robust_step"``).
    t : casadi.SX
        The time symbol the expressions use.
    inputs : list of casadi.SX
        The input symbols, each named as the factory object's ``step`` names that input.
    state : casadi.SX
        The state symbol w (a 0-by-1 SX for a law without state).
    output, rate : casadi.SX
        u and w' (the same size as ``state``).
    state0 : array_like
        w(0).
    signals : dict of casadi.SX, optional
        Other named expressions of (t, inputs, w) a loop may record.
    parameters : (casadi.SX, array_like), optional
        A symbol the expressions also read and its value (e.g. the zones' motions and radii,
        :func:`ricl.ocp.proxemics.parametric`): the factory's step uses the value; a loop may pass its own
        expression, so that one compiled loop serves every value.
    """

    def __init__(self, name: str, t, inputs: list, state, output, rate, state0, signals: dict | None = None,
                 parameters: tuple | None = None):
        self.name, self.t, self.inputs, self.state = name, t, list(inputs), state
        self.output, self.rate, self.signals = output, rate, dict(signals or {})
        self.parameters, self.parameter_values = parameters if parameters else (ca.SX.zeros(0), np.zeros(0))
        self.parameter_values = np.asarray(self.parameter_values, float).ravel()
        self.state0 = np.asarray(state0, float).ravel().copy()
        if self.state0.size != state.numel() or rate.numel() != state.numel():
            raise ValueError(f"{name}: state0 ({self.state0.size}), state ({state.numel()}) and rate "
                             f"({rate.numel()}) sizes differ")
        self._function = None

    @property
    def input_names(self) -> list[str]:
        # a vector symbol ``q`` of n > 1 entries names them q_0 ... q_{n-1}
        return [x.name() if x.numel() == 1 else x[0].name().rsplit("_", 1)[0] for x in self.inputs]

    def __call__(self, t, w, parameters=None, **inputs) -> tuple:
        """(u, w', signals) at the expressions ``t``, ``w`` and ``inputs`` (by name, every input given);
        ``parameters``: an expression for :attr:`parameters` (default: their values)."""
        missing = [n for n in self.input_names if n not in inputs]
        unknown = [n for n in inputs if n not in self.input_names]
        if missing or unknown:
            raise InputError("inputs", f"{self.name} takes {self.input_names}; missing {missing}, unknown {unknown}")
        if self._function is None:
            self._function = ca.Function(self.name, [self.t, *self.inputs, self.state, self.parameters],
                                         [self.output, self.rate, *self.signals.values()])
        par = self.parameter_values if parameters is None else parameters
        out = self._function(t, *(inputs[n] for n in self.input_names), w, par)
        out = out if isinstance(out, (list, tuple)) else [out]
        return out[0], out[1], dict(zip(self.signals, out[2:], strict=True))


class Loop:
    """Named state blocks stacked into one ODE (module docstring).

    Blocks are stacked in the order they are declared; :attr:`state_names` names every component.

    Parameters
    ----------
    parameters : casadi.SX, optional
        A symbol the loop's expressions read, the input p of :meth:`function` (a size-1 placeholder without).
    held : casadi.SX, optional
        A symbol for the input the simulator holds over each step (a filtered torque), the input w of
        :meth:`function` (a size-1 placeholder without).
    """

    def __init__(self, parameters=None, held=None):
        self.t = ca.SX.sym("t")
        self.parameters = ca.SX.sym("par", 1) if parameters is None else parameters
        self.held = ca.SX.sym("w", 1) if held is None else held
        self._blocks: dict[str, tuple[ca.SX, list[str]]] = {}
        self._rates: dict[str, ca.SX] = {}
        self._initial: dict[str, np.ndarray] = {}
        self.signals: dict[str, ca.SX] = {}

    def state(self, block: str, names: list[str], rate=None):
        """Declare the block ``block`` with components ``names``; ``rate`` now or by :meth:`rate` later."""
        if block in self._blocks:
            raise ValueError(f"the loop already has a block {block!r}")
        x = ca.SX.sym(block, len(names)) if names else ca.SX.zeros(0)
        self._blocks[block] = (x, list(names))
        if rate is not None:
            self.rate(block, rate)
        return x

    def state_of(self, block: str):
        """The block's symbol."""
        return self._blocks[block][0]

    def rate(self, block: str, rate) -> None:
        """The block's derivative (each block has one)."""
        if block in self._rates:
            raise ValueError(f"block {block!r} has its rate already")
        x = self._blocks[block][0]
        rate = ca.SX(rate) if not isinstance(rate, ca.SX) else rate
        if rate.numel() != x.numel():
            raise ValueError(f"block {block!r} has {x.numel()} components, its rate {rate.numel()}")
        self._rates[block] = rate

    def law(self, block: str, law: Law, names: list[str] | None = None, parameters=None, **inputs):
        """Wire ``law``'s inputs to ``inputs`` (expressions of the loop) and make its state the block ``block``
        (components ``names``; default block_0, block_1, ...), its rate the law's; returns (u, signals);
        ``parameters``: an expression for the law's :attr:`Law.parameters` (default their values).  A block
        declared before (by :meth:`state`, without a rate, so that it is stacked where it was declared) is used."""
        n = int(law.state.numel())
        if block in self._blocks and block not in self._rates:
            w = self._blocks[block][0]
            if w.numel() != n:
                raise ValueError(f"block {block!r} has {w.numel()} components, the law's state {n}")
        else:
            w = self.state(block, names or [f"{block}_{i}" for i in range(n)])
        self._initial[block] = law.state0
        u, rate, sig = law(self.t, w, parameters, **inputs)
        self.rate(block, rate)
        return u, sig

    def derivative(self, expr):
        """d/dt of ``expr`` along the loop: its explicit dependence on t plus its Jacobian times the rates of the
        blocks it depends on, each of which must have its rate already."""
        wrt, along = [self.t], [ca.SX(1)]
        for block, (x, _) in self._blocks.items():
            if x.numel() and ca.depends_on(expr, x):
                if block not in self._rates:
                    raise ValueError(f"the derivative depends on block {block!r}, whose rate is not given yet")
                wrt.append(x)
                along.append(self._rates[block])
        return ca.jtimes(expr, ca.vertcat(*wrt), ca.vertcat(*along))

    def signal(self, **named) -> None:
        """Record named expressions as the run's signals (:attr:`ricl.ocp.simulate.Trace.signals`)."""
        self.signals.update(named)

    @property
    def state_names(self) -> list[str]:
        return [n for _, names in self._blocks.values() for n in names]

    def vector(self) -> ca.SX:
        """Every block stacked: the loop's state s."""
        return ca.vertcat(*(x for x, _ in self._blocks.values()))

    def sdot(self) -> ca.SX:
        """Every block's rate stacked as :meth:`vector` is."""
        missing = [b for b in self._blocks if b not in self._rates]
        if missing:
            raise ValueError(f"blocks without a rate: {missing}")
        return ca.vertcat(*(self._rates[b] for b in self._blocks))

    def initial(self, **values) -> np.ndarray:
        """s(0) stacked from each block's value by name; a law's block defaults to the law's w(0)."""
        out = []
        for block, (_, names) in self._blocks.items():
            value = values.pop(block, self._initial.get(block))
            if value is None:
                raise InputError(block, f"the initial value of block {block!r} ({len(names)} components) is needed")
            value = np.asarray(value, float).ravel()
            if value.size != len(names):
                raise InputError(block, f"needs {len(names)} components ({names}); got {value.size}")
            out.append(value)
        if values:
            raise InputError("initial", f"the loop has no blocks {sorted(values)}; it has {list(self._blocks)}")
        return np.concatenate(out) if out else np.zeros(0)

    def function(self, name: str, **outputs) -> ca.Function:
        """``name``: (t, s, w, p) -> the named expressions of the loop, as :class:`ricl.ocp.simulate.Simulator` calls
        its ODE, signals and monitor; p is :attr:`parameters`, w :attr:`held`."""
        args = [self.t, self.vector(), self.held, self.parameters]
        return ca.Function(name, args, list(outputs.values()), ["t", "s", "w", "p"], list(outputs))

    def functions(self, name: str) -> tuple[ca.Function, ca.Function]:
        """(ode -> sdot, signals -> the recorded signals) of :meth:`function`, named ``name``_loop and
        ``name``_signals."""
        return self.function(f"{name}_loop", sdot=self.sdot()), self.function(f"{name}_signals", **self.signals)
