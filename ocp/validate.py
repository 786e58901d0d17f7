"""One validation helper for every public entry point (shapes, finiteness, definiteness)."""

from __future__ import annotations

import math
import operator

import numpy as np

from .errors import InputError

#: the largest magnitude of a number ricl reads: beyond it a law's products overflow float64 (~1.8e308), and a
#: command or a factorisation would come out inf or NaN instead of an error naming the field
MAGNITUDE = 1e100
#: the deepest nesting of lists ricl reads (numpy's limit on an array's dimensions)
DEPTH = 32


def _huge(v) -> bool:
    """An integer beyond :data:`MAGNITUDE` (judged by its bits: printing or converting a 5000-digit one fails)."""
    return isinstance(v, int | np.integer) and not isinstance(v, bool) and int(v).bit_length() > 333


def _leaves(field: str, value) -> set[str]:
    """The kinds a float conversion would take silently ("bool", "complex", "masked", "text", "none") anywhere in a
    value and its (nested) lists, tuples, dicts and arrays, walked without recursion; nesting deeper than
    :data:`DEPTH` and integers beyond :data:`MAGNITUDE` are refused by ``field``."""
    kinds: set[str] = set()
    stack = [([value], 0)]
    while stack:
        items, depth = stack.pop()
        if depth > DEPTH:
            raise InputError(field, f"nested more than {DEPTH} levels deep; a number, a vector, a matrix or a "
                                    "table of them is expected")
        for v in items:
            if isinstance(v, list | tuple):
                stack.append((v, depth + 1))
            elif isinstance(v, dict):
                stack.append((list(v.values()), depth + 1))
            elif np.ma.isMaskedArray(v):
                kinds.add("masked")
            elif isinstance(v, np.ndarray):
                if v.dtype.kind == "O":
                    stack.append((v.ravel().tolist(), depth + 1))
                elif v.dtype.kind in "bcUS":
                    kinds.add({"b": "bool", "c": "complex"}.get(v.dtype.kind, "text"))
            elif _huge(v):
                raise InputError(field, f"an integer of about {int(int(v).bit_length() * 0.30103)} digits; at most "
                                        f"{MAGNITUDE:g} in magnitude")
            elif isinstance(v, bool | np.bool_):
                kinds.add("bool")
            elif isinstance(v, complex | np.complexfloating):
                kinds.add("complex")
            elif isinstance(v, str | bytes):   # "1.5" is text, though float() would read it
                kinds.add("text")
            elif v is None:   # NumPy reads it as NaN
                kinds.add("none")
    return kinds


def _largest(a: np.ndarray) -> float:
    """max |entry| of ``a`` (0 when empty, NaN when an entry is NaN); a tiny array through a Python list, where a
    numpy reduction costs more than the walk."""
    if a.size > 16:
        return float(abs(a).max())
    flat = a.ravel().tolist()
    if not all(map(math.isfinite, flat)):
        return math.nan if any(map(math.isnan, flat)) else math.inf
    return max(map(abs, flat), default=0.0)


def one_of(field: str, value, allowed, what: str = "") -> str:
    """``value`` if it is one of the names ``allowed`` (a text compared as such, not an array compared entry by
    entry or a list that cannot be hashed), else refused by ``field``.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : object
        The name given.
    allowed : iterable of str
        The names allowed.
    what : str, optional
        What the names are, for the message (default: "one of").
    """
    names = list(allowed)
    if not isinstance(value, str) or value not in names:
        shown = repr(value) if isinstance(value, str | int | float | type(None)) else f"a {type(value).__name__}"
        raise InputError(field, f"{what or 'must be one of'} {', '.join(names)}; got {shown:.80}")
    return value


def nesting(field: str, value) -> None:
    """Refuse by ``field``, before anything reads or prints ``value``, nesting deeper than :data:`DEPTH` and
    integers beyond :data:`MAGNITUDE` (where a repr or a float conversion would fail).

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : object
        A parameter as a caller gave it.
    """
    _leaves(field, value)


def real(field: str, value) -> None:
    """Refuse by ``field`` what a float conversion would take silently: a bool (True is not 1.0 here), complex
    numbers (their imaginary part would be dropped), a masked array (its mask would be ignored) and text.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : object
        The value about to be read as numbers.
    """
    if type(value) is float:   # the common case (a step's t, a gain): nothing to walk
        return
    kinds = _leaves(field, value)
    if "bool" in kinds:
        raise InputError(field, f"expected numbers, got a boolean ({value!r:.60}); write 1.0 or 0.0 if a number "
                                "is meant")
    if "masked" in kinds:
        raise InputError(field, "a masked array: its mask would be ignored; give the values themselves "
                                "(np.ma.filled, or drop the masked entries)")
    if "complex" in kinds:
        raise InputError(field, "complex values: ricl works with real numbers (the imaginary part would be dropped)")
    if "text" in kinds:
        raise InputError(field, f"text, not numbers ({value!r:.60})")
    if "none" in kinds:
        raise InputError(field, f"expected numbers, got None ({value!r:.60})")


def matrix(field: str, value, shape: tuple[int | None, int | None] | None = None, *,
           magnitude: float = MAGNITUDE) -> np.ndarray:
    """Return ``value`` as a finite 2-D float array; scalars become 1x1.

    ``shape`` entries that are ``None`` are free.  Raises :class:`InputError` naming ``field``.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : array_like
        A number or nested list of numbers.
    shape : tuple of (int or None), optional
        Required shape; ``None`` entries are free.
    magnitude : float, optional
        The largest |entry| allowed (default :data:`MAGNITUDE`; a direction, scaled before use, takes any).
    """
    if type(value) is np.ndarray and value.dtype == np.float64:   # nothing a float conversion would take silently
        a = value.copy()
    else:
        real(field, value)
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise InputError(field, f"expected a number or nested list of numbers ({exc})") from None
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a.reshape(1, -1) if shape is not None and shape[0] == 1 else a.reshape(-1, 1)
    if a.ndim != 2:
        raise InputError(field, f"expected a matrix (nested list), got {a.ndim} dimensions")
    big = _largest(a)   # NaN when an entry is NaN
    if not (big <= magnitude and big < math.inf):
        if not np.all(np.isfinite(a)):
            raise InputError(field, "contains NaN or infinite entries; all entries must be finite")
        raise InputError(field, f"an entry of magnitude {big:.3g}; at most {magnitude:g} (beyond, the law's "
                                "arithmetic overflows)")
    if shape is not None:
        rows, cols = shape
        if (rows is not None and a.shape[0] != rows) or (cols is not None and a.shape[1] != cols):
            want = f"{'any' if rows is None else rows}x{'any' if cols is None else cols}"
            raise InputError(field, f"expected shape {want}, got {a.shape[0]}x{a.shape[1]}")
    return a


def vector(field: str, value, size: int | None = None, *, broadcast: bool = False,
           magnitude: float = MAGNITUDE) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array of length ``size`` (if given); with
    ``broadcast`` a single number stands for ``size`` equal entries.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : array_like
        A number or list of numbers.
    size : int, optional
        Required length.
    broadcast : bool, optional
        Let a single number stand for ``size`` equal entries.
    magnitude : float, optional
        The largest |entry| allowed (:func:`matrix`).
    """
    if (type(value) is np.ndarray and value.ndim == 1 and value.dtype == np.float64
            and (size is None or value.size == size)
            and (all(map(math.isfinite, value.tolist())) if value.size <= 8 else np.isfinite(value).all())):
        return value.copy()   # the common case in a robot loop's step(): a short float vector, checked in Python
    a = matrix(field, value, magnitude=magnitude)
    if broadcast and size is not None and a.size == 1:
        a = np.full((size, 1), a.item())
    if min(a.shape) != 1:
        raise InputError(field, f"expected a vector, got shape {a.shape[0]}x{a.shape[1]}")
    a = a.ravel()
    if size is not None and a.size != size:
        raise InputError(field, f"expected {size} entries, got {a.size}")
    return a


def direction(field: str, value, size: int) -> np.ndarray:
    """A unit vector along the finite, non-zero ``value`` (scaled by its largest entry first, so that
    neither 1e300 nor 1e-300 entries over- or underflow the norm).

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : array_like
        A non-zero vector.
    size : int
        Required length.
    """
    v = vector(field, value, size, magnitude=math.inf)
    big = float(np.abs(v).max())
    if not big > 0:
        raise InputError(field, f"must be a non-zero {size}-vector (a direction), got {value!r}")
    u = v / big
    return u / np.linalg.norm(u)


def square(field: str, value, n: int | None = None) -> np.ndarray:
    """A finite square ``n x n`` matrix (a scalar stands for that multiple of I_n).

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : float or array_like
        A square matrix, or a scalar (that multiple of I_n).
    n : int, optional
        Required size.
    """
    a = matrix(field, value)
    if a.shape == (1, 1) and n is not None and n > 1:
        a = a[0, 0] * np.eye(n)
    if a.shape[0] != a.shape[1]:
        raise InputError(field, f"must be square, got {a.shape[0]}x{a.shape[1]}")
    if n is not None and a.shape[0] != n:
        raise InputError(field, f"expected {n}x{n}, got {a.shape[0]}x{a.shape[1]}")
    return a


def symmetric(field: str, a: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Check symmetry to ``rtol`` relative to the largest entry; return the symmetric part.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    a : (n, n) ndarray
        The matrix.
    rtol : float, optional
        Tolerance relative to the largest entry.
    """
    scale = max(1.0, _largest(a))
    asym = _largest(a - a.T)
    if not math.isfinite(scale) or not math.isfinite(asym):
        raise InputError(field, "has entries that are not finite (an overflow of the values given)")
    if asym > rtol * scale:
        raise InputError(field, f"must be symmetric; max |A - A^T| = {asym:.3g}")
    return a.copy() if asym == 0.0 else 0.5 * (a + a.T)


def _extreme_eigenvalues(a: np.ndarray) -> tuple[float, float]:
    """The smallest eigenvalue of the symmetric ``a`` and the largest magnitude of one."""
    from .dense import symmetric_eigenvalues

    lam = symmetric_eigenvalues(a) if a.shape != (1, 1) else a[0]   # ascending
    low, high = float(lam[0]), float(lam[-1])
    return low, max(-low, high)


def positive_semidefinite(field: str, a: np.ndarray) -> np.ndarray:
    """Symmetric with all eigenvalues >= -1e-12 * scale.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    a : (n, n) ndarray
        The matrix.
    """
    a = symmetric(field, a)
    low, big = _extreme_eigenvalues(a)
    if low < -1e-12 * max(1.0, big):
        raise InputError(field, f"must be positive semidefinite; smallest eigenvalue {low:.3g}")
    return a


def positive_definite(field: str, a: np.ndarray) -> np.ndarray:
    """Symmetric with all eigenvalues > 0.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    a : (n, n) ndarray
        The matrix.
    """
    a = symmetric(field, a)
    low, big = _extreme_eigenvalues(a)
    if low <= 1e-12 * max(1.0, big):
        raise InputError(field, f"must be positive definite (its smallest eigenvalue above 1e-12 times the largest "
                                f"magnitude, or 1e-12); smallest eigenvalue {low:.3g}, largest magnitude {big:.3g}")
    return a


def numbers(field: str, value) -> np.ndarray:
    """``value`` (a number or nested list of numbers, any shape, not empty) as a float array.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : array_like
        A number or nested list of numbers.
    """
    real(field, value)
    try:
        a = np.asarray(value, dtype=float) if not isinstance(value, bool | str) else np.empty(0)
    except (TypeError, ValueError, OverflowError):
        a = np.empty(0)
    if a.size == 0:
        raise InputError(field, f"expected a number or nested list of numbers, got {value!r}")
    return a


def number(field: str, value) -> float:
    """A finite scalar of any sign.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : float
        The number.
    """
    if isinstance(value, float) and abs(value) <= MAGNITUDE:   # (NaN fails it)
        return float(value)   # the common case in a robot loop (a Python or NumPy float)
    if not isinstance(value, bool | str):
        real(field, value)
    try:
        v = float(value) if not isinstance(value, bool | str) else None
    except (TypeError, ValueError, OverflowError):
        v = None
    if v is None or not np.isfinite(v):
        raise InputError(field, f"expected a finite number, got {value!r}")
    if abs(v) > MAGNITUDE:
        raise InputError(field, f"magnitude {abs(v):.3g}; at most {MAGNITUDE:g} (beyond, the law's arithmetic "
                                "overflows)")
    return v


def positive(field: str, value, *, allow_zero: bool = False) -> float:
    """A finite positive (or non-negative) scalar.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : float
        The number.
    allow_zero : bool, optional
        Accept 0.
    """
    real(field, value)
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(field, f"expected a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        allowed = ">= 0" if allow_zero else "> 0"
        raise InputError(field, f"must be finite and {allowed}, got {value!r}")
    if v > MAGNITUDE:
        raise InputError(field, f"magnitude {v:.3g}; at most {MAGNITUDE:g} (beyond, the law's arithmetic overflows)")
    return v


def clock(t, dt) -> tuple[float, float]:
    """A controller step's time ``t`` [s] (finite) and step ``dt`` [s] (finite, > 0).

    Parameters
    ----------
    t : float
        Time [s].
    dt : float
        Step [s].
    """
    return number("t", t), positive("dt", dt)


def step_arguments(t, dt, fields, state, bound: list | None = None) -> np.ndarray:
    """A compiled controller step's argument [t, dt, v_1, ..., v_k, state]: the clock checked as :func:`clock`,
    each named input ``(field, value, size)`` as :func:`vector` (finite, ``size`` entries) and, given ``bound``
    (one physical range per input entry, stacked), within it; the error names the first bad input.  Inputs that
    are already float arrays of their sizes (a robot loop's case) are checked together, in one pass over the
    stacked numbers.

    Parameters
    ----------
    t : float
        Time [s].
    dt : float
        Step [s], > 0.
    fields : sequence of (str, array_like, int)
        Each input's field name, value and size.
    state : (n,) ndarray
        The controller's own state, appended unchecked.
    bound : list of float, optional
        |entry| at most this, per input entry (a NaN or inf fails it too).
    """
    if (isinstance(t, float) and isinstance(dt, float) and dt > 0 and math.isfinite(t) and math.isfinite(dt)
            and all(type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (n,) for _, v, n in fields)):
        arg = np.concatenate([(t, dt), *(v for _, v, _ in fields), state])
        inputs = arg[2:arg.size - state.size].tolist()
        if (all(map(math.isfinite, inputs)) if bound is None
                else all(map(operator.le, map(abs, inputs), bound))):
            return arg
    arg = np.concatenate([clock(t, dt), *(vector(f, v, n) for f, v, n in fields), state])
    if bound is not None:
        at = 2
        for f, _, n in fields:
            in_range(f, arg[at:at + n], bound[at - 2])
            at += n
    return arg


def in_range(field: str, v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` when every entry's magnitude is at most ``limit`` (its physical range), else refused by ``field``
    as a glitch that left the controller's state untouched.

    Parameters
    ----------
    field : str
        The input's name, quoted in the error.
    v : ndarray
        The input's finite values.
    limit : float
        Its physical range, in its units.
    """
    if np.any(np.abs(v) > limit):
        raise InputError(field, f"{v.tolist()} is beyond its physical range |{field}| <= {limit:g} (in its units; a "
                                "sensor glitch?); the controller's state is untouched (a robot that really goes "
                                f"further: the controller's input_limits[{field!r}])")
    return v


#: the most fixed steps one simulated run may take (1e8 steps of a 12-state loop is 10 GB of trace)
MAX_STEPS = 10**8


def steps(field: str, duration, dt: float, multiple: int = 1) -> int:
    """Number of steps dt in ``duration`` (rounded to a multiple of ``multiple``), at least one.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    duration : float
        Length of the run [s], > 0.
    dt : float
        Step [s], > 0.
    multiple : int, optional
        The step count is rounded to a multiple of this.
    """
    d = positive(field, duration)
    ratio = d / dt / multiple
    if not ratio * multiple <= MAX_STEPS:   # also inf, when dt underflows the ratio
        raise InputError(field, f"{duration!r} s is {ratio * multiple:.3g} steps of dt = {dt:g} s; one run takes at "
                         f"most {MAX_STEPS:.0e} (hours of computing and gigabytes of trace)")
    n = int(round(ratio)) * multiple
    if n < 1:
        what = "one time step" if multiple == 1 else f"one recording interval ({multiple} steps)"
        raise InputError(field, f"must be at least {what} of dt = {dt:g} s; got {duration!r}")
    return n


#: the most memory one run's recorded trace may take (its signals come on top)
MAX_TRACE_BYTES = 2**28


def trace_size(field: str, samples: int, width: int, note: str = "") -> None:
    """Refuse a run that would record ``samples`` rows of ``width`` numbers beyond MAX_TRACE_BYTES, before it
    starts (``field``: the key that sets its length).

    Parameters
    ----------
    field : str
        The key that sets the run's length, quoted in an error.
    samples : int
        Rows the run would record.
    width : int
        Numbers per row.
    note : str, optional
        Advice appended to the error (e.g. a coarser option).
    """
    size = float(samples) * float(width) * 8.0
    if size > MAX_TRACE_BYTES:
        raise InputError(field, f"the run would record {samples:.3g} samples of {width} numbers ({size / 2**30:.3g} "
                         f"GiB; at most {MAX_TRACE_BYTES / 2**30:g} GiB){note}: shorten it, coarsen dt, or record "
                         "fewer samples")


def integer(field: str, value, minimum: int = 0) -> int:
    """An integer >= ``minimum``.

    Parameters
    ----------
    field : str
        The field name quoted in an error.
    value : int
        The number (a float with an integer value is accepted).
    minimum : int, optional
        Smallest value allowed.
    """
    nesting(field, value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if not (isinstance(value, float) and value.is_integer()):
            raise InputError(field, f"expected an integer >= {minimum}, got {value!r:.80}")
    v = int(value)
    if abs(v) > 2**63 - 1:
        raise InputError(field, "beyond 2**63 - 1 in magnitude; a count or a seed is expected")
    if v < minimum:
        raise InputError(field, f"expected an integer >= {minimum}, got {v}")
    return v
