"""The input tables of ``ricl lqr`` / ``ricl adp`` and the chapter-2 scenarios.

An interaction problem of chapter 2: ``[environment]`` kind, M, C, G (nested lists; a scalar is that
multiple of I_n), x0, xdot0; ``[reference]`` U, V, z0; ``[weights]`` Q1, Q2, R.  Or a user's own LTI
plant (:class:`ricl.ocp.lti.LinearPlant`): ``[system]`` A, B, optional C, D, x0, with ``[weights]`` Q,
R (a scalar is that multiple of I).  Either way ``[adp]`` has the fields of
:class:`ricl.controllers.adp.AdpSettings`.
"""

from __future__ import annotations

import numpy as np

from ricl.controllers.adp import ESTIMATORS
from ricl.ocp import validate
from ricl.ocp.environment import KINDS, Environment
from ricl.ocp.errors import InputError
from ricl.ocp.interaction import InteractionProblem, Weights
from ricl.ocp.lti import LinearPlant
from ricl.ocp.reference import Exosystem
from ricl.verify.schema import Field, choice, integer, nonnegative, numeric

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
    "environment.kind": Field(None, "'mass-damping-stiffness' (2.4) or 'damping-stiffness' (2.5)", choice(*KINDS)),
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
                    "and stiffness about x_d)", numeric),
    "adp.explore_time": Field("s", "length of Step 1, the exploration (default 2 s, or what (2.11) needs)"),
    "adp.interval": Field("s", "length of one data interval of (2.13)"),
    "adp.exploration_scale": Field("1", "multiplies the exploration signal nu of 2.3.1 (0: none)"),
    "adp.noise_std": Field(None, "std of Gaussian measurement noise on x [m], x' [m/s] and f [N], per sample",
                           nonnegative),
    "adp.tol": Field("1", "stop rule ||P_k - P_k-1||_F < tol of Step 3"),
    "adp.max_iter": Field("1", "most policy iterations (2.12)-(2.14)"),
    "adp.seed": Field(None, "seed of the measurement noise", integer(0)),
    "adp.dt": Field("s", "RK4 step and sensor period of the world (default: from the loop's fastest mode)"),
    "adp.estimator": Field(None, "'lstsq' (point samples, as printed), 'window' (ricl's averaged ends) or 'overlap' "
                                 "(ricl's: averaged ends, rows over 2 intervals every half interval)",
                           choice(*ESTIMATORS)),
    "adp.window": Field("s", "averaging length of the 'window' and 'overlap' estimators (default interval / 2)"),
}


#: a user's LTI plant: the [system] and [weights] tables (the [adp] table as above)
SYSTEM_SCHEMA = {"system": {"A": None, "B": None, "C": None, "D": None, "x0": None},
                 "weights": {"Q": 1.0, "R": 1.0}, "adp": SCHEMA["adp"]}
SYSTEM_FIELDS = {
    "system.A": Field(None, "state matrix A of x' = A x + B u (nested lists, p x p)", numeric),
    "system.B": Field(None, "input matrix B (p x q)", numeric),
    "system.C": Field(None, "output matrix C of y = C x + D u (optional; r x p)", numeric),
    "system.D": Field(None, "feed-through D (optional, needs C; r x q)", numeric),
    "system.x0": Field(None, "initial state of the simulated exploration (default 0)", numeric),
    "weights.Q": Field(None, "state weight Q of the cost int x'Qx + u'Ru (p x p PSD; a scalar: that multiple of I)",
                       numeric),
    "weights.R": Field(None, "input weight R (q x q PD; a scalar: that multiple of I)", numeric),
    **{k: f for k, f in FIELDS.items() if k.startswith("adp.")},
}
#: the most states a [system] may have (the CARE and the learner's least squares grow as p^3 and p^6)
MAX_STATES = 50


#: the ``[adp]`` keys that are also the ``impedance-adaptation`` learner's parameters (a check file's ``[gains]``)
ADP_GAINS = ("K0", "explore_time", "interval", "exploration_scale", "noise_std", "tol", "max_iter")

#: the tables only ``ricl check`` reads, checked and then left alone by ``ricl lqr`` / ``ricl adp``
CHECK_TABLES = ("environment_range",)


def plant_document(doc: dict, field: str = "controller") -> dict:
    """One plant file for ``ricl lqr``, ``ricl adp`` and ``ricl check``: a ``ricl check`` document of the
    ``impedance-adaptation`` learner (``controller``, its ``[gains]``) read as the problem file, the gains that are
    ``[adp]`` keys moved there (a key given in both refused), the check-only tables checked and dropped."""
    doc = dict(doc)
    if "controller" in doc:
        if doc["controller"] != "impedance-adaptation":
            raise InputError(field, f"ricl lqr and ricl adp read an interaction problem: a check file of "
                                    f"{doc['controller']!r} is not one (only 'impedance-adaptation' is)")
        del doc["controller"]
        gains = doc.pop("gains", {})
        if not isinstance(gains, dict):
            raise InputError("gains", "must be a table")
        adp = doc.get("adp", {})
        if not isinstance(adp, dict):
            raise InputError("adp", "must be a table")
        for k in gains:
            if k not in ADP_GAINS:
                raise InputError(f"gains.{k}", f"not a learner parameter a plant file carries; allowed: "
                                               f"{', '.join(ADP_GAINS)}")
            if k in adp:
                raise InputError(f"gains.{k}", "given in [gains] and in [adp]: give it once")
        doc["adp"] = {**adp, **gains}
    for table in CHECK_TABLES:
        if table in doc:
            environment_range(doc[table])
            del doc[table]
    return doc


def environment_range(rng) -> dict:
    """``[environment_range]`` checked: factors [lo, hi], 0 < lo <= hi, on M, C and/or G; {key: (lo, hi)}."""
    if not isinstance(rng, dict):
        raise InputError("environment_range", "must be a table of factors [lo, hi] on M, C, G")
    bad = sorted(set(rng) - {"M", "C", "G"})
    if bad:
        raise InputError(f"environment_range.{bad[0]}", "allowed keys: M, C, G (factors [lo, hi] on the nominal)")
    out = {}
    for k, v in rng.items():
        validate.real(f"environment_range.{k}", v)
        lo, hi = (float(x) for x in v) if isinstance(v, (list, tuple)) and len(v) == 2 else (None, None)
        if lo is None or not 0 < lo <= hi:
            raise InputError(f"environment_range.{k}", f"must be [lo, hi] with 0 < lo <= hi; got {v!r}")
        out[k] = (lo, hi)
    return out


def resolve(file, sets) -> tuple[dict, InteractionProblem | LinearPlant]:
    """The input of ``ricl lqr`` / ``ricl adp``: the file (a plant file, or a ``ricl check`` file of the
    learner: :func:`plant_document`) and ``--set`` overrides resolved against the interaction schema, or against
    :data:`SYSTEM_SCHEMA` when they give a ``[system]`` table."""
    from ricl.verify import config

    doc = plant_document(config.load(file)) if file is not None else {}
    lti = "system" in doc or any(s.strip().startswith("system.") for s in sets or [])
    if lti:
        clash = sorted({"environment", "reference"} & set(doc))
        if clash:
            raise InputError(", ".join(["system", *clash]), "a [system] (your LTI plant) replaces [environment] and "
                             "[reference]; give one or the other")
    from ricl.verify.schema import parse

    tables, fields = (SYSTEM_SCHEMA, SYSTEM_FIELDS) if lti else (SCHEMA, FIELDS)
    cfg = config.merge(tables, doc)
    config.apply_sets(cfg, sets or [])
    cfg = parse(config.merge(tables, cfg), fields)   # every key's check, as a chapter-2 scenario's
    pr = problem(cfg)
    adp_settings(cfg)   # checked whichever command reads it: ricl lqr does not, but the file is one problem
    return cfg, pr


def system(cfg: dict) -> LinearPlant:
    """The :class:`LinearPlant` of resolved ``[system]`` and ``[weights]`` tables."""
    sy, w = cfg["system"], cfg["weights"]
    for key in ("A", "B"):
        if sy[key] is None:
            raise InputError(f"system.{key}", "missing: give the matrix as nested lists, e.g. A = [[0, 1], [-2, -3]]")
    A = validate.numbers("system.A", sy["A"])
    if A.ndim == 2 and A.shape[0] > MAX_STATES:
        raise InputError("system.A", f"at most {MAX_STATES} states (a limit on the run's size); got {A.shape[0]}")
    num = {k: None if v is None else validate.numbers(f"system.{k}", v) for k, v in sy.items()}
    if num["B"].ndim == 2 and num["B"].shape[1] > MAX_STATES:
        raise InputError("system.B", f"at most {MAX_STATES} inputs (columns; a limit on the run's size); got "
                                     f"{num['B'].shape[1]}")
    return LinearPlant(num["A"], num["B"], validate.numbers("weights.Q", w["Q"]), validate.numbers("weights.R", w["R"]),
                       num["C"], num["D"], num["x0"])


def _dim(value) -> int:
    a = np.atleast_2d(np.asarray(value, dtype=object))
    return a.shape[0]


def _expand(value, n: int, m: int | None = None):
    """A scalar stands for that multiple of the identity (n x m)."""
    if value is not None and np.ndim(value) == 0:
        return float(value) * np.eye(n, m if m is not None else n)
    return value


def problem(cfg: dict) -> InteractionProblem | LinearPlant:
    """Build the interaction problem of (2.16)-(2.19) or (2.25)-(2.27) from resolved tables (or, given a
    ``[system]`` table, the user's :class:`LinearPlant`)."""
    if "system" in cfg:
        return system(cfg)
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
