"""One factory for every controller: ``make(name, **params)`` and ``available()``, over the rows of
:data:`ricl.controllers.specs.SPECS` (a controller's module is imported only when it is made)."""

from __future__ import annotations

import importlib
import inspect

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .specs import SPECS


def available() -> list[str]:
    """Names ``make`` accepts."""
    return sorted(SPECS)


def parameters(name: str) -> dict:
    """The parameters ``make(name, ...)`` accepts, with their defaults.

    Parameters
    ----------
    name : a controller's name, one of :func:`available`.

    Returns
    -------
    dict : parameter name -> default (None: required or unset); units and the thesis's values are in the
        class docstring (``help(make(name))``).
    """
    cls = _class(name)
    return {p.name: (None if p.default is inspect.Parameter.empty else p.default)
            for p in inspect.signature(cls).parameters.values()}


def _class(name: str):
    validate.one_of("controller", name, available(), "unknown controller; available:")
    spec = SPECS[name]
    return getattr(importlib.import_module(spec.module), spec.cls)


def make(name: str, **params):
    """Build the controller ``name``.

    Parameters
    ----------
    name : one of :func:`available` (e.g. "adaptive-impedance", "cbf-unicycle").
    **params : the controller's constructor parameters by name (:func:`parameters` lists them with their
        defaults; the class docstring gives their units); unknown or missing required ones are refused
        by name (:class:`ricl.InputError`).

    Returns
    -------
    The controller object, with ``step(...)`` for a robot loop (see its class).
    """
    cls = _class(name)
    signature = inspect.signature(cls).parameters
    allowed = [p for p in signature if p != "self"]
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise InputError(f"{name}.{unknown[0]}", f"unknown parameter; allowed: {', '.join(allowed)}")
    missing = [p for p in allowed if signature[p].default is inspect.Parameter.empty and p not in params]
    if missing:
        raise InputError(f"{name}.{missing[0]}", f"required (no default); required here: {', '.join(missing)}")
    for key, value in params.items():   # before a message prints it or a conversion overflows on it
        validate.nesting(key, value)
    return cls(**params)
