"""One factory for every controller: ``make(name, **params)`` and ``available()``."""

from __future__ import annotations

import importlib
import inspect

from ocp.errors import InputError

# name -> (module, class); modules are imported only when the controller is made
_REGISTRY: dict[str, tuple[str, str]] = {
    "impedance-adaptation": ("controllers.impedance_adapter", "ImpedanceAdapter"),
    "cbf-unicycle": ("controllers.unicycle_cbf", "UnicycleSafetyFilter"),
}


def available() -> list[str]:
    """Names ``make`` accepts."""
    return sorted(_REGISTRY)


def make(name: str, **params):
    """Build the controller ``name`` with keyword parameters; unknown parameters are refused by name."""
    if name not in _REGISTRY:
        raise InputError("controller", f"unknown controller {name!r}; available: {', '.join(available())}")
    module, cls_name = _REGISTRY[name]
    cls = getattr(importlib.import_module(module), cls_name)
    allowed = [p for p in inspect.signature(cls).parameters if p != "self"]
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise InputError(f"{name}.{unknown[0]}", f"unknown parameter; allowed: {', '.join(allowed)}")
    return cls(**params)
