"""The input tables of ``ricl lqr`` / ``ricl adp`` and the chapter-2 scenarios.

``[environment]`` kind, M, C, G (nested lists; a scalar is that multiple of I_n), x0, xdot0;
``[reference]`` U, V, z0; ``[weights]`` Q1, Q2, R; ``[adp]`` the fields of
:class:`ricl.controllers.adp.AdpSettings`.
"""

from __future__ import annotations

import numpy as np

from ricl.ocp import validate
from ricl.ocp.environment import KINDS, Environment
from ricl.ocp.errors import InputError
from ricl.ocp.interaction import InteractionProblem, Weights
from ricl.ocp.reference import Exosystem
from ricl.verify.schema import Field

SCHEMA = {
    "environment": {"kind": KINDS[0], "M": None, "C": 1.0, "G": 1.0, "x0": None, "xdot0": None},
    "reference": {"U": -0.5, "V": 1.0, "z0": 0.2},
    "weights": {"Q1": None, "Q2": 1.0, "R": 1.0},
    "adp": {"K0": None, "explore_time": None, "interval": 0.1, "exploration_scale": 1.0,
            "noise_std": 0.0, "tol": 1e-10, "max_iter": 20, "seed": 0, "dt": None,
            "estimator": "lstsq", "window": None},
}


#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    "environment.kind": Field(None, "'mass-damping-stiffness' (2.4) or 'damping-stiffness' (2.5)"),
    "environment.M": Field("kg", "mass M_E of (2.4) (a scalar is that multiple of I_n; none for (2.5))"),
    "environment.C": Field("N s/m", "damping C_E of (2.4)/(2.5)"),
    "environment.G": Field("N/m", "stiffness G_E of (2.4)/(2.5)"),
    "environment.x0": Field("m", "initial position x(0) (default V z0, on the reference)"),
    "environment.xdot0": Field("m/s", "initial velocity x'(0) (default 0; none for (2.5))"),
    "reference.U": Field("1/s", "exosystem matrix U of (2.17), z' = U z; must be Hurwitz"),
    "reference.V": Field("m", "output matrix V of (2.17), x_d = V z"),
    "reference.z0": Field("1", "exosystem initial state z(0)"),
    "weights.Q1": Field("1", "weight of x' in the cost (2.15) (none for (2.25))"),
    "weights.Q2": Field("1", "weight of x - x_d in the cost (2.15)/(2.25)"),
    "weights.R": Field("1", "weight of the force f in the cost (2.15)/(2.25)"),
    "adp.K0": Field(None, "initial stabilising gain, f = -K0 xi, N s/m on x' and N/m on x, z (default: unit damping "
                    "and stiffness about x_d)"),
    "adp.explore_time": Field("s", "length of Step 1, the exploration (default 2 s, or what (2.11) needs)"),
    "adp.interval": Field("s", "length of one data interval of (2.13)"),
    "adp.exploration_scale": Field("1", "multiplies the exploration signal nu of 2.3.1 (0: none)"),
    "adp.noise_std": Field(None, "std of Gaussian measurement noise on x [m], x' [m/s] and f [N], per sample"),
    "adp.tol": Field("1", "stop rule ||P_k - P_k-1||_F < tol of Step 3"),
    "adp.max_iter": Field("1", "most policy iterations (2.12)-(2.14)"),
    "adp.seed": Field(None, "seed of the measurement noise"),
    "adp.dt": Field("s", "RK4 step and sensor period of the world (default: from the loop's fastest mode)"),
    "adp.estimator": Field(None, "'lstsq' (point samples, as printed) or 'window' (ricl's averaged ends)"),
    "adp.window": Field("s", "averaging length of the 'window' estimator (default interval / 2)"),
}


def _dim(value) -> int:
    a = np.atleast_2d(np.asarray(value, dtype=object))
    return a.shape[0]


def _expand(value, n: int, m: int | None = None):
    """A scalar stands for that multiple of the identity (n x m)."""
    if value is not None and np.ndim(value) == 0:
        return float(value) * np.eye(n, m if m is not None else n)
    return value


def problem(cfg: dict) -> InteractionProblem:
    """Build the interaction problem of (2.16)-(2.19) or (2.25)-(2.27) from resolved tables."""
    def numeric(table):   # every entry a float array (None: absent), except the environment's kind
        return {k: v if k == "kind" or v is None else validate.numbers(f"{table}.{k}", v)
                for k, v in cfg[table].items()}

    e, r, w = (numeric(table) for table in ("environment", "reference", "weights"))
    kind = e["kind"]
    if kind not in KINDS:
        raise InputError("environment.kind", f"must be one of {', '.join(map(repr, KINDS))}; got {kind!r}")
    mass = kind == KINDS[0]
    if not mass and e["M"] is not None:
        raise InputError("environment.M", "not part of a damping-stiffness environment (2.5); remove it")
    e = dict(e, M=1.0 if mass and e["M"] is None else e["M"])
    try:
        keys = ["C", "G"] + (["M"] if mass else [])
        n = max(_dim(e[k]) for k in keys)
    except (TypeError, ValueError):
        raise InputError("environment", "M, C, G must be numbers or nested lists of numbers") from None
    M, C, G = (validate.matrix(f"environment.{k}", _expand(e[k], n), (n, n)) if e[k] is not None else None
               for k in ("M", "C", "G"))
    env = Environment(kind, C=C, G=G, M=M if mass else None)
    U = r["U"]
    m = n if np.ndim(U) == 0 else _dim(U)
    z0 = r["z0"]
    z0 = np.full(m, float(z0)) if np.ndim(z0) == 0 else z0
    ref = Exosystem(_expand(U, m), _expand(r["V"], n, m), z0)
    if not mass and w["Q1"] is not None:
        raise InputError("weights.Q1", "not part of the damping-stiffness cost (2.25); remove it")
    Q1 = (1.0 if w["Q1"] is None else w["Q1"]) if mass else None
    weights = Weights(Q2=w["Q2"], R=w["R"], Q1=Q1)
    return InteractionProblem(env, ref, weights, x0=e["x0"], xdot0=e["xdot0"])


def adp_settings(cfg: dict):
    """:class:`ricl.controllers.adp.AdpSettings` from the resolved ``[adp]`` table."""
    from ricl.controllers.adp import AdpSettings

    return AdpSettings(**cfg["adp"])
