"""One wrapper that makes any continuous-time law a ``step`` for a robot loop (docs/design.md, "Controllers are
continuous-time systems").

A controller's law is u = h(t, inputs, w), w' = f(t, inputs, w): its output and the derivative of its own state
w (an auxiliary system, an estimate, weights).  :class:`DiscreteLaw` compiles one call
[t, dt, inputs, w] -> [u, w after one RK4 step over dt with the inputs held] (:mod:`ricl.ocp.native`), checks the
inputs by name in one pass (:func:`ricl.ocp.validate.step_arguments`), keeps ``state`` and puts it back with
:meth:`reset`.  Every controller of :mod:`ricl.controllers` that integrates a state between samples steps
through it.

A state cannot be poisoned by one step: an input beyond its physical range (the spec's ``limit``, per input in its
units; ``input_limits`` changes it for one controller) is refused by name before anything runs, and a step whose
command or new state is not finite raises :class:`ricl.NumericalError` with the state as it was.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import casadi as ca
import numpy as np

from ricl.controllers import projection
from ricl.controllers.specs import input_limits
from ricl.ocp import validate
from ricl.ocp.errors import NumericalError
from ricl.ocp.loop import Law
from ricl.ocp.simulate import rk4


class _Limits(dict):
    """The inputs' physical ranges, by name; setting one tells the controller to rebuild its stacked bound."""

    def __init__(self, values: dict, changed: Callable):
        super().__init__(values)
        self._changed = changed

    def __setitem__(self, key, value) -> None:
        super().__setitem__(key, validate.positive(f"input_limits.{key}", value))
        self._changed()

    def update(self, *args, **kwargs) -> None:
        for key, value in dict(*args, **kwargs).items():
            self[key] = value

    def __delitem__(self, key) -> None:   # no range for that input any more
        super().__delitem__(key)
        self._changed()


def _substituted(u, w_dot, signals: dict | None, sym, expr):
    """u, w' and the named signals with the symbol ``sym`` replaced by ``expr``."""
    keys = list(signals or {})
    u, w_dot, *values = ca.substitute([u, w_dot, *(signals[k] for k in keys)], [sym], [expr])
    return u, w_dot, (dict(zip(keys, values, strict=True)) if signals is not None else None)


class DiscreteLaw:
    """The compiled step of a law (module docstring); subclasses call :meth:`_compile` once, then :meth:`_call`."""

    def _compile(self, name: str, inputs: list, state0: np.ndarray, law: Callable, *, shared: bool = False,
                 parameters: tuple | None = None, bounds: tuple | None = None, held: tuple | None = None) -> None:
        """``law(t, w) -> (u, w')`` or ``(u, w', signals)`` in CasADi SX over the symbols ``inputs`` (held over the
        step, each named as ``step`` names it) and the state ``w``; ``state0`` its initial value.  The law is kept as
        :attr:`law`.  ``shared``: the law is one SX Function called by an MX RK4 step,
        so that its C code appears once (a large law: the neural controller's 250-node networks).  ``parameters``:
        a symbol the law reads and its value (:class:`ricl.ocp.loop.Law`), the value substituted in the step.
        ``bounds``: (lower, upper) of the state, -inf/inf where free: the law's rate is projected onto that box and
        each step's new state clipped to it (:mod:`ricl.controllers.projection`).  ``held``: (symbol, expression),
        a quantity of the held inputs alone that the law reads through ``symbol`` (the neural networks' basis
        vectors), evaluated once per shared step instead of at each of RK4's four stages; :attr:`law` reads the
        expression itself."""
        t, dt = ca.SX.sym("t"), ca.SX.sym("dt")
        state0 = np.asarray(state0, float).ravel()
        w = ca.SX.sym("w", state0.size) if state0.size else ca.SX.zeros(0)
        u, w_dot, *signals = law(t, w)
        if bounds is not None:
            w_dot = projection.rate(w, w_dot, *bounds)
        named = signals[0] if signals else None
        h_sym, h_expr = held if held is not None else (ca.SX(0, 1), ca.SX(0, 1))
        # the continuous-time law reads the held quantity's expression; a shared step its symbol, evaluated once
        if held is not None and (ca.depends_on(h_expr, t) or (w.numel() and ca.depends_on(h_expr, w))):
            raise ValueError("a held quantity depends on the held inputs alone, not on t or the state")
        law_u, law_w_dot, named = (_substituted(u, w_dot, named, h_sym, h_expr) if held is not None
                                   else (u, w_dot, named))
        if not shared:
            u, w_dot = law_u, law_w_dot
        #: the continuous-time law this object steps, for a closed loop (:class:`ricl.ocp.loop.Loop`)
        self.law = Law(name, t, inputs, w, law_u, law_w_dot, state0, named, parameters)
        if parameters:   # the step reads their values
            u, w_dot, h_expr = ca.substitute([u, w_dot, h_expr], [parameters[0]], [ca.DM(self.law.parameter_values)])
        n_in = [int(x.numel()) for x in inputs]
        if shared:
            F = ca.Function(f"{name}_law", [t, *inputs, h_sym, w], [u, w_dot])
            arg = ca.MX.sym("arg", 2 + sum(n_in) + state0.size)
            cut = np.cumsum([2, *n_in]).tolist()
            tm, dtm, wm = arg[0], arg[1], arg[cut[-1]:]
            ins = [arg[a:b] for a, b in zip(cut[:-1], cut[1:], strict=True)]
            # once: the inputs are held over the step
            hm = ca.Function(f"{name}_held", inputs, [h_expr])(*ins) if held is not None else ca.MX(0, 1)
            u_m, k1 = F(tm, *ins, hm, wm)
            w_next = rk4(lambda tt, ww: F(tt, *ins, hm, ww)[1], tm, wm, dtm, k1) if state0.size else ca.MX(0, 1)
            if bounds is not None:
                w_next = projection.clip(w_next, *bounds)
            fn = ca.Function(name, [arg], [ca.vertcat(u_m, w_next)])
        else:
            if state0.size:   # the rate as a function of the symbols t, w: a law may differentiate in t (a zone moves)
                rate = ca.Function(f"{name}_rate", [t, w, *inputs], [w_dot])
                w_next = rk4(lambda tt, ww: rate(tt, ww, *inputs), t, w, dt, w_dot)
            else:
                w_next = ca.SX.zeros(0)
            if bounds is not None:
                w_next = projection.clip(w_next, *bounds)
            fn = ca.Function(name, [ca.vertcat(t, dt, *inputs, w)], [ca.densify(ca.vertcat(u, w_next))])
        self._step_function = fn
        self._native = None   # compiled at the first step: a loop that only reads ``law`` compiles nothing
        self._state0 = state0.copy()
        self.state = state0.copy()
        self._n_u = int(u.numel())
        #: the physical range of each input of ``step`` (|entry| at most this, in the input's units): a value beyond
        #: it is refused without touching the state; set an entry for a robot whose range is wider
        self.input_limits = _Limits(input_limits(type(self).__name__), self._forget_bound)
        self._bound = None

    @property
    def _fn(self):
        """The compiled step (:class:`ricl.ocp.native.NativeFunction`), built on first use."""
        if self._native is None:
            from ricl.ocp.native import NativeFunction

            self._native = NativeFunction(self._step_function)
        return self._native

    def _forget_bound(self) -> None:
        self._bound = None

    def _bounds(self, fields) -> list:
        """The physical range of every input entry, stacked as ``fields`` are (built once; again after a change)."""
        if self._bound is None:
            self._bound = [float(self.input_limits.get(f, math.inf)) for f, _, n in fields for _ in range(n)]
        return self._bound

    def _call(self, t, dt, *fields) -> np.ndarray:
        """u for the named inputs ``(field, value, size)`` (:func:`ricl.ocp.validate.step_arguments`, each within
        its physical range); the state advances by dt."""
        return self._advance(validate.step_arguments(t, dt, fields, self.state, self._bounds(fields)))

    def _advance(self, arg: np.ndarray) -> np.ndarray:
        """u for an argument already checked ([t, dt, inputs, state]); the state advances by dt, unless the command
        or the new state is not finite (then NumericalError, the state as it was)."""
        out = self._fn(arg)
        # one sum: NaN and inf propagate into it (a short output summed in Python, where numpy's call costs more)
        if not math.isfinite(sum(out.tolist()) if out.size <= 64 else float(out.sum())):
            raise NumericalError(f"{type(self).__name__}.step gave a non-finite command or state at t = {arg[0]:g} s "
                                 "with these inputs; the controller's state is kept as it was before the step")
        self.state = out[self._n_u:]
        return out[:self._n_u]

    def reset(self) -> None:
        """The state back to its initial value (a new run)."""
        self.state = self._state0.copy()


def estimate_bounds(key: str, bounds, gamma: np.ndarray, state0: np.ndarray, at: slice, gamma_key: str):
    """``_compile``'s ``bounds`` for a state whose entries ``at`` are an estimate boxed by the user's ``bounds``, the
    rest free; None for None.

    Parameters
    ----------
    key : str
        The keyword the user gave the box as (quoted in an error).
    bounds : [lower, upper] or None
        :func:`ricl.controllers.projection.box`'s bounds.
    gamma : ndarray
        The estimate's adaptation gain (the metric of its Lyapunov term).
    state0 : ndarray
        The law's initial state.
    at : slice
        Where the estimate sits in the state.
    gamma_key : str
        The gain's name (quoted in an error).
    """
    est = projection.box(key, bounds, state0[at].size, gamma, state0[at], gamma_key)
    if est is None:
        return None
    lo, hi = np.full(state0.size, -np.inf), np.full(state0.size, np.inf)
    lo[at], hi[at] = est
    return lo, hi
