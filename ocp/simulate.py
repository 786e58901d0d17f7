"""Fixed-step RK4 simulation of plant (+) controller states (docs/design.md, "Controllers
are continuous-time systems").

The system is one CasADi Function ``ode(t, x, u, p) -> xdot`` over the stacked plant and
controller state ``x``; ``u`` is held constant over each step (zero-order hold: measurement
noise samples, discrete laws) and ``p`` is constant over a run.  The RK4 step is built once as
a CasADi Function and chained with ``mapaccum`` so that a whole run is a few calls.  For laws
that cannot be symbolic (a QP filter, a learning trial) :meth:`Simulator.run_loop` calls a
Python policy every step and returns the same :class:`Trace`.
"""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError, NumericalError
from .files import replaced


@dataclass
class Trace:
    """A simulated run.

    Attributes
    ----------
    t : (N+1,) ndarray
        Time [s].
    x : (N+1, nx) ndarray
        The stacked state, in the model's units (``state_names``).
    u : (N, nu) ndarray
        The input held over each step.
    state_names : list of str
        Names of the columns of ``x``.
    signals : dict of str to ndarray
        Named (N+1, k) or (N+1,) arrays evaluated along the run.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: list[str]
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    def require_finite(self, dt: float) -> Trace:
        """This trace, if its state stays finite; else a NumericalError saying when it diverged.

        A run of a stable closed loop that blows up is the fixed-step RK4 (dt too large for gains
        this stiff), not a verdict on the theorem: the claims are not evaluated on it."""
        bad = np.flatnonzero(~np.isfinite(self.x).all(axis=1))
        if bad.size:
            k = int(bad[0])
            raise NumericalError(f"the closed loop diverged: its state is not finite at t = {self.t[k]:.4g} s "
                                 f"(recorded sample {k}); the RK4 step dt = {dt:g} s is too large for gains or a "
                                 f"plant this stiff (set dt smaller, e.g. dt={dt / 10:g}, or milder gains)")
        return self

    def state(self, name: str) -> np.ndarray:
        """One state column by name."""
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise InputError("state", f"unknown state {name!r}; known: {', '.join(self.state_names)}") from None

    def columns(self) -> dict[str, np.ndarray]:
        """Flat name -> 1-D array map (time, states, signals), for saving."""
        cols = {"t": self.t}
        cols.update({n: self.x[:, i] for i, n in enumerate(self.state_names)})
        for name, val in self.signals.items():
            val = np.asarray(val)
            named = {name: val} if val.ndim == 1 else {f"{name}{j}": val[:, j] for j in range(val.shape[1])}
            clash = sorted(set(named) & set(cols))
            if clash:   # a model's naming bug: a column must never silently replace another
                raise ValueError(f"signal {name!r} writes the column {clash[0]!r}, which a state or an earlier "
                                 "signal already has; rename one of them")
            cols.update(named)
        return cols

    def save(self, path: str | Path, every: int = 1, digits: int = 9) -> Path:
        """Write the trace as ``.npz`` (each column at its own length) or ``.csv`` (chosen by the suffix).

        In the CSV, one row per sample time: a per-step or per-interval signal (one value fewer
        than samples, e.g. the nominal command or the filter status of each step) sits on the row of
        its interval's start time, and its last row is empty (NaN).  ``every`` > 1 keeps every
        ``every``-th sample (and the last); the CSV's numbers carry ``digits`` significant digits."""
        path = Path(path)
        if path.suffix not in (".npz", ".csv"):
            raise InputError("--out", f"file suffix must be .npz or .csv, got {path.suffix!r}")
        every = validate.integer("--every", every, minimum=1)
        keep = np.unique(np.r_[np.arange(0, self.t.size, every), self.t.size - 1])
        cols = {k: v[keep[keep < v.size]] for k, v in self.columns().items()}
        with replaced(path, "wb") as fh:   # never half a file (:mod:`ricl.ocp.files`)
            if path.suffix == ".npz":
                np.savez_compressed(fh, **cols)
            else:
                names, n = list(cols), keep.size
                data = np.column_stack([np.concatenate([cols[k], np.full(n - cols[k].size, np.nan)])
                                        for k in names])
                np.savetxt(fh, data, delimiter=",", header=",".join(names), comments="", fmt=f"%.{digits}g")
        return path


#: ODEs with more CasADi instructions than this are not inlined four times into the RK4 step
INLINE_LIMIT = 5000


class BufferedCall:
    """``f`` evaluated straight into numpy arrays through CasADi's ``FunctionBuffer``: no DM is built
    or converted, which for long chains costs more than the steps themselves.

    A CasADi (k, n) input or output is the numpy (n, k) C-contiguous float64 array of its columns
    as rows (the same memory, column-major); every input and output of ``f`` must be dense.

    Parameters
    ----------
    f : casadi.Function
        A function with dense inputs and outputs.
    """

    def __init__(self, f: ca.Function):
        if not all(f.sparsity_out(i).is_dense() for i in range(f.n_out())):
            raise ValueError(f"{f.name()}: sparse outputs cannot be written into dense arrays")
        self.f = f
        self.sizes_in = [f.nnz_in(i) for i in range(f.n_in())]
        self.sizes_out = [f.nnz_out(i) for i in range(f.n_out())]
        self._buf, self._eval = f.buffer()

    def bind(self, args: list[np.ndarray], outs: list[np.ndarray]) -> Callable[[], None]:
        """Attach persistent arrays (float64, C-contiguous, the right sizes) once; the returned callable
        evaluates ``f`` on their current contents into ``outs`` (a loop that updates the arrays in place
        then pays no per-call checks).  The callable is valid while this object lives: keep it."""
        self._attach(args, outs)
        self._bound = (args, outs)   # kept alive with the buffer
        return self._eval

    def __call__(self, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
        # the contiguous copies held by this name until the evaluation returns: the buffer keeps only pointers
        held = [np.ascontiguousarray(a, float) for a in args]
        self._attach(held, outs)
        self._eval()

    def _attach(self, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
        """Point the buffer at ``args`` and ``outs``, each checked: its size, float64, C-contiguous."""
        for kind, arrays, sizes, attach in (("input", args, self.sizes_in, self._buf.set_arg),
                                            ("output", outs, self.sizes_out, self._buf.set_res)):
            for i, (a, n) in enumerate(zip(arrays, sizes, strict=True)):
                if a.size != n or a.dtype != np.float64 or not a.flags.c_contiguous:
                    raise ValueError(f"{self.f.name()}: {kind} {i} must be {n} contiguous float64 numbers, got "
                                     f"{a.size}")
                attach(i, memoryview(a))


def rk4(f, t, x, dt, k1=None):
    """One classical Runge-Kutta step of x' = f(t, x) over ``dt``, on symbols or numbers.

    ``k1``, when given, is f(t, x) already evaluated (a control law that returns its output and its
    state derivative together evaluates it once).  The one RK4 of ricl: the simulator's step and every
    controller's discrete ``step`` are built on it.

    Parameters
    ----------
    f : callable
        The right-hand side f(t, x) (symbols or numbers).
    t : float or casadi.SX
        Time at the start of the step [s].
    x : array_like or casadi.SX
        State at the start of the step.
    dt : float
        Step [s], > 0.
    k1 : array_like or casadi.SX, optional
        f(t, x), when already evaluated.
    """
    k1 = f(t, x) if k1 is None else k1
    k2 = f(t + dt / 2, x + dt / 2 * k1)
    k3 = f(t + dt / 2, x + dt / 2 * k2)
    k4 = f(t + dt, x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_step(ode: ca.Function, dt: float, jit: bool = False, signals: ca.Function | None = None) -> ca.Function:
    """The classical RK4 step ``(x, t, u, p) -> x_next`` of ``ode(t, x, u, p)``.

    ``signals(t, x, u, p)``: named outputs evaluated at the step's start, returned (dense) after
    x_next, so that they are computed in the same (compiled) code as the step and share its
    subexpressions (the first stage is ``ode`` at the same point).

    A small SX ``ode`` is inlined into the step (SX runs faster in CasADi's interpreter); a large
    one (> INLINE_LIMIT instructions, e.g. the 1500-weight neural loop of chapter 5) is called four
    times from an MX step, so its C code appears once.  ``jit`` compiles the step to C with the
    system compiler (:func:`compiled`) into a shared library cached by content in the temporary directory
    (:mod:`ricl.ocp.native`), so that a
    model compiled once is loaded, not recompiled, by later runs and processes; without a usable
    compiler the interpreted step is returned.

    Parameters
    ----------
    ode : casadi.Function
        ``(t, x, u, p) -> x'`` with t [s].
    dt : float
        Step [s], > 0.
    jit : bool, optional
        Compile the step to C.
    signals : casadi.Function, optional
        ``(t, x, u, p) -> named outputs`` evaluated at the step's start.
    """
    inline = ode.is_a("SXFunction") and ode.n_instructions() <= INLINE_LIMIT
    sym = ca.SX.sym if inline else ca.MX.sym
    x = sym("x", ode.size1_in(1))
    t = sym("t")
    u = sym("u", ode.size1_in(2))
    p = sym("p", ode.size1_in(3))
    x_next = rk4(lambda tt, xx: ode(tt, xx, u, p), t, x, dt)
    outs, names = [x_next], ["x_next"]
    if signals is not None:
        outs += [ca.densify(o) for o in signals.call([t, x, u, p])]
        names += list(signals.name_out())
    name = "rk4" if signals is None else "rk4_signals"
    step = ca.Function(name, [x, t, u, p], outs, ["x", "t", "u", "p"], names)
    if jit:
        return compiled(step)[0]
    return step


def compiled(f: ca.Function, *also: ca.Function) -> list[ca.Function]:
    """``f`` and ``also`` compiled to C in one library (:data:`ricl.ocp.native.FLAGS`, :mod:`ricl.ocp.native`'s
    cache) and loaded; the functions themselves when no usable C compiler is found.

    Parameters
    ----------
    f : casadi.Function
        The first function of the library.
    *also : casadi.Function
        Further functions compiled into the same library.
    """
    from .native import compile_library

    try:
        lib = str(compile_library(f, also=also))
    except (OSError, RuntimeError, FileNotFoundError, subprocess.CalledProcessError):
        return [f, *also]   # no usable C compiler: the interpreter
    return [ca.external(g.name(), lib) for g in (f, *also)]


class Simulator:
    """Fixed-step RK4 integrator of ``ode(t, x, u, p) -> xdot``.

    Parameters
    ----------
    ode : CasADi Function with inputs (t [1], x [nx], u [nu], p [np]) and output xdot [nx];
        use size-1 dummies for unused u or p.
    dt : step [s] (default 1 ms).
    state_names : names of the state components (default x0, x1, ...).
    chunk : steps per ``mapaccum`` call; longer runs are chained.
    jit : compile the RK4 step to C (see :func:`rk4_step`).
    signals : optional ``(t, x, u, p) -> named outputs``; :meth:`run` then returns them in
        ``Trace.signals`` at every sample (as :func:`evaluate_signals` would), computed inside the
        chained step.
    monitor : optional ``(t, x, u, p) -> m``, compiled with the step into the chain of ``chunk``
        steps that :meth:`run` uses for ``every=chunk, monitor=monitor`` (see :meth:`run`).
    """

    def __init__(self, ode: ca.Function, dt: float = 1e-3, state_names: list[str] | None = None,
                 chunk: int = 5000, jit: bool = False, signals: ca.Function | None = None,
                 monitor: ca.Function | None = None):
        self.ode = ode
        self.dt = validate.positive("dt", dt)
        self.nx, self.nu, self.np_ = ode.size1_in(1), ode.size1_in(2), ode.size1_in(3)
        self.state_names = state_names or [f"x{i}" for i in range(self.nx)]
        self.chunk = chunk
        self.signals = signals
        self._signal_step = rk4_step(ode, self.dt, False, signals)
        self._chunk_chain = None   # the chain of exactly ``chunk`` steps, compiled with its loop when jit
        self.monitor, self._monitored_chain = monitor, None
        if jit:   # one library: the step and the chain of chunk steps (its loop in C, not in CasADi's VM)
            chain = self._signal_step.mapaccum(f"{self._signal_step.name()}_chain", chunk)
            if monitor is None:
                self._signal_step, self._chunk_chain = compiled(self._signal_step, chain)
            else:
                watched = self._monitored_step(self._signal_step, monitor).mapaccum("rk4_monitored_chain", chunk)
                self._signal_step, self._chunk_chain, mon = compiled(self._signal_step, chain, watched)
                with contextlib.suppress(ValueError):   # a sparse monitor: the interpreted chain
                    self._monitored_chain = BufferedCall(self._shared_p(mon, chunk))
        if signals is None:
            self.step = self._signal_step
        else:   # the plain step is the first output of the step with signals
            x, t = ca.MX.sym("x", self.nx), ca.MX.sym("t")
            u, p = ca.MX.sym("u", self.nu), ca.MX.sym("p", self.np_)
            self.step = ca.Function("rk4", [x, t, u, p], [self._signal_step(x, t, u, p)[0]],
                                    ["x", "t", "u", "p"], ["x_next"])
        self._maps: dict[int, ca.Function] = {}
        self._finals: dict[tuple[int, int], ca.Function] = {}
        self._monitored_maps: dict[tuple, tuple] = {}
        self._buffers: dict[int, BufferedCall | None] = {}

    def _monitored_step(self, step: ca.Function, monitor: ca.Function) -> ca.Function:
        """One step that also returns ``monitor`` at the new state."""
        x, t = ca.MX.sym("x", self.nx), ca.MX.sym("t")
        u, p = ca.MX.sym("u", self.nu), ca.MX.sym("p", self.np_)
        x_next = step(x, t, u, p)
        x_next = x_next[0] if isinstance(x_next, (list, tuple)) else x_next
        return ca.Function("rk4_monitored", [x, t, u, p], [x_next, monitor(t + self.dt, x_next, u, p)])

    def _shared_p(self, chain: ca.Function, n: int) -> ca.Function:
        """``chain`` of ``n`` steps taking one p (repeated inside) instead of one per step."""
        x, t = ca.MX.sym("x", self.nx), ca.MX.sym("t", 1, n)
        u, p = ca.MX.sym("u", self.nu, n), ca.MX.sym("p", self.np_)
        return ca.Function(f"{chain.name()}_p", [x, t, u, p], chain.call([x, t, u, ca.repmat(p, 1, n)]))

    def _map(self, n: int) -> ca.Function:
        if n not in self._maps:
            self._maps[n] = self.step.mapaccum("rk4_chain", n)
        return self._maps[n]

    def _buffered(self, n: int) -> BufferedCall | None:
        """The chain of ``n`` steps (p shared) writing into numpy arrays (None if its output is not dense),
        with the signals at each step's start after the states when the simulator has signals."""
        if n not in self._buffers:
            x, t = ca.MX.sym("x", self.nx), ca.MX.sym("t", 1, n)
            u, p = ca.MX.sym("u", self.nu, n), ca.MX.sym("p", self.np_)
            if n == self.chunk and self._chunk_chain is not None:
                f = self._chunk_chain
            else:
                f = self._map(n) if self.signals is None else self._signal_step.mapaccum("rk4_signal_chain", n)
            chain = ca.Function("rk4_chain_p", [x, t, u, p], f.call([x, t, u, ca.repmat(p, 1, n)]))
            try:
                self._buffers[n] = BufferedCall(chain)
            except ValueError:
                self._buffers[n] = None
        return self._buffers[n]

    def _final(self, n: int, runs: int = 1) -> ca.Function:
        """``n`` chained steps returning only the last state, for ``runs`` parameter columns: no
        (nx, n) trajectory is handed back to Python when only the end matters."""
        if (n, runs) not in self._finals:
            if runs == 1:
                x, t = ca.MX.sym("x", self.nx), ca.MX.sym("t", 1, n)
                u, p = ca.MX.sym("u", self.nu, n), ca.MX.sym("p", self.np_)
                f = ca.Function("rk4_final", [x, t, u, p], [self._map(n)(x, t, u, p)[:, -1]])
            else:
                f = self._final(n).map(runs)
            self._finals[(n, runs)] = f
        return self._finals[(n, runs)]

    def _monitored(self, monitor: ca.Function, n: int) -> ca.Function:
        """``n`` chained steps that also return ``monitor`` at each new state, in one call (the
        monitor inside the chain: no second call on the chunk's states)."""
        key = (id(monitor), n)
        if key not in self._monitored_maps:
            f = self._monitored_step(self.step, monitor)
            self._monitored_maps[key] = (f.mapaccum("rk4_monitored_chain", n), monitor)  # monitor kept: id stays valid
        return self._monitored_maps[key][0]

    def _inputs(self, n_steps, u, p):
        u = np.zeros((n_steps, self.nu)) if u is None else np.asarray(u, float).reshape(n_steps, self.nu)
        p = np.zeros(self.np_) if p is None else np.asarray(p, float).reshape(self.np_)
        return u, p

    def run(self, x0, n_steps: int, *, t0: float = 0.0, u=None, p=None, every: int = 1,
            monitor: ca.Function | None = None) -> Trace:
        """Integrate ``n_steps`` steps from ``x0`` at ``t0``; ``u`` is (n_steps, nu) or None.

        ``every`` > 1 keeps only every ``every``-th sample (and the held inputs at those steps),
        for long runs of large states: the steps are chained in chunks whose final states are
        kept, so memory scales with n_steps / every.  ``n_steps`` must then be a multiple of it.
        ``monitor`` ``(t, x, u, p) -> m`` is evaluated at *every* step and its per-chunk minimum and
        maximum land in ``signals["monitor_min"]``/``["monitor_max"]`` (row j covers the steps that end
        at sample j + 1; with ``every = 1`` both are the monitor at sample j + 1), so constraints are
        checked at every step.
        """
        x0 = validate.vector("x0", x0, self.nx)
        n_steps = validate.integer("n_steps", n_steps, 1)
        every = validate.integer("every", every, 1)
        validate.trace_size("horizon", n_steps // every + 1, self.nx + self.nu)
        if every > 1:
            tr = self._run_decimated(x0, n_steps, t0, u, p, every, monitor)
            if self.signals is not None:
                tr.signals.update(evaluate_signals(self.signals, tr, p))
            return tr
        u, p = self._inputs(n_steps, u, p)
        t = t0 + self.dt * np.arange(n_steps + 1)
        X = np.empty((n_steps + 1, self.nx))
        X[0] = x0
        sig = self.signals
        S = [] if sig is None else [np.empty((n_steps + 1, sig.numel_out(i))) for i in range(sig.n_out())]
        k = 0
        while k < n_steps:
            n = min(self.chunk, n_steps - k)
            chain = self._buffered(n)
            if chain is not None:
                chain([X[k], t[k:k + n], u[k:k + n], p], [X[k + 1:k + n + 1], *[s[k:k + n] for s in S]])
            else:
                out = self._map(n)(X[k], t[k:k + n][None, :], u[k:k + n].T, p)
                X[k + 1:k + n + 1] = np.asarray(out).T
            k += n
        tr = Trace(t, X, u, list(self.state_names))
        if monitor is not None:   # every step is a sample: the monitor at the state after each step, as in a chunk
            m = np.asarray(monitor.map(n_steps)(t[None, 1:], X[1:].T, u.T, p)).T
            tr.signals["monitor_min"], tr.signals["monitor_max"] = m, m.copy()
        if sig is not None:
            if chain is None:   # sparse signal outputs: evaluated after the run
                tr.signals.update(evaluate_signals(sig, tr, p))
                return tr
            last = sig.call([t[-1], X[-1], u[-1], p])   # the final sample holds the last input, as evaluate_signals
            for s, v in zip(S, last, strict=True):
                s[-1] = np.asarray(ca.densify(v)).ravel(order="F")
            tr.signals.update({name: s[:, 0] if s.shape[1] == 1 else s
                               for name, s in zip(sig.name_out(), S, strict=True)})
        return tr

    def _run_decimated(self, x0, n_steps, t0, u, p, every, monitor=None) -> Trace:
        if n_steps % every:
            raise InputError("every", f"must divide n_steps = {n_steps}, got {every}")
        u, p = self._inputs(n_steps, u, p)
        n_out = n_steps // every
        t = t0 + self.dt * np.arange(n_steps + 1)
        X = np.empty((n_out + 1, self.nx))
        X[0] = x0
        x = np.asarray(x0, float)
        lo, hi = [], []
        if monitor is not None and monitor is self.monitor and every == self.chunk and self._monitored_chain:
            Xs, M = np.empty((every, self.nx)), np.empty((every, monitor.numel_out(0)))   # the compiled chain
            for j in range(n_out):
                k = j * every
                self._monitored_chain([x, t[k:k + every], u[k:k + every], p], [Xs, M])
                lo.append(M.min(axis=0))
                hi.append(M.max(axis=0))
                X[j + 1] = Xs[-1]
                x = X[j + 1]
            tr = Trace(t[::every], X, u[::every], list(self.state_names))
            tr.signals["monitor_min"], tr.signals["monitor_max"] = np.array(lo), np.array(hi)
            return tr
        chain = self._map(every) if monitor is None else self._monitored(monitor, every)
        for j in range(n_out):
            k = j * every
            uk = u[k:k + every].T
            out = chain(x, t[k:k + every][None, :], uk, p)
            if monitor is not None:  # at the states after each step of the chunk, when they are reached
                out, m = out[0], np.asarray(out[1])
                lo.append(m.min(axis=1))
                hi.append(m.max(axis=1))
            x = np.asarray(out[:, -1]).ravel()
            X[j + 1] = x
        tr = Trace(t[::every], X, u[::every], list(self.state_names))
        if monitor is not None:
            tr.signals["monitor_min"], tr.signals["monitor_max"] = np.array(lo), np.array(hi)
        return tr

    def final_state(self, x0, n_steps: int, *, t0: float = 0.0, u=None, p=None) -> np.ndarray:
        """x(t0 + n_steps dt) only: the same chain as :meth:`run` without handing the whole
        trajectory back to Python (that costs more than the steps for small states)."""
        return self.final_states(x0, n_steps, t0=t0, u=u, P=None if p is None else [p])[0]

    def final_states(self, x0, n_steps: int, *, t0: float = 0.0, u=None, P=None) -> np.ndarray:
        """:meth:`final_state` for each row of ``P`` (k, np), in one call: (k, nx), each row equal
        to its own :meth:`final_state` to the bit."""
        n_steps = validate.integer("n_steps", n_steps, 1)
        P = np.zeros((1, self.np_)) if P is None else np.asarray(P, float).reshape(-1, self.np_)
        u, _ = self._inputs(n_steps, u, None)
        k_runs = P.shape[0]
        X = np.tile(np.asarray(validate.vector("x0", x0, self.nx), float)[:, None], (1, k_runs))
        if self._chunk_chain is not None and n_steps >= self.chunk:   # the compiled loop, run after run
            return np.array([self._final_by_chain(X[:, 0], n_steps, t0, u, p) for p in P])
        k = 0
        while k < n_steps:
            n = min(self.chunk, n_steps - k)
            t = t0 + self.dt * (k + np.arange(n))
            X = np.asarray(self._final(n, k_runs)(X, t[None, :], u[k:k + n].T, P.T)).reshape(self.nx, k_runs)
            k += n
        return X.T

    def _final_by_chain(self, x, n_steps: int, t0: float, u: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The last state through the compiled chunk-long chain, its trajectory written into scratch arrays."""
        sig = self.signals
        X = np.empty((self.chunk + 1, self.nx))
        S = [] if sig is None else [np.empty((self.chunk, sig.numel_out(i))) for i in range(sig.n_out())]
        X[0] = x
        k = 0
        while k < n_steps:
            n = min(self.chunk, n_steps - k)
            t = t0 + self.dt * (k + np.arange(n))
            self._buffered(n)([X[0], t, u[k:k + n], p], [X[1:n + 1], *[s[:n] for s in S]])
            X[0] = X[n]
            k += n
        return X[0].copy()

    def run_loop(self, x0, n_steps: int, policy: Callable[[float, np.ndarray], np.ndarray], *,
                 t0: float = 0.0, p=None) -> Trace:
        """Python-loop path: ``u_k = policy(t_k, x_k)`` is computed every step, then held."""
        x0 = validate.vector("x0", x0, self.nx)
        n_steps = validate.integer("n_steps", n_steps, 1)
        validate.trace_size("horizon", n_steps + 1, self.nx + self.nu)
        _, p = self._inputs(n_steps, None, p)
        t = t0 + self.dt * np.arange(n_steps + 1)
        X = np.empty((n_steps + 1, self.nx))
        U = np.empty((n_steps, self.nu))
        X[0] = x0
        step = self.step
        for k in range(n_steps):
            U[k] = np.asarray(policy(t[k], X[k]), float).reshape(self.nu)
            X[k + 1] = np.asarray(step(X[k], t[k], U[k], p)).ravel()
        return Trace(t, X, U, list(self.state_names))


def evaluate_signals(fn: ca.Function, trace: Trace, p=None) -> dict[str, np.ndarray]:
    """Evaluate ``fn(t, x, u, p)`` (named outputs) at every sample of ``trace`` in one call.

    The held input of the last step is repeated for the final sample.

    Parameters
    ----------
    fn : casadi.Function
        ``(t, x, u, p) -> named outputs``.
    trace : Trace
        The run to evaluate on.
    p : array_like, optional
        The parameter input (default: empty).
    """
    N = trace.t.size
    u = np.vstack([trace.u, trace.u[-1:]]) if trace.u.size else np.zeros((N, fn.size1_in(2)))
    p = np.zeros(fn.size1_in(3)) if p is None else np.asarray(p, float)
    outs = [np.empty((N, fn.size1_out(i) * fn.size2_out(i))) for i in range(fn.n_out())]
    k = 0
    while k < N:
        n = min(SIGNAL_CHUNK, N - k)
        _signal_map(fn, n)([trace.t[k:k + n], trace.x[k:k + n], u[k:k + n], p], [o[k:k + n] for o in outs])
        k += n
    return {name: arr[:, 0] if arr.shape[1] == 1 else arr for name, arr in zip(fn.name_out(), outs, strict=True)}


SIGNAL_CHUNK = 1000   # samples per call of a signal function's map
_SIGNAL_MAPS: dict[tuple[int, int], tuple] = {}


def densified(fn: ca.Function) -> ca.Function:
    """``fn`` with every output dense (structural zeros stored), as :class:`BufferedCall` needs; an SX function
    stays SX (no MX call per evaluation).

    Parameters
    ----------
    fn : casadi.Function
        Any function.
    """
    sym = ca.SX.sym if fn.is_a("SXFunction") else ca.MX.sym
    ins = [sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    return ca.Function(f"{fn.name()}_dense", ins, [ca.densify(o) for o in fn.call(ins)], fn.name_in(),
                       fn.name_out())


def _signal_map(fn: ca.Function, n: int) -> BufferedCall:
    """``fn`` mapped over ``n`` samples (p shared), dense outputs, evaluated into numpy arrays; kept per
    function (the function itself is held so that its id is not reused) for the last 64 functions."""
    key = (id(fn), n)
    if key not in _SIGNAL_MAPS:
        dense = densified(fn)
        if len(_SIGNAL_MAPS) >= 128:
            _SIGNAL_MAPS.pop(next(iter(_SIGNAL_MAPS)))
        _SIGNAL_MAPS[key] = (BufferedCall(dense.map(f"{fn.name()}_map", "serial", n, [3], [])), fn)
    return _SIGNAL_MAPS[key][0]
