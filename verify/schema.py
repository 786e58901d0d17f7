"""What each parameter of a scenario means: a one-line description and a unit for every key
``--set`` accepts.

A scenario module's ``SCHEMA`` holds the defaults (nested tables); its ``FIELDS`` maps every leaf's
dotted key (``gains.L1``, ``humans``) to a :class:`Field`. :func:`describe` joins the two, refusing a
leaf without a field or a field without a leaf, so that the descriptions cannot drift from the
parameters. ``ricl scenarios NAME --describe`` prints the result.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """``unit``: SI unit of a number (``"1"``: dimensionless), or None for a choice, a flag, a table, or
    a matrix of mixed units (which ``doc`` then states).
    ``doc``: one line, with the thesis's equation where the parameter enters one."""

    unit: str | None
    doc: str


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
    "dt": Field("s", "integration step of the fixed-step RK4 (and the controllers' sample period)"),
    "horizon": Field("s", "length of the simulated run"),
    "seed": Field(None, "seed of every random draw of the run (noise, initial weights)"),
}
