"""Inputs: TOML/JSON files, ``--set dotted.key=value`` overrides, unknown keys refused.

A *schema* is a nested dict of defaults; every key a user may set appears in it (a default
of ``None`` means "optional, computed when absent").
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ricl.ocp.errors import InputError


def load(path: str | Path) -> dict:
    """Read a TOML (``.toml``) or JSON (``.json``) file into a dict."""
    path = Path(path)
    if not path.is_file():
        raise InputError("FILE", f"no such file: {path}")
    text = path.read_text()
    try:
        if path.suffix == ".json":
            data = json.loads(text)
        else:
            data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise InputError("FILE", f"{path} is not valid {'JSON' if path.suffix == '.json' else 'TOML'}: {exc}") from None
    if not isinstance(data, dict):
        raise InputError("FILE", "the top level must be a table")
    return data


def parse_value(text: str):
    """A ``--set`` value: any TOML value (``1e-3``, ``[1.0, -0.3]``, ``{center = [1, 0]}``), else
    JSON (``[{"center": [1, 0]}]``), else a bare string; a list or table that is neither is refused."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        if text.lstrip()[:1] in "[{" and text.strip():
            raise InputError("--set", f"value {text!r} is neither a TOML nor a JSON list/table") from None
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
        node[_index(node, last, key)] = parse_value(text)
    else:
        node[last] = parse_value(text)


def _index(node: list, part: str, path: str) -> int:
    try:
        i = int(part)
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


def _finite(value) -> bool:
    return all(_finite(v) for v in value) if isinstance(value, list | tuple) else math.isfinite(value)


def conform(path: str, default, value):
    """``value`` if it is of the kind ``default`` is: finite numbers, a number or a (nested) list,
    where the default is numeric (a scalar may stand for kI, a list for a scalar in a problem of
    higher dimension); a string; a boolean; a list of tables, each key that the default's first
    table has checked the same way; anything where the default is None.  Else an InputError
    naming it."""
    if default is None or isinstance(default, dict):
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
        if ok and not _finite(value):
            raise InputError(path, f"must be finite, got {value!r}")
    else:
        return value
    if not ok:
        raise InputError(path, f"expected {what}, got {value!r}")
    return value


@contextmanager
def within(table: str, keys) -> Iterator[None]:
    """Name a nested key by its path: an InputError raised inside for a key of ``table`` (e.g.
    ``L1`` from a gains factory) is re-raised as ``table.L1``, and one for ``gains`` (the factories'
    name for their parameters as a whole, e.g. values that do not fit together) as ``table``;
    other fields pass unchanged."""
    try:
        yield
    except InputError as exc:
        if exc.field in keys:
            raise InputError(f"{table}.{exc.field}", exc.message) from None
        if exc.field == "gains":
            raise InputError(table, exc.message) from None
        raise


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
    for s in sets or []:
        apply_set(data, s)
    return merge(schema, data)
