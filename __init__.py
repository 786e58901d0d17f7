"""ricl: optimal and adaptive control of robots interacting with environments.

The everyday entry points are here; everything else is in the three sub-packages:

- :mod:`ricl.ocp`: CasADi models and optimal-control ground truth;
- :mod:`ricl.controllers`: the adaptive controllers, safety filters and their factory;
- :mod:`ricl.verify`: the thesis's claims, scenarios, reports and the ``ricl`` command.

Entry points (each is imported on first use, so ``import ricl`` loads neither CasADi, python-control
nor matplotlib):

- :func:`make`, :func:`available`, :func:`parameters`: build a controller by name (the factory);
- :func:`lqr`: the LQR ground truth of A, B, Q, R from the Riccati equation (2.21)-(2.22), with its
  residual and cross-checks (``ricl lqr``);
- :func:`adapt`: impedance adaptation by ADP on a simulated, learner-unknown environment, Steps 1-3
  of 2.2 (``ricl adp``);
- :func:`check`: the closed-form gain conditions of a controller (``ricl check``), from the same
  document a gain file holds;
- :func:`tune`: the nearest gains that pass every condition of :func:`check` (``ricl tune``);
- :func:`certify`: a proof that g(x) < 0 over a box (minus a ball), by interval branch and bound, as a
  certificate that ``ricl certify --recheck`` checks independently;
- :func:`scenario`, :func:`scenarios`: a built-in scenario by name (``resolve``, ``run``,
  ``summary``, ``claims``: ``ricl simulate`` / ``ricl verify``), and the list of their names;
- :func:`plot`: a scenario figure of a run, as a matplotlib Figure on the caller's backend;
- :class:`InputError`, :class:`NumericalError`: bad input (a ``ValueError`` naming the field) and
  numerical failure.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

# public name -> (module, attribute); resolved on first access (PEP 562)
_ENTRY_POINTS = {
    "make": ("ricl.controllers.factory", "make"),
    "available": ("ricl.controllers.factory", "available"),
    "parameters": ("ricl.controllers.factory", "parameters"),
    "lqr": ("ricl.ocp.riccati", "solve_care"),
    "adapt": ("ricl.verify.adp_world", "adapt"),
    "check": ("ricl.verify.gain_check", "check"),
    "certify": ("ricl.verify.certify", "certify"),
    "tune": ("ricl.verify.tune", "tune"),
    "scenario": ("ricl.verify.scenarios", "get"),
    "scenarios": ("ricl.verify.scenarios", "names"),
    "plot": ("ricl.verify.scenarios", "plot"),
    "InputError": ("ricl.ocp.errors", "InputError"),
    "NumericalError": ("ricl.ocp.errors", "NumericalError"),
}
_SUBPACKAGES = ("ocp", "controllers", "verify")

__all__ = ["__version__", "make", "available", "parameters", "lqr", "adapt", "check", "certify", "tune",
           "scenario", "scenarios", "plot", "InputError", "NumericalError"]

if TYPE_CHECKING:   # for IDEs and type checkers; at run time the names resolve lazily
    from ricl.controllers.factory import available, make, parameters
    from ricl.ocp.errors import InputError, NumericalError
    from ricl.ocp.riccati import solve_care as lqr
    from ricl.verify.adp_world import adapt
    from ricl.verify.certify import certify
    from ricl.verify.gain_check import check
    from ricl.verify.scenarios import get as scenario
    from ricl.verify.scenarios import names as scenarios
    from ricl.verify.scenarios import plot
    from ricl.verify.tune import tune


def __getattr__(name: str):
    if name in _ENTRY_POINTS:
        module, attribute = _ENTRY_POINTS[name]
        value = getattr(importlib.import_module(module), attribute)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:
        return importlib.import_module(f"ricl.{name}")
    raise AttributeError(f"module 'ricl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_ENTRY_POINTS, *_SUBPACKAGES])
