"""What each parameter of a scenario means and what it must be: a one-line description, a unit
and a check for every key ``--set`` accepts.

A scenario module's ``SCHEMA`` holds the defaults (nested tables); its ``FIELDS`` maps every leaf's
dotted key (``gains.L1``, ``humans``) to a :class:`Field`. :func:`describe` joins the two, refusing a
leaf without a field or a field without a leaf, so that the descriptions cannot drift from the
parameters (``ricl scenarios NAME --describe`` prints the result). :func:`parse` runs every field's
check once, at the boundary, and returns the parameters as a :class:`Config`.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError

#: a field's check: (dotted key, value) -> None, raising InputError naming the key
Check = Callable[[str, object], None]


@dataclass(frozen=True)
class Field:
    """``unit``: SI unit of a number (``"1"``: dimensionless), or None for a choice, a flag, a table, or
    a matrix of mixed units (which ``doc`` then states).
    ``doc``: one line, with the thesis's equation where the parameter enters one.
    ``check``: what the value must be.  None: a quantity (a ``unit`` given) is checked by :func:`numeric` here, its
    range and shape where it is used, by the constructor the Python API calls too (a gains factory: one place per
    law's parameter); a field of no unit, by its nesting only (:func:`ricl.ocp.validate.nesting`)."""

    unit: str | None
    doc: str
    check: Check | None = None


def unused(cfg, table: str, defaults: dict, what: str, key: str, needed: str) -> None:
    """Refuse the table ``table`` set away from its ``defaults`` where the run does not read it (``cfg[key]`` is not
    ``needed``): its values would be ignored without a word.  ``what`` names what the table sets."""
    if cfg[key] != needed and plain(cfg.get(table, defaults)) != plain(defaults):
        raise InputError(table, f"sets the {what}, but {key} = {cfg[key]!r} here (set {key} = {needed!r} to use it)")


def positive(key: str, value) -> None:
    validate.positive(key, value)


def nonnegative(key: str, value) -> None:
    validate.positive(key, value, allow_zero=True)


def number(key: str, value) -> None:
    validate.number(key, value)


def integer(minimum: int, maximum: int | None = None) -> Check:
    """An integer >= ``minimum`` (and <= ``maximum``, a resource limit checked before any work)."""
    def check(key: str, value) -> None:
        v = validate.integer(key, value, minimum)
        if maximum is not None and v > maximum:
            raise InputError(key, f"must be at most {maximum} (a limit on the run's size); got {v}")
    return check


def vector(size: int | None = None) -> Check:
    """A finite vector (of ``size`` entries)."""
    def check(key: str, value) -> None:
        validate.vector(key, value, size)
    return check


def angles(size: int | None = None) -> Check:
    """A vector of joint angles (of ``size`` entries) within the controllers' physical range of an angle
    (:data:`ricl.controllers.specs.ANGLE`): beyond it the first step would refuse the measured q, not this key."""
    def check(key: str, value) -> None:
        from ricl.controllers.specs import ANGLE

        _within(key, validate.vector(key, value, size), ANGLE, "|angle|", "rad")
    return check


def pose() -> Check:
    """A unicycle's pose [x, y, theta] within the controllers' physical ranges (:data:`ricl.controllers.specs`
    POSITION, ANGLE): beyond them the first step would refuse the measured pose, not this key."""
    def check(key: str, value) -> None:
        from ricl.controllers.specs import ANGLE, POSITION

        v = validate.vector(key, value, 3)
        _within(key, v[:2], POSITION, "|x|, |y|", "m")
        _within(key, v[2:], ANGLE, "|theta|", "rad")
    return check


def _within(key: str, v: np.ndarray, limit: float, what: str, unit: str) -> None:
    if np.abs(v).max(initial=0.0) > limit:
        raise InputError(key, f"{what} at most {limit:g} {unit} (the controllers' physical range); got "
                              f"{float(np.abs(v).max()):.6g}")


def values(most: int) -> Check:
    """A list of at most ``most`` finite numbers (each is a run of its own: a limit on the run's size)."""
    def check(key: str, value) -> None:
        v = validate.vector(key, value)
        if v.size > most:
            raise InputError(key, f"at most {most} values (each is a run of its own); got {v.size}")
    return check


def numeric(key: str, value) -> None:
    """None (absent: computed), or finite real numbers of any shape: a number, a vector, a matrix; their kind,
    nesting and magnitude checked before a library reads them (:func:`ricl.ocp.validate.numbers`)."""
    if value is None:
        return
    a = validate.numbers(key, value)
    if not np.isfinite(a).all():
        raise InputError(key, f"must be finite; got {value!r:.80}")
    if np.abs(a).max() > validate.MAGNITUDE:
        raise InputError(key, f"magnitude {np.abs(a).max():.3g}; at most {validate.MAGNITUDE:g} (beyond, a law's "
                              "arithmetic overflows)")


def flag(key: str, value) -> None:
    if not isinstance(value, bool):
        raise InputError(key, f"must be true or false; got {value!r}")


def choice(*allowed: str, what: str = "") -> Check:
    """One of ``allowed``; ``what`` says what they mean."""
    names = ", ".join(repr(a) for a in allowed)
    expected = f"one of {names}" if len(allowed) > 2 else " or ".join(repr(a) for a in allowed)

    def check(key: str, value) -> None:
        if isinstance(value, list | dict) or value not in allowed:
            raise InputError(key, f"must be {expected}{what}; got {value!r}")
    return check


def names_among(*allowed: str) -> Check:
    """A name among ``allowed``, or a list of them (possibly empty)."""
    def check(key: str, value) -> None:
        for name in value if isinstance(value, list) else [value]:
            if not isinstance(name, str) or name not in allowed:
                raise InputError(key, f"entries must be among {', '.join(allowed)}; got {name!r}")
    return check


def optional(inner: Check) -> Check:
    """None, or what ``inner`` accepts."""
    return lambda key, value: None if value is None else inner(key, value)


def half_widths(n: int, most: float | None = None):
    """A check: ``n`` half-widths >= 0 (a region's box about 0), each at most ``most``."""
    def check(key: str, value) -> None:
        v = validate.vector(key, value, n) if n > 1 else np.atleast_1d(validate.number(key, value))
        if (v < 0).any():
            raise InputError(key, f"half-widths must be >= 0, got {value!r}")
        if most is not None and (v > most).any():
            raise InputError(key, f"at most {most:g} (a region check samples the box uniformly: a wider one "
                             f"leaves the states near 0 unsampled), got {value!r}")
    return check


def interval(key: str, value) -> None:
    """[low, high] with low <= high."""
    v = validate.vector(key, value, 2)
    if v[0] > v[1]:
        raise InputError(key, f"must be [low, high] with low <= high, got {value!r}")


class Config(dict):
    """A scenario's parameters after :func:`parse`: nested tables read by key (``cfg["gains"]["L1"]``)
    or by attribute (``cfg.gains.L1``), read-only; a (deep) copy is a plain document again, to be
    changed and parsed anew."""

    def __getattr__(self, name: str):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def _read_only(self, *args, **kwargs):
        raise TypeError("a parsed Config is read-only: change a copy (copy.deepcopy) and parse it again")

    __setitem__ = __delitem__ = update = setdefault = pop = popitem = clear = _read_only

    def __deepcopy__(self, memo) -> dict:
        return copy.deepcopy(plain(self), memo)

    def __reduce__(self):   # pickled (to report workers) as the parsed document it is
        return _config, (plain(self),)


def plain(value):
    """``value`` with every Config turned back into a dict."""
    return {k: plain(v) for k, v in value.items()} if isinstance(value, dict) else value


def _config(value):
    return Config({k: _config(v) for k, v in value.items()}) if isinstance(value, dict) else value


def parse(cfg: dict, fields: dict[str, Field]) -> Config:
    """Run every field's check on the resolved parameters ``cfg`` and return them as a
    :class:`Config`; a Config is returned as it is (its keys were checked at its boundary)."""
    if isinstance(cfg, Config):
        return cfg
    for key, f in fields.items():
        node = cfg
        for part in key.split("."):
            node = node[part]
        (f.check or (numeric if f.unit else validate.nesting))(key, node)
    return _config(cfg)


def resolve(defaults: dict, fields: dict[str, Field], sets=(), base: dict | None = None) -> Config:
    """``base`` (``defaults`` when None) with the ``--set`` assignments ``sets`` applied, merged onto ``defaults``
    (an unknown key refused by name) and parsed by ``fields``: every check runs here, before any work."""
    from ricl.verify import config

    cfg = copy.deepcopy(defaults if base is None else base)
    config.apply_sets(cfg, list(sets or []))
    return parse(config.merge(defaults, cfg), fields)


def leaves(schema: dict, prefix: str = "") -> dict:
    """{dotted key: default} for every leaf of ``schema`` (a list of tables, such as ``humans``, is a leaf)."""
    out = {}
    for key, value in schema.items():
        if isinstance(value, dict) and value:
            out.update(leaves(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def describe(schema: dict, fields: dict[str, Field]) -> dict[str, dict]:
    """{dotted key: {default, unit, description}} in the schema's order; raises KeyError naming the
    leaves without a field and the fields without a leaf."""
    defaults = leaves(schema)
    missing, stale = sorted(set(defaults) - set(fields)), sorted(set(fields) - set(defaults))
    if missing or stale:
        raise KeyError(f"parameters without a description: {missing}; descriptions without a parameter: {stale}")
    return {k: {"default": v, "unit": fields[k].unit, "description": fields[k].doc} for k, v in defaults.items()}


def pick(fields: dict[str, Field], schema: dict) -> dict[str, Field]:
    """The entries of ``fields`` that are leaves of ``schema`` (for a schema built from parts of others)."""
    keys = leaves(schema)
    return {k: f for k, f in fields.items() if k in keys}


#: the run's time base, shared by every scenario
RUN = {
    "dt": Field("s", "integration step of the fixed-step RK4 (and the controllers' sample period)", positive),
    "horizon": Field("s", "length of the simulated run", positive),
    "seed": Field(None, "seed of every random draw of the run (noise, initial weights)", integer(0)),
}
