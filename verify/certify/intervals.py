"""Interval enclosures of a CasADi function over many boxes at once: the search's evaluator (numpy, float64).

A scalar SX function g(x) is read as its instruction list (the same operations CasADi evaluates) and every
operation is replaced by its interval counterpart on arrays of N boxes, endpoints rounded outward: one ulp after
each IEEE operation (+, -, *, /, sqrt are correctly rounded), two after a library function (exp, log, sin, ...,
accurate to within an ulp).  :class:`Enclosure` gives the natural interval extension and the mean-value form
g(c) + J(X)(X - c) with J = dg/dx, itself an SX function read the same way.

This is the fast evaluator of the branch and bound; what a certificate asserts is rechecked by a second one that
shares no code with this module (:mod:`ricl.verify.certify.recheck`, arb ball arithmetic).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp.errors import InputError

#: CasADi's operation codes by name (for messages)
OP_NAMES = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}

INF = np.inf


def _down(x, k: int = 1):
    for _ in range(k):
        x = np.nextafter(x, -INF)
    return x


def _up(x, k: int = 1):
    for _ in range(k):
        x = np.nextafter(x, INF)
    return x


def _sum_down(x):
    """A correctly rounded sum or difference rounded down; an exact zero stays (fl(a + b) = 0 only if a + b = 0)."""
    return np.where(x == 0.0, 0.0, np.nextafter(x, -INF))


def _sum_up(x):
    return np.where(x == 0.0, 0.0, np.nextafter(x, INF))


def _whole(shape):
    return np.full(shape, -INF), np.full(shape, INF)


def _products(alo, ahi, blo, bhi):
    """The four endpoint products, each rounded both ways (a zero product of non-zero factors is an underflow)."""
    out_lo, out_hi = [], []
    for a in (alo, ahi):
        for b in (blo, bhi):
            with np.errstate(invalid="ignore", over="ignore"):
                p = a * b
            exact = (p == 0.0) & ((a == 0.0) | (b == 0.0))
            p = np.where(np.isnan(p), 0.0, p)      # 0 * inf: the factor that is 0 is exact
            out_lo.append(np.where(exact, 0.0, np.nextafter(p, -INF)))
            out_hi.append(np.where(exact, 0.0, np.nextafter(p, INF)))
    return np.minimum.reduce(out_lo), np.maximum.reduce(out_hi)


def _mul(a, b):
    return _products(a[0], a[1], b[0], b[1])


def _div(a, b):
    zero = (b[0] <= 0.0) & (b[1] >= 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_lo = np.where(zero, 1.0, _down(1.0 / b[1]))
        inv_hi = np.where(zero, 1.0, _up(1.0 / b[0]))
    lo, hi = _products(a[0], a[1], inv_lo, inv_hi)
    return np.where(zero, -INF, _down(lo)), np.where(zero, INF, _up(hi))


def _sq(a):
    lo, hi = a
    l2, h2 = lo * lo, hi * hi
    low = np.where(lo >= 0, _down(l2), np.where(hi <= 0, _down(h2), 0.0))
    high = np.where(lo >= 0, _up(h2), np.where(hi <= 0, _up(l2), _up(np.maximum(l2, h2))))
    return np.maximum(low, 0.0), high


def _monotone(f, a, increasing: bool = True, k: int = 2):
    with np.errstate(all="ignore"):
        flo, fhi = f(a[0]), f(a[1])
    if not increasing:
        flo, fhi = fhi, flo
    return _down(flo, k), _up(fhi, k)


def _domain(lo, hi, bad):
    """Where an operation leaves its domain on part of a box, nothing is known there."""
    return np.where(bad, -INF, lo), np.where(bad, INF, hi)


def _sqrt(a):
    lo, hi = _monotone(np.sqrt, (np.maximum(a[0], 0.0), np.maximum(a[1], 0.0)), k=1)
    return _domain(np.maximum(lo, 0.0), hi, a[0] < 0.0)


def _exp(a):
    lo, hi = _monotone(np.exp, a)
    return np.maximum(lo, 0.0), hi


def _log(a):
    with np.errstate(divide="ignore"):
        lo, hi = _monotone(np.log, (np.maximum(a[0], 0.0), np.maximum(a[1], 0.0)))
    return _domain(np.where(a[0] <= 0.0, -INF, lo), hi, a[0] < 0.0)


def _periodic(f, a, peak: float):
    """sin or cos (``f``) over [lo, hi]: the endpoints' values, and +-1 where the interval may hold a peak
    (``peak`` + 2 k pi) or a trough (``peak`` + pi + 2 k pi); widths >= 2 pi give [-1, 1]."""
    lo, hi = a
    two_pi = 2 * np.pi
    with np.errstate(all="ignore"):
        flo, fhi = f(lo), f(hi)
        def holds(x0):   # some x0 + 2 k pi in [lo, hi], decided generously (a bound may only get looser)
            return np.floor((hi - x0) / two_pi + 1e-9) >= np.ceil((lo - x0) / two_pi - 1e-9)
        top, bottom = holds(peak), holds(peak + np.pi)
    out_lo = np.where(bottom, -1.0, _down(np.minimum(flo, fhi), 2))
    out_hi = np.where(top, 1.0, _up(np.maximum(flo, fhi), 2))
    wide = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo >= two_pi)
    return np.where(wide, -1.0, np.maximum(out_lo, -1.0)), np.where(wide, 1.0, np.minimum(out_hi, 1.0))


def _tan(a):
    lo, hi = a
    with np.errstate(all="ignore"):
        pole = np.floor((hi - np.pi / 2) / np.pi + 1e-9) >= np.ceil((lo - np.pi / 2) / np.pi - 1e-9)
    flo, fhi = _monotone(np.tan, a)
    return _domain(flo, fhi, pole | ~np.isfinite(lo) | ~np.isfinite(hi))


def _atan2(y, x):
    """atan2(y, x): atan(y / x) for x > 0, pi/2 - atan(x / y) for y > 0, -pi/2 - atan(x / y) for y < 0, else
    [-pi, pi]."""
    right = _monotone(np.arctan, _div(y, x))
    xy = _monotone(np.arctan, _div(x, y))
    up_lo, up_hi = _down(np.pi / 2 - xy[1], 2), _up(np.pi / 2 - xy[0], 2)
    dn_lo, dn_hi = _down(-np.pi / 2 - xy[1], 2), _up(-np.pi / 2 - xy[0], 2)
    lo = np.where(x[0] > 0, right[0], np.where(y[0] > 0, up_lo, np.where(y[1] < 0, dn_lo, -np.pi - 1e-15)))
    hi = np.where(x[0] > 0, right[1], np.where(y[0] > 0, up_hi, np.where(y[1] < 0, dn_hi, np.pi + 1e-15)))
    return np.maximum(lo, -np.pi - 1e-15), np.minimum(hi, np.pi + 1e-15)


def _fabs(a):
    lo, hi = a
    return (np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0)),
            np.where(lo >= 0, hi, np.where(hi <= 0, -lo, np.maximum(-lo, hi))))


def _truth(a):
    """A boolean's interval: [1, 1] certainly true (0 outside the interval), [0, 0] certainly false, else [0, 1]."""
    lo, hi = a
    true = (lo > 0) | (hi < 0)
    false = (lo == 0) & (hi == 0)
    return np.where(true, 1.0, 0.0), np.where(false, 0.0, 1.0)


def _boolean(certainly_true, certainly_false):
    return np.where(certainly_true, 1.0, 0.0), np.where(certainly_false, 0.0, 1.0)


def _if_else_zero(c, x):
    t_lo, t_hi = _truth(c)
    lo = np.where(t_lo == 1.0, x[0], np.where(t_hi == 0.0, 0.0, np.minimum(x[0], 0.0)))
    hi = np.where(t_lo == 1.0, x[1], np.where(t_hi == 0.0, 0.0, np.maximum(x[1], 0.0)))
    return lo, hi


def _pow(a, b):
    """a^b = exp(b log a) for a > 0; nothing known where a may be <= 0."""
    lo, hi = _exp(_mul(b, _log(a)))
    return _domain(lo, hi, a[0] <= 0.0)


def _constpow(a, b):
    """a^c for a constant c (CasADi's x**c): integer c by parity, any other c on a >= 0."""
    c = float(b[0].flat[0]) if b[0].size else 0.0
    if c == int(c) and abs(c) <= 1024:
        n = int(c)
        if n == 0:
            return np.ones_like(a[0]), np.ones_like(a[0])
        if n < 0:
            return _div((np.ones_like(a[0]), np.ones_like(a[0])), _constpow(a, (np.full_like(a[0], -n),) * 2))
        with np.errstate(over="ignore"):
            if n % 2:
                return _monotone(lambda v: v**n, a, k=4)
            m = _fabs(a)
            return np.maximum(_down(m[0] ** n, 4), 0.0), _up(m[1] ** n, 4)
    with np.errstate(all="ignore"):
        base = (np.maximum(a[0], 0.0), np.maximum(a[1], 0.0))
        lo, hi = _monotone(lambda v: v**c, base, increasing=c > 0)
    return _domain(np.maximum(lo, 0.0), hi, a[0] < 0.0 if c > 0 else a[0] <= 0.0)


def _add(a, b):
    return _sum_down(a[0] + b[0]), _sum_up(a[1] + b[1])


def _sub(a, b):
    return _sum_down(a[0] - b[1]), _sum_up(a[1] - b[0])


#: the operations the search bounds, by CasADi's code: (arity, interval function)
OPS = {
    ca.OP_ADD: (2, _add),
    ca.OP_SUB: (2, _sub),
    ca.OP_MUL: (2, _mul),
    ca.OP_DIV: (2, _div),
    ca.OP_NEG: (1, lambda a: (-a[1], -a[0])),
    ca.OP_INV: (1, lambda a: _div((np.ones_like(a[0]), np.ones_like(a[0])), a)),
    ca.OP_SQ: (1, _sq),
    ca.OP_TWICE: (1, lambda a: (2 * a[0], 2 * a[1])),
    ca.OP_SQRT: (1, _sqrt),
    ca.OP_POW: (2, _pow),
    ca.OP_CONSTPOW: (2, _constpow),
    ca.OP_EXP: (1, _exp),
    ca.OP_LOG: (1, _log),
    ca.OP_SIN: (1, lambda a: _periodic(np.sin, a, np.pi / 2)),
    ca.OP_COS: (1, lambda a: _periodic(np.cos, a, 0.0)),
    ca.OP_TAN: (1, _tan),
    ca.OP_ATAN: (1, lambda a: _monotone(np.arctan, a)),
    ca.OP_ATAN2: (2, _atan2),
    ca.OP_TANH: (1, lambda a: tuple(np.clip(v, -1.0, 1.0) for v in _monotone(np.tanh, a))),
    ca.OP_FABS: (1, _fabs),
    ca.OP_SIGN: (1, lambda a: (np.sign(a[0]), np.sign(a[1]))),
    ca.OP_FMIN: (2, lambda a, b: (np.minimum(a[0], b[0]), np.minimum(a[1], b[1]))),
    ca.OP_FMAX: (2, lambda a, b: (np.maximum(a[0], b[0]), np.maximum(a[1], b[1]))),
    ca.OP_LT: (2, lambda a, b: _boolean(a[1] < b[0], a[0] >= b[1])),
    ca.OP_LE: (2, lambda a, b: _boolean(a[1] <= b[0], a[0] > b[1])),
    ca.OP_EQ: (2, lambda a, b: _boolean((a[0] == a[1]) & (b[0] == b[1]) & (a[0] == b[0]),
                                        (a[1] < b[0]) | (b[1] < a[0]))),
    ca.OP_NE: (2, lambda a, b: _boolean((a[1] < b[0]) | (b[1] < a[0]),
                                        (a[0] == a[1]) & (b[0] == b[1]) & (a[0] == b[0]))),
    ca.OP_NOT: (1, lambda a: (1.0 - _truth(a)[1], 1.0 - _truth(a)[0])),
    ca.OP_AND: (2, lambda a, b: (np.minimum(_truth(a)[0], _truth(b)[0]), np.minimum(_truth(a)[1], _truth(b)[1]))),
    ca.OP_OR: (2, lambda a, b: (np.maximum(_truth(a)[0], _truth(b)[0]), np.maximum(_truth(a)[1], _truth(b)[1]))),
    ca.OP_IF_ELSE_ZERO: (2, _if_else_zero),
}

#: the operations' names, as a refusal lists them
SUPPORTED = sorted(OP_NAMES[k] for k in OPS)

#: the operations with a jump: where one of them may switch inside a box (its value there is not one number), g
#: is not continuous on the box and the mean-value form does not apply
JUMPS = {ca.OP_SIGN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR, ca.OP_IF_ELSE_ZERO}


def scalar_sx(g, name: str = "g") -> ca.Function:
    """``g`` as an SX Function of one dense vector input with one scalar output (an MX Function is expanded),
    refused by ``name`` otherwise."""
    if not isinstance(g, ca.Function):
        raise InputError(name, f"must be a casadi.Function of one vector input; got {type(g).__name__}")
    if g.n_in() != 1 or g.n_out() != 1:
        raise InputError(name, f"must have one input (the state) and one output; {g.name()} has {g.n_in()} inputs "
                               f"and {g.n_out()} outputs (fix the others with a closure: ca.Function('g', [x], "
                               "[expr]))")
    if g.numel_out(0) != 1 or not g.sparsity_in(0).is_dense() or g.size2_in(0) != 1:
        raise InputError(name, f"must map a dense column vector to one scalar; {g.name()} maps "
                               f"{g.size_in(0)} to {g.size_out(0)}")
    if not g.is_a("SXFunction"):
        try:
            g = g.expand()
        except RuntimeError as exc:
            raise InputError(name, f"cannot be expanded to scalar operations (SX): {str(exc).splitlines()[-1]}") \
                from None
    return g


class Enclosure:
    """Interval bounds of the SX function ``f`` (one vector input, any dense outputs flattened) over N boxes at once.

    ``bounds(lo, hi)`` with lo, hi of shape (N, n) returns (lower, upper) of shape (N, m), m the number of output
    entries.  An operation outside :data:`OPS` is refused by name when the enclosure is built.
    """

    def __init__(self, f: ca.Function, name: str = "g"):
        self.n = f.numel_in(0)
        self.m = f.numel_out(0)
        program, width = [], 0
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            ins, outs = list(f.instruction_input(k)), list(f.instruction_output(k))
            if op == ca.OP_INPUT:
                program.append(("input", outs[0], ins[1]))
            elif op == ca.OP_OUTPUT:
                program.append(("output", ins[0], outs[1]))
            elif op == ca.OP_CONST:
                program.append(("const", outs[0], f.instruction_constant(k)))
            elif op in OPS:
                arity, fn = OPS[op]
                program.append(("jump" if op in JUMPS else "op", outs[0], (fn, ins[:arity])))
            else:
                raise InputError(name, f"uses the operation {OP_NAMES.get(op, op)!r}, which the interval bounds do "
                                       f"not cover; supported: {', '.join(SUPPORTED)}")
            registers = ins[:1] if op == ca.OP_OUTPUT else outs[:1] + (ins if op in OPS else [])
            width = max([width, *registers])
        self.program, self.width = program, width + 1

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.bounds_and_jumps(lo, hi)[:2]

    def bounds_and_jumps(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, jumps): ``jumps`` marks the boxes where an operation of :data:`JUMPS` may switch."""
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        N = lo.shape[0]
        w: list = [None] * self.width
        out_lo, out_hi = np.zeros((N, self.m)), np.zeros((N, self.m))
        jumps = np.zeros(N, bool)
        for kind, r, arg in self.program:
            if kind == "input":
                w[r] = (lo[:, arg], hi[:, arg])
            elif kind == "const":
                w[r] = (np.full(N, arg), np.full(N, arg))
            elif kind in ("op", "jump"):
                fn, ins = arg
                w[r] = fn(*(w[i] for i in ins))
                if kind == "jump":
                    jumps |= w[r][0] != w[r][1]
            else:
                out_lo[:, arg], out_hi[:, arg] = w[r]
        bad = np.isnan(out_lo) | np.isnan(out_hi)
        return np.where(bad, -INF, out_lo), np.where(bad, INF, out_hi), jumps


class MeanValue:
    """The natural extension of g and its mean-value form g(c) + sum_i J_i(X) (X_i - c_i), c the box's centre,
    used only where g is continuous on the box (no operation of :data:`JUMPS` switches there; abs, min and max are
    Lipschitz, and the interval of their derivative holds every generalised gradient)."""

    def __init__(self, g: ca.Function, name: str = "g"):
        x = ca.SX.sym("x", g.numel_in(0))
        expr = g(x)
        self.g = Enclosure(g, name)
        self.J = Enclosure(ca.Function("dg", [x], [ca.jacobian(expr, x)]), name)

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, form) per box: the tighter of the two forms' bounds, form 0 natural, 1 mean value."""
        nlo, nhi, jumps = self.g.bounds_and_jumps(lo, hi)
        nlo, nhi = nlo[:, 0], nhi[:, 0]
        c = 0.5 * (lo + hi)
        glo, ghi = (v[:, 0] for v in self.g.bounds(c, c))
        Jlo, Jhi = self.J.bounds(lo, hi)
        dlo, dhi = _sum_down(lo - c), _sum_up(hi - c)
        plo, phi = _products(Jlo, Jhi, dlo, dhi)
        mlo = glo.copy()
        mhi = ghi.copy()
        for i in range(lo.shape[1]):
            mlo, mhi = _sum_down(mlo + plo[:, i]), _sum_up(mhi + phi[:, i])
        mlo, mhi = np.where(np.isnan(mlo) | jumps, -INF, mlo), np.where(np.isnan(mhi) | jumps, INF, mhi)
        form = (mhi < nhi).astype(int)
        return np.maximum(nlo, mlo), np.minimum(nhi, mhi), form
