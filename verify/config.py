"""Inputs: TOML/JSON files, ``--set dotted.key=value`` overrides, unknown keys refused.

A *schema* is a nested dict of defaults; every key a user may set appears in it (a default
of ``None`` means "optional, computed when absent").
"""

from __future__ import annotations

import copy
import json
import math

try:
    import tomllib
except ModuleNotFoundError:   # Python 3.10 (e.g. ROS 2 Humble): the same parser, as the tomli package
    import tomli as tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ricl.ocp.errors import InputError

#: the largest input file ricl reads [bytes]: a gain file or a scenario's parameters are a few kB; more is refused
#: before it is read whole (a 50 MB array, /dev/zero)
MAX_FILE = 16 * 2**20


def decode(text: str, kind: str, field: str):
    """``text`` parsed as TOML or JSON (``kind``); a too-long integer, too-deep nesting or (JSON) a key given twice
    in one object (TOML refuses that itself) refused by ``field``, as a malformed file is by the caller."""

    def once(pairs):
        table = dict(pairs)
        if len(table) < len(pairs):
            seen = set()
            twice = next(k for k, _ in pairs if k in seen or seen.add(k))
            raise InputError(field, f"the key {twice!r:.60} is given twice in one object; give it once")
        return table

    try:
        return tomllib.loads(text) if kind == "toml" else json.loads(text, object_pairs_hook=once)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, InputError):
        raise
    except RecursionError:
        raise InputError(field, "is nested too deeply (more than about 1000 levels of lists or tables)") from None
    except ValueError as exc:   # Python's limit on integer digits (sys.get_int_max_str_digits)
        raise InputError(field, f"holds a number ricl cannot read: {exc}".split("; use sys.")[0]) from None


def read_at_most(path: str | Path, limit: int) -> bytes | None:
    """The bytes of ``path``, or None where it holds more than ``limit``: a regular file, a pipe or a process
    substitution is read once, at most ``limit`` + 1 bytes (/dev/zero is not read whole)."""
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    return data if len(data) <= limit else None


def set_key(assignment: str) -> str:
    """The key of a ``KEY=VALUE`` assignment (``--set``), as :func:`apply_sets` compares keys."""
    return assignment.split("=", 1)[0].strip()


def load(path: str | Path) -> dict:
    """Read a TOML (``.toml``) or JSON (``.json``) file into a dict (at most :data:`MAX_FILE` bytes)."""
    path = Path(path)
    if path.is_dir():
        raise InputError("FILE", f"{path} is a folder; give a TOML or JSON file")
    if not path.exists():
        raise InputError("FILE", f"no such file: {path}")
    try:
        data = read_at_most(path, MAX_FILE)
    except OSError as exc:
        raise InputError("FILE", f"cannot read {path}: {exc.strerror or exc}") from None
    if data is None:
        raise InputError("FILE", f"{path} is larger than {MAX_FILE // 2**20} MB; ricl's input files are a few kB")
    try:
        text = data.decode("utf-8-sig")   # a byte-order mark (some Windows editors write one) is not content
    except UnicodeDecodeError as exc:
        raise InputError("FILE", f"{path} is not UTF-8 text (byte {exc.start}: {data[exc.start:exc.start + 1]!r}); "
                         "save it as UTF-8") from None
    try:
        data = decode(text, "json" if path.suffix == ".json" else "toml", "FILE")
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise InputError("FILE", f"{path} is not valid {'JSON' if path.suffix == '.json' else 'TOML'}: {exc}") from None
    if not isinstance(data, dict):
        raise InputError("FILE", "the top level must be a table")
    return data


def parse_value(text: str, field: str = "--set"):
    """A ``--set`` value: any TOML value (``1e-3``, ``[1.0, -0.3]``, ``{center = [1, 0]}``), else
    JSON (``[{"center": [1, 0]}]``), else a bare string; a list or table that is neither is refused, and so are a
    too-long integer and too-deep nesting (by ``field``, the key)."""
    try:
        return decode(f"v = {text}", "toml", field)["v"]
    except tomllib.TOMLDecodeError:
        pass
    try:
        return decode(text, "json", field)
    except json.JSONDecodeError:
        if text.lstrip()[:1] in "[{" and text.strip():
            raise InputError(field, f"value {text!r} is neither a TOML nor a JSON list/table") from None
        return text


def apply_set(data: dict, assignment: str) -> None:
    """Apply one ``dotted.key=value`` (list elements by index: ``humans.0.center``) in place."""
    if "=" not in assignment:
        raise InputError("--set", f"expected KEY=VALUE, got {assignment!r}")
    key, text = assignment.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise InputError("--set", f"malformed key {key!r}")
    node = data
    for i, part in enumerate(parts[:-1]):
        node = _child(node, part, ".".join(parts[: i + 1]), create=True)
    last = parts[-1]
    if not isinstance(node, dict | list):
        raise InputError(".".join(parts[:-1]), f"is a value, not a table: {key!r} cannot be set")
    if isinstance(node, list):
        node[_index(node, last, key)] = parse_value(text, key.strip())
    else:
        node[last] = parse_value(text, key.strip())


def apply_sets(data: dict, sets: list[str]) -> None:
    """Apply ``--set`` assignments in order; a key given twice is refused (the first would be lost)."""
    seen: dict[str, str] = {}
    for s in sets:
        key = set_key(s)
        if key in seen:
            raise InputError("--set", f"{key} is set twice ({seen[key]!r}, then {s!r}); give it once")
        seen[key] = s
        apply_set(data, s)


def _index(node: list, part: str, path: str) -> int:
    try:
        i = int(part)
        if i < 0 or part.strip() != str(i):   # no counting from the end, no "+1" or " 1"
            raise ValueError(part)
        node[i]
        return i
    except (ValueError, IndexError):
        raise InputError(path, f"index {part!r} out of range (list has {len(node)} entries)") from None


def _child(node, part, path, create):
    if isinstance(node, list):
        return node[_index(node, part, path)]
    if not isinstance(node, dict):
        raise InputError(path, "is not a table")
    if part not in node or node[part] is None:
        if not create:
            raise InputError(path, "missing")
        node[part] = {}
    return node[part]


def _numeric(value) -> bool:
    if isinstance(value, bool | str) or value is None:
        return False
    if isinstance(value, list | tuple):
        return bool(value) and all(_numeric(v) for v in value)
    return isinstance(value, int | float)


#: the magnitudes an input number may have (SI units): beyond them a run's arithmetic over- or
#: underflows (1e308 squared is inf) long before any physical meaning is reached; an integer
#: parameter (a seed, a count) may reach the int64 range
MAX_NUMBER, MIN_NUMBER, MAX_INTEGER = 1e12, 1e-15, 2**63 - 1


def _leaves(value):
    if isinstance(value, list | tuple):
        for v in value:
            yield from _leaves(v)
    else:
        yield value


def _shown(v) -> str:
    text = repr(v)
    return text if len(text) <= 24 else f"a {len(str(abs(v)))}-digit integer"


def check_numbers(path: str, value, integer: bool = False) -> None:
    """Every number in ``value`` (a number or a nested list) finite and within the input range:
    0 or MIN_NUMBER <= |x| <= MAX_NUMBER (an ``integer`` parameter: |x| <= MAX_INTEGER)."""
    for v in _leaves(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            continue
        if isinstance(v, int) and integer:
            if abs(v) > MAX_INTEGER:
                raise InputError(path, f"must be at most {MAX_INTEGER} in magnitude; got {_shown(v)}")
            continue
        if isinstance(v, float) and not math.isfinite(v):
            raise InputError(path, f"must be finite, got {value!r}")
        if abs(v) > MAX_NUMBER or (v != 0 and abs(v) < MIN_NUMBER):
            raise InputError(path, f"numbers must be 0 or between {MIN_NUMBER:g} and {MAX_NUMBER:g} in magnitude "
                             f"(SI units); got {_shown(v)}")


def conform(path: str, default, value):
    """``value`` if it is of the kind ``default`` is: finite numbers, a number or a (nested) list,
    where the default is numeric (a scalar may stand for kI, a list for a scalar in a problem of
    higher dimension); a string; a boolean; a list of tables, each key that the default's first
    table has checked the same way; anything where the default is None or a table.  Numbers
    anywhere are checked by :func:`check_numbers`.  Else an InputError naming it."""
    if default is None or isinstance(default, dict):
        if _numeric(value):
            check_numbers(path, value)
        return value
    if isinstance(default, bool):
        ok, what = isinstance(value, bool), "true or false"
    elif isinstance(default, str):
        ok, what = isinstance(value, str), "a string"
    elif isinstance(default, list) and default and all(isinstance(d, dict) for d in default):
        ok, what = isinstance(value, list) and all(isinstance(v, dict) for v in value), "a list of tables"
        for i, table in enumerate(value if ok else []):
            for key in [k for k in table if k in default[0]]:
                conform(f"{path}.{i}.{key}", default[0][key], table[key])
    elif _numeric(default):
        ok, what = _numeric(value), "a number or a (nested) list of numbers"
        if ok:
            check_numbers(path, value, integer=isinstance(default, int))
    else:
        return value
    if not ok:
        raise InputError(path, f"expected {what}, got {_shown(value) if isinstance(value, int) else repr(value)}")
    return value


@contextmanager
def within(table: str, keys) -> Iterator[None]:
    """Name a nested key by its path: an InputError raised inside for a key of ``table`` (e.g.
    ``L1`` from a gains factory) is re-raised as ``table.L1``, and one for ``gains`` (the factories'
    name for their parameters as a whole, e.g. values that do not fit together) as ``table``;
    other fields pass unchanged.  A field naming several keys (``M_D, C_D, G_D``) names each by its path."""
    try:
        yield
    except InputError as exc:
        if exc.field in keys:
            raise InputError(f"{table}.{exc.field}", exc.message) from None
        several = [k.strip() for k in exc.field.split(",")]
        if len(several) > 1 and all(k in keys for k in several):
            raise InputError(", ".join(f"{table}.{k}" for k in several), exc.message) from None
        if exc.field == "gains":
            raise InputError(table, exc.message) from None
        raise


def plain(value):
    """``value`` (a Python API caller's parameters) with NumPy's real numbers as Python's: a float or integer
    scalar as float or int, a real array as its nested list, so that they are read as a file's numbers are;
    what would be cast silently (booleans, complex, masked or text arrays) is left for the checks to refuse."""
    import numpy as np

    from ricl.ocp import validate

    validate.nesting("cfg", value)   # the walk below is then at most DEPTH deep

    def walk(v):
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [walk(x) for x in v]
        if isinstance(v, np.ndarray) and not np.ma.isMaskedArray(v) and v.dtype.kind in "iuf":
            return v.tolist()
        if isinstance(v, np.floating | np.integer):
            return v.item()
        return v

    return walk(value)


def merge(schema: dict, given: dict, prefix: str = "") -> dict:
    """Defaults of ``schema`` overridden by ``given``; a key not in ``schema`` is refused by name."""
    out = copy.deepcopy(schema)
    for key, value in given.items():
        path = f"{prefix}{key}"
        if key not in schema:
            allowed = ", ".join(sorted(schema)) or "(none)"
            raise InputError(path, f"unknown key; allowed here: {allowed}")
        if isinstance(schema[key], dict) and schema[key]:
            if not isinstance(value, dict):
                raise InputError(path, "must be a table")
            out[key] = merge(schema[key], value, path + ".")
        else:
            out[key] = conform(path, schema[key], value)
    return out


def resolve(schema: dict, file: str | Path | None = None, sets: list[str] | None = None) -> dict:
    """File (optional) merged onto the schema's defaults, then ``--set`` overrides, all checked."""
    data = load(file) if file is not None else {}
    data = merge(schema, data)
    apply_sets(data, sets or [])
    return merge(schema, data)


def differences(base: dict, cfg: dict, skip: tuple[str, ...] = (), prefix: str = "") -> list[str]:
    """The ``--set`` assignments (``dotted.key=JSON``) that turn ``base`` into ``cfg``: one per leaf
    (a value, a list, or a list of tables) that differs; keys under a prefix in ``skip`` left out."""
    out = []
    for key, value in cfg.items():
        path = f"{prefix}{key}"
        if any(path == s or path.startswith(s + ".") for s in skip):
            continue
        old = base.get(key) if isinstance(base, dict) else None
        if isinstance(value, dict) and isinstance(old, dict):
            out += differences(old, value, skip, path + ".")
        elif value != old:
            out.append(f"{path}={set_text(value)}")
    return out


def set_text(value) -> str:
    """``value`` as a ``--set`` value :func:`parse_value` reads back: a plain word bare, else JSON."""
    import re

    if isinstance(value, str) and re.fullmatch(r"[A-Za-z][A-Za-z0-9_\-]*", value) and value not in (
            "true", "false", "inf", "nan"):
        return value
    return json.dumps(value)
