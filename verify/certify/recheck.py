"""The recheck of a certificate: a second evaluator that shares no code with the search.

A certificate (:mod:`ricl.verify.certify`) claims g(x) < 0 (or <= 0) on a box minus a ball, and lists boxes that
cover that set, each with an upper bound of g on it.  This module checks both halves from the file alone:

- **the bounds**: g's expression graph (the serialized CasADi Function in the file) is evaluated over each box in
  interval arithmetic whose every endpoint is computed with arb ball arithmetic (python-flint: rigorous error
  bounds for +, -, *, /, sqrt, exp, log, sin, cos, tan, atan, tanh, ...) and rounded outward to a float; in the
  form the box names (the natural extension, or the mean-value form g(c) + J(X)(X - c) with J = dg/dx from
  CasADi's own derivative of the same graph).  The box holds if that upper bound is at most the box's ``bound``
  and the bound is < 0 (strict) or <= 0.
- **the cover**: every point of the region outside the ball lies in some box, decided exactly (rational
  arithmetic on the files' floats) by splitting the region at the boxes' faces.

Nothing here imports the search (:mod:`ricl.verify.certify.search`, :mod:`ricl.verify.certify.intervals`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np

from ricl.ocp.errors import InputError
from ricl.verify.config import decode, read_at_most

FORMAT = "ricl-certificate"


class Unreadable(Exception):
    """The file is not a certificate ricl can read (``ricl certify --recheck`` exits 2)."""


@dataclass
class Verdict:
    """``valid``, or the first reason it is not (``box``: the index of the first bad box, if one is to blame)."""

    valid: bool
    reason: str
    box: int | None = None
    boxes: int = 0


# -- interval arithmetic with arb endpoints ------------------------------------------------------
ARB = None


def _arb():
    """python-flint's arb at 80 bits, bound to :data:`ARB` for the rules below."""
    global ARB
    try:
        from flint import arb, ctx
    except ImportError as exc:   # python-flint is a dependency; a broken install says so
        raise Unreadable(f"the recheck needs python-flint (arb ball arithmetic): {exc}") from None
    ctx.prec = 80
    ARB = arb
    return arb
WHOLE = (-math.inf, math.inf)


def _lo(x) -> float:
    """A float <= every point of the arb ball ``x``: its lower end rounded to the nearest float, stepped down one
    ulp unless that float is the end exactly (an exact 0 stays 0, inside sqrt's and log's domains)."""
    end = x.lower()
    v = float(end)
    return math.nextafter(v, -math.inf) if math.isfinite(v) and not ARB(v) <= end else v


def _hi(x) -> float:
    """A float >= every point of the arb ball ``x`` (as :func:`_lo`, upward)."""
    end = x.upper()
    v = float(end)
    return math.nextafter(v, math.inf) if math.isfinite(v) and not ARB(v) >= end else v


def _finite(*intervals) -> bool:
    return all(math.isfinite(v) for iv in intervals for v in iv)


def _hull(values) -> tuple[float, float]:
    return min(_lo(v) for v in values), max(_hi(v) for v in values)


def _add(a, b):
    if not _finite(a, b):
        return WHOLE
    return _lo(ARB(a[0]) + ARB(b[0])), _hi(ARB(a[1]) + ARB(b[1]))


def _sub(a, b):
    if not _finite(a, b):
        return WHOLE
    return _lo(ARB(a[0]) - ARB(b[1])), _hi(ARB(a[1]) - ARB(b[0]))


def _mul(a, b):
    if not _finite(a, b):
        return WHOLE
    return _hull([ARB(x) * ARB(y) for x in a for y in b])


def _div(a, b):
    if not _finite(a, b) or b[0] <= 0.0 <= b[1]:
        return WHOLE
    return _hull([ARB(x) / ARB(y) for x in a for y in b])


def _sq(a):
    if not _finite(a):
        return (0.0, math.inf)
    ends = [ARB(a[0]) ** 2, ARB(a[1]) ** 2]
    lo = 0.0 if a[0] <= 0.0 <= a[1] else max(0.0, min(_lo(v) for v in ends))
    return lo, max(_hi(v) for v in ends)


def _increasing(fn, a, lo_domain=-math.inf):
    """A function increasing on its domain [lo_domain, inf): nothing is known where the box leaves it."""
    if not _finite(a) or a[0] < lo_domain:
        return WHOLE
    return _lo(fn(ARB(a[0]))), _hi(fn(ARB(a[1])))


def _log(a):
    if not _finite(a) or a[0] <= 0.0:
        return WHOLE if not _finite(a) or a[0] < 0.0 or a[1] <= 0.0 else (-math.inf, _hi(ARB(a[1]).log()))
    return _lo(ARB(a[0]).log()), _hi(ARB(a[1]).log())


def _contains(a, offset, period) -> bool:
    """Whether [a0, a1] may hold offset + k period for an integer k (decided rigorously, generously)."""
    k_lo = math.ceil(_lo((ARB(a[0]) - offset) / period))
    k_hi = math.floor(_hi((ARB(a[1]) - offset) / period))
    return k_hi >= k_lo


def _periodic(name, a):
    if not _finite(a):
        return (-1.0, 1.0)
    pi = ARB.pi()
    if _hi(ARB(a[1]) - ARB(a[0])) >= _lo(2 * pi):
        return (-1.0, 1.0)
    fn = (lambda x: x.sin()) if name == "sin" else (lambda x: x.cos())
    peak = pi / 2 if name == "sin" else ARB(0)
    lo, hi = _hull([fn(ARB(a[0])), fn(ARB(a[1]))])
    if _contains(a, peak, 2 * pi):
        hi = 1.0
    if _contains(a, peak + pi, 2 * pi):
        lo = -1.0
    return max(lo, -1.0), min(hi, 1.0)


def _tan(a):
    if not _finite(a) or _contains(a, ARB.pi() / 2, ARB.pi()):
        return WHOLE
    return _lo(ARB(a[0]).tan()), _hi(ARB(a[1]).tan())


def _atan2(y, x):
    pi = ARB.pi()
    if x[0] > 0:
        return _increasing(lambda v: v.atan(), _div(y, x))
    if y[0] > 0 or y[1] < 0:
        t = _increasing(lambda v: v.atan(), _div(x, y))
        if not _finite(t):
            return _lo(-pi), _hi(pi)
        side = pi / 2 if y[0] > 0 else -pi / 2
        return _lo(side - ARB(t[1])), _hi(side - ARB(t[0]))
    return _lo(-pi), _hi(pi)


def _fabs(a):
    if a[0] >= 0:
        return a
    if a[1] <= 0:
        return (-a[1], -a[0])
    return 0.0, max(-a[0], a[1])


def _sign(a):
    return (float(np.sign(a[0])), float(np.sign(a[1])))


def _truth(a) -> tuple[float, float]:
    if a[0] > 0 or a[1] < 0:
        return (1.0, 1.0)
    if a[0] == 0.0 and a[1] == 0.0:
        return (0.0, 0.0)
    return (0.0, 1.0)


def _decided(true: bool, false: bool) -> tuple[float, float]:
    return (1.0, 1.0) if true else (0.0, 0.0) if false else (0.0, 1.0)


def _if_else_zero(c, x):
    t = _truth(c)
    if t == (1.0, 1.0):
        return x
    if t == (0.0, 0.0):
        return (0.0, 0.0)
    return min(x[0], 0.0), max(x[1], 0.0)


def _pow(a, b):
    if not _finite(a, b) or a[0] <= 0.0:
        return WHOLE
    return _increasing(lambda v: v.exp(), _mul(b, _log(a)))


def _constpow(a, b):
    c = b[0]
    if c == int(c) and abs(c) <= 1024:
        n = int(c)
        if n == 0:
            return (1.0, 1.0)
        if n < 0:
            return _div((1.0, 1.0), _constpow(a, (float(-n), float(-n))))
        if not _finite(a):
            return WHOLE
        if n % 2:
            return _lo(ARB(a[0]) ** n), _hi(ARB(a[1]) ** n)
        m = _fabs(a)
        return max(0.0, _lo(ARB(m[0]) ** n)), _hi(ARB(m[1]) ** n)
    if not _finite(a) or a[0] < 0.0 or (c < 0 and a[0] <= 0.0):
        return WHOLE
    ends = [ARB(a[0]) ** ARB(c), ARB(a[1]) ** ARB(c)] if a[0] > 0 else [ARB(0), ARB(a[1]) ** ARB(c)]
    return max(0.0, min(_lo(v) for v in ends)), max(_hi(v) for v in ends)


_RULES = {
    "add": _add, "sub": _sub, "mul": _mul, "div": _div,
    "neg": lambda a: (-a[1], -a[0]),
    "inv": lambda a: _div((1.0, 1.0), a),
    "sq": _sq,
    "twice": lambda a: _mul((2.0, 2.0), a),
    "sqrt": lambda a: _increasing(lambda v: v.sqrt(), a, 0.0),
    "pow": _pow, "constpow": _constpow,
    "exp": lambda a: _increasing(lambda v: v.exp(), a),
    "log": _log,
    "sin": lambda a: _periodic("sin", a), "cos": lambda a: _periodic("cos", a), "tan": _tan,
    "atan": lambda a: _increasing(lambda v: v.atan(), a),
    "atan2": _atan2,
    "tanh": lambda a: (-1.0, 1.0) if not _finite(a) else _increasing(lambda v: v.tanh(), a),
    "fabs": _fabs, "sign": _sign,
    "fmin": lambda a, b: (min(a[0], b[0]), min(a[1], b[1])),
    "fmax": lambda a, b: (max(a[0], b[0]), max(a[1], b[1])),
    "lt": lambda a, b: _decided(a[1] < b[0], a[0] >= b[1]),
    "le": lambda a, b: _decided(a[1] <= b[0], a[0] > b[1]),
    "eq": lambda a, b: _decided(a[0] == a[1] == b[0] == b[1], a[1] < b[0] or b[1] < a[0]),
    "ne": lambda a, b: _decided(a[1] < b[0] or b[1] < a[0], a[0] == a[1] == b[0] == b[1]),
    "not": lambda a: {(1.0, 1.0): (0.0, 0.0), (0.0, 0.0): (1.0, 1.0)}.get(_truth(a), (0.0, 1.0)),
    "and": lambda a, b: (min(_truth(a)[0], _truth(b)[0]), min(_truth(a)[1], _truth(b)[1])),
    "or": lambda a, b: (max(_truth(a)[0], _truth(b)[0]), max(_truth(a)[1], _truth(b)[1])),
    "if_else_zero": _if_else_zero,
}
_CODES = {getattr(ca, "OP_" + name.upper()): name for name in _RULES}
#: operations with a jump: where one may switch inside a box, g is not continuous there (no mean-value form)
_JUMPS = {"sign", "lt", "le", "eq", "ne", "not", "and", "or", "if_else_zero"}
_ARITY = {name: _RULES[name].__code__.co_argcount for name in _RULES}


class Graph:
    """A scalar CasADi SX Function's instructions, evaluated over one box with :data:`_RULES`."""

    def __init__(self, f: ca.Function):
        _arb()
        self.steps = []
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), list(f.instruction_input(k)), list(f.instruction_output(k))
            if op == ca.OP_INPUT:
                self.steps.append(("in", outs[0], ins[1]))
            elif op == ca.OP_OUTPUT:
                self.steps.append(("out", ins[0], outs[1]))
            elif op == ca.OP_CONST:
                c = f.instruction_constant(k)
                self.steps.append(("const", outs[0], (c, c)))
            elif op in _CODES:
                name = _CODES[op]
                self.steps.append((name, outs[0], ins[:_ARITY[name]]))
            else:
                raise Unreadable(f"g uses an operation (CasADi code {op}) the recheck does not bound")
        self.n_out = f.numel_out(0)

    def __call__(self, lo, hi) -> list[tuple[float, float]]:
        return self.evaluate(lo, hi)[0]

    def evaluate(self, lo, hi) -> tuple[list[tuple[float, float]], bool]:
        """The output intervals, and whether an operation with a jump may switch inside the box."""
        w: dict[int, tuple[float, float]] = {}
        out = [WHOLE] * self.n_out
        jumps = False
        for kind, r, arg in self.steps:
            if kind == "in":
                w[r] = (float(lo[arg]), float(hi[arg]))
            elif kind == "const":
                w[r] = arg
            elif kind == "out":
                out[arg] = w[r]
            else:
                w[r] = _RULES[kind](*(w[i] for i in arg))
                jumps = jumps or (kind in _JUMPS and w[r][0] != w[r][1])
        return [WHOLE if any(math.isnan(v) for v in iv) else iv for iv in out], jumps


def upper_bound(g: Graph, dg: Graph, lo, hi, form: str) -> float:
    """The upper bound of g over the box [lo, hi] in ``form``: "natural" or "mean-value"."""
    natural, jumps = g.evaluate(lo, hi)
    if form == "natural":
        return natural[0][1]
    if jumps:   # g may jump inside the box: the mean-value theorem does not hold there
        return math.inf
    c = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]    # any point of the box serves
    total = g(c, c)[0]
    grad = dg(lo, hi)
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        step = (_lo(ARB(a) - ARB(c[i])), _hi(ARB(b) - ARB(c[i])))
        total = _add(total, _mul(grad[i], step))
    return total[1]


# -- the cover -------------------------------------------------------------------------------------
def _inside_ball(lo, hi, center, r2) -> bool:
    """Whether the box lies in the closed ball (its farthest corner within the radius; a centre entry None is a
    coordinate the distance leaves out), exactly."""
    far = sum(max((Fraction(a) - Fraction(c)) ** 2, (Fraction(b) - Fraction(c)) ** 2)
              for a, b, c in zip(lo, hi, center, strict=True) if c is not None)
    return far <= r2


def uncovered(lower, upper, boxes_lo: np.ndarray, boxes_hi: np.ndarray, exclude) -> tuple | None:
    """A sub-box of the region [lower, upper] that no box covers and the ball does not hold, or None: the region is
    split at the faces of the boxes that cut it (exact comparisons of the file's floats); in a coordinate the region
    fixes (lower = upper), a box covers what it holds."""
    center, r2 = (None, None) if exclude is None else (exclude[0], Fraction(exclude[1]) ** 2)
    stack = [(np.asarray(lower, float), np.asarray(upper, float), np.arange(boxes_lo.shape[0]))]
    while stack:
        lo, hi, cand = stack.pop()
        bl, bh = boxes_lo[cand], boxes_hi[cand]
        flat = lo == hi   # a coordinate the region fixes: a box meets the piece there if it holds that value
        meets = np.all(np.where(flat, (bl <= lo) & (bh >= hi), (bl < hi) & (bh > lo)), axis=1)
        cand, bl, bh = cand[meets], bl[meets], bh[meets]
        if np.any(np.all((bl <= lo) & (bh >= hi), axis=1)):
            continue
        if center is not None and _inside_ball(lo, hi, center, r2):
            continue
        if cand.size == 0:
            return lo, hi
        b_lo, b_hi = bl[0], bh[0]                             # a box that cuts this piece: split at its face
        d = int(np.flatnonzero((b_lo > lo) | (b_hi < hi))[0])
        cut = b_lo[d] if b_lo[d] > lo[d] else b_hi[d]
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[d], right_lo[d] = cut, cut
        stack.append((lo, left_hi, cand))
        stack.append((right_lo, hi, cand))
    return None


# -- the file --------------------------------------------------------------------------------------
def _vector(doc, key, n=None) -> list[float]:
    v = doc[key]
    if not isinstance(v, list) or not all(isinstance(x, int | float) and math.isfinite(x) for x in v):
        raise Unreadable(f"{key} must be a list of finite numbers")
    if n is not None and len(v) != n:
        raise Unreadable(f"{key} has {len(v)} entries, the region {n}")
    return [float(x) for x in v]


#: the largest certificate :func:`read` reads [bytes]: the search's default limit of 200,000 boxes writes about 100 MB
#: in 8 dimensions (about 500 bytes a box); more is refused before it is read whole (/dev/zero)
MAX_CERTIFICATE = 256 * 2**20


def read(path) -> dict:
    """The certificate at ``path`` as a dict, or :class:`Unreadable` saying why."""
    try:
        data = read_at_most(path, MAX_CERTIFICATE)
        if data is None:
            raise Unreadable(f"{path}: larger than {MAX_CERTIFICATE // 2**20} MB, more than any certificate the "
                             "search writes")
        doc = decode(data.decode("utf-8"), "json", "certificate")
    except InputError as exc:   # an integer too long, nesting too deep
        raise Unreadable(f"{path}: {exc.message}") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise Unreadable(f"{path}: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise Unreadable(f"{path}: not a ricl certificate (no \"format\": \"{FORMAT}\")")
    for key in ("region", "boxes", "function", "strict"):
        if key not in doc:
            raise Unreadable(f"{path}: no {key!r}")
    return doc


def check_document(doc: dict) -> Verdict:
    """Check a certificate's bounds and cover (see the module docstring)."""
    try:
        lower, upper = _vector(doc["region"], "lower"), None
        upper = _vector(doc["region"], "upper", len(lower))
        exclude = doc.get("exclude")
        if exclude is not None:
            center = exclude["center"]
            if not isinstance(center, list) or len(center) != len(lower) or not all(
                    c is None or (isinstance(c, int | float) and math.isfinite(c)) for c in center):
                raise Unreadable("exclude.center must list a finite number (or null) per coordinate")
            exclude = ([None if c is None else float(c) for c in center], float(exclude["radius"]))
            if not exclude[1] > 0:
                raise Unreadable("exclude.radius must be > 0")
        f = ca.Function.deserialize(doc["function"]["serialized"])
        boxes = doc["boxes"]
        if not isinstance(boxes, list):
            raise Unreadable("boxes must be a list")
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise Unreadable(f"unreadable field: {exc}") from None
    if f.n_in() != 1 or f.n_out() != 1 or f.numel_in(0) != len(lower) or f.numel_out(0) != 1:
        raise Unreadable(f"the function maps {f.size_in(0)} to {f.size_out(0)}; the region has {len(lower)} entries")
    if any(a > b for a, b in zip(lower, upper, strict=True)):
        return Verdict(False, "the region's lower corner exceeds its upper corner")
    strict = bool(doc["strict"])
    if not f.is_a("SXFunction"):
        f = f.expand()
    if doc.get("status") == "counterexample":
        return _check_counterexample(doc, f, lower, upper, exclude, strict)
    x = ca.SX.sym("x", len(lower))
    g, dg = Graph(f), Graph(ca.Function("dg", [x], [ca.jacobian(f(x), x)]))
    lo_all, hi_all = np.zeros((len(boxes), len(lower))), np.zeros((len(boxes), len(lower)))
    for i, box in enumerate(boxes):
        try:
            lo, hi = _vector(box, "lower", len(lower)), _vector(box, "upper", len(lower))
            bound, form = float(box["bound"]), box.get("form", "natural")
        except (KeyError, TypeError, ValueError) as exc:
            raise Unreadable(f"box {i}: {exc}") from None
        if form not in ("natural", "mean-value"):
            raise Unreadable(f"box {i}: form must be 'natural' or 'mean-value', got {form!r}")
        if not (bound < 0 if strict else bound <= 0):
            return Verdict(False, f"box {i}'s bound {bound!r} does not prove g {'<' if strict else '<='} 0", i,
                           len(boxes))
        u = upper_bound(g, dg, lo, hi, form)
        if not u <= bound:
            return Verdict(False, f"box {i} [{lo}, {hi}]: g may reach {u!r} there, above its bound {bound!r}",
                           i, len(boxes))
        lo_all[i], hi_all[i] = lo, hi
    gap = uncovered(lower, upper, lo_all, hi_all, exclude)
    if gap is not None:
        return Verdict(False, f"no box covers [{gap[0].tolist()}, {gap[1].tolist()}]"
                              f"{' outside the excluded ball' if exclude else ''}", None, len(boxes))
    return Verdict(True, f"{len(boxes)} boxes cover the region{' outside the ball' if exclude else ''} and each "
                         f"bound holds (g {'<' if strict else '<='} 0)", None, len(boxes))


def _check_counterexample(doc, f, lower, upper, exclude, strict) -> Verdict:
    """A counterexample's file claims g(x) >= 0 (strict) or > 0 at its point, inside the region, outside the ball."""
    x = _vector(doc, "counterexample", len(lower))
    if not all(a <= v <= b for a, v, b in zip(lower, x, upper, strict=True)):
        return Verdict(False, f"the counterexample {x} lies outside the region")
    if exclude is not None and _inside_ball(x, x, exclude[0], Fraction(exclude[1]) ** 2):
        return Verdict(False, f"the counterexample {x} lies in the excluded ball")
    v = Graph(f)(x, x)[0]
    if not (v[0] >= 0 if strict else v[0] > 0):
        return Verdict(False, f"at the counterexample {x}, g lies in [{v[0]!r}, {v[1]!r}]: not shown "
                              f"{'>=' if strict else '>'} 0")
    return Verdict(True, f"the counterexample holds: g({x}) in [{v[0]!r}, {v[1]!r}], {'>=' if strict else '>'} 0")


def point_value(doc_or_function, x) -> tuple[float, float]:
    """An interval (arb, rigorous) holding g(x) at the point ``x``: the counterexample's proof."""
    f = doc_or_function if isinstance(doc_or_function, ca.Function) else \
        ca.Function.deserialize(doc_or_function["function"]["serialized"])
    if not f.is_a("SXFunction"):
        f = f.expand()
    x = [float(v) for v in x]
    return Graph(f)(x, x)[0]
