"""One factory for every controller: ``make(name, **params)`` and ``available()``."""

from __future__ import annotations

import importlib
import inspect

from ricl.ocp.errors import InputError

# name -> (module, class); modules are imported only when the controller is made
_REGISTRY: dict[str, tuple[str, str]] = {
    "impedance-adaptation": ("ricl.controllers.impedance_adapter", "ImpedanceAdapter"),         # chapter 2
    "adaptive-impedance": ("ricl.controllers.impedance", "AdaptiveImpedanceController"),        # chapter 3
    "redundant-impedance": ("ricl.controllers.redundant_impedance", "RedundantImpedanceController"),  # ch3, URDF
    "slotine-li": ("ricl.controllers.slotine_li", "SlotineLiController"),                        # 2.3.1
    "reference-adaptation": ("ricl.controllers.reference_adaptation", "ReferenceAdaptation"),   # chapter 3
    "kanayama": ("ricl.controllers.tracking", "KanayamaController"),                             # [77]
    "saturated-kinematic": ("ricl.controllers.tracking", "SaturatedController"),                 # chapter 4
    "robust-dynamic": ("ricl.controllers.robust_dynamic", "RobustDynamicController"),            # chapter 4
    "blf-kinematic": ("ricl.controllers.tracking", "BarrierLyapunovController"),                 # chapter 5
    "neural-dynamic": ("ricl.controllers.neural_dynamic", "NeuralDynamicController"),            # chapter 5
    "cbf-unicycle": ("ricl.controllers.unicycle_cbf", "UnicycleSafetyFilter"),                   # safety filter
    "cbf-arm": ("ricl.controllers.arm_cbf", "ArmWorkspaceFilter"),                               # safety filter
}


def available() -> list[str]:
    """Names ``make`` accepts."""
    return sorted(_REGISTRY)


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
    if name not in _REGISTRY:
        raise InputError("controller", f"unknown controller {name!r}; available: {', '.join(available())}")
    module, cls_name = _REGISTRY[name]
    return getattr(importlib.import_module(module), cls_name)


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
    return cls(**params)
