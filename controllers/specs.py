"""One row per controller (docs/design.md, "Controllers are continuous-time systems"): what ``ricl.make`` builds,
what its ``step`` takes and returns, where the thesis states it, the theorem whose inequality ``ricl check
--region`` searches for it and the scenarios whose claims judge it.

The factory (:func:`ricl.controllers.make`, :func:`ricl.controllers.available`), ``ricl check``'s list of what a
plain check leaves out, the README's controller table and the tests' step-input parametrisation all read this
table; adding a controller is its law module and one row here.  Importing it imports no controller.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Input:
    """One measured input of ``step`` after t.

    Parameters
    ----------
    name : str
        Its keyword in ``step``.
    size : int
        Its length, for the controller made with its defaults.
    unit : str
        Its units (SI).
    symbol : str
        How the README writes it (default: ``name``).
    limit : float
        Its physical range: every entry's magnitude at most this, in its units.  ``step`` refuses a value beyond
        it (a sensor glitch) without touching the controller's state; ``controller.input_limits[name]`` changes
        it for one controller.
    """

    name: str
    size: int
    unit: str
    symbol: str = ""
    limit: float = float("inf")


@dataclass(frozen=True)
class Spec:
    """A controller's row.

    Parameters
    ----------
    name : str
        The name ``ricl.make`` takes.
    module, cls : str
        Where its class is.
    section : str
        The thesis's section or equations it implements.
    inputs : tuple of Input
        ``step``'s measured inputs after t (empty: the controller runs trials, not a loop).
    returns : str
        What ``step`` returns.
    dt : bool
        Whether ``step`` takes dt (it integrates a state over it).
    region : str or None
        The theorem whose inequality ``ricl check --region`` searches for it.
    scenarios : tuple of str
        The scenarios whose claims judge it.
    """

    name: str
    module: str
    cls: str
    section: str
    inputs: tuple = ()
    returns: str = ""
    dt: bool = True
    region: str | None = None
    scenarios: tuple = ()

    def takes(self) -> str:
        """``step``'s arguments as the README writes them: "t, q, q̇, f, x_r, dt → τ"."""
        args = ["t", *(i.symbol or i.name for i in self.inputs), *(["dt"] if self.dt else [])]
        return f"{', '.join(args)} → {self.returns}"


#: the physical ranges of the measured inputs (a mobile robot on a site of 10 km, joints wrapped a thousand times,
#: speeds of a fast robot, forces of a heavy arm): far beyond any robot's, so that only a glitch meets them
POSITION, ANGLE, SPEED, ACCELERATION, FORCE = 1e4, 1e4, 1e2, 1e4, 1e5
_POSE = Input("pose", 3, "m, m, rad", limit=POSITION)
_P_R, _Z_R = Input("p_r", 3, "m, m, rad", limit=POSITION), Input("z_r", 2, "m/s, rad/s", limit=SPEED)
_DYNAMIC = (_POSE, Input("z", 2, "m/s, rad/s", limit=SPEED), Input("z_c", 2, "m/s, rad/s", limit=SPEED),
            Input("zc_dot", 2, "m/s^2, rad/s^2", "ż_c", limit=ACCELERATION))
_ARM = (Input("q", 2, "rad", limit=ANGLE), Input("qd", 2, "rad/s", "q̇", limit=SPEED))

SPECS = {s.name: s for s in [
    Spec("impedance-adaptation", "ricl.controllers.impedance_adapter", "ImpedanceAdapter", "ch. 2, ADP (2.8)–(2.11)",
         (Input("xi", 3, "m/s, m, 1", "ξ", limit=POSITION), Input("f", 1, "N", limit=FORCE)), "f",
         scenarios=("ch2-mds", "ch2-mds-plausible")),
    Spec("adaptive-impedance", "ricl.controllers.impedance", "AdaptiveImpedanceController", "(3.25)–(3.35)",
         (*_ARM, Input("f", 2, "N", limit=FORCE), Input("x_r", 2, "m", limit=POSITION)), "τ", region="Theorem 1",
         scenarios=("ch3-ke110", "mj-ch3-experiment")),
    Spec("slotine-li", "ricl.controllers.slotine_li", "SlotineLiController", "2.3.1",
         (*_ARM, Input("q_d", 2, "rad", limit=ANGLE), Input("qd_d", 2, "rad/s", "q̇_d", limit=SPEED),
          Input("qdd_d", 2, "rad/s^2", "q̈_d", limit=ACCELERATION)),
         "τ", scenarios=("ch2-mds-arm",)),
    Spec("reference-adaptation", "ricl.controllers.reference_adaptation", "ReferenceAdaptation",
         "Algorithm 1, (3.18); `learner=` quadratic-model, cobyqa, bayesian, identified-model",
         returns="`run(trial)`: θ ↦ V(θ) → learning result (identified-model: θ ↦ the run's record, and "
                 "`run(trial, model=)`, e.g. `ricl.verify.parts.trial_model.TrialModel`)", dt=False,
         scenarios=("ch3-ke110", "mj-ch3-experiment")),
    Spec("kanayama", "ricl.controllers.tracking", "KanayamaController", "[77]", (_POSE, _P_R, _Z_R), "z_c", dt=False,
         scenarios=("ch4-tracking-kanayama",)),
    Spec("saturated-kinematic", "ricl.controllers.tracking", "SaturatedController", "(4.24)–(4.30)",
         (_POSE, _P_R, _Z_R), "z_c", region="Theorem 2", scenarios=("ch4-tracking", "mj-ch4-lumibot")),
    Spec("robust-dynamic", "ricl.controllers.robust_dynamic", "RobustDynamicController", "(4.39)–(4.40)",
         _DYNAMIC, "τ", region="Theorem 3", scenarios=("ch4-tracking", "mj-ch4-lumibot")),
    Spec("blf-kinematic", "ricl.controllers.tracking", "BarrierLyapunovController", "(5.9)–(5.17)",
         (_POSE, _P_R, _Z_R), "z_c", region="Theorem 4", scenarios=("ch5-kobuki", "mj-ch5-kobuki")),
    Spec("neural-dynamic", "ricl.controllers.neural_dynamic", "NeuralDynamicController", "(5.29)–(5.52)",
         _DYNAMIC, "τ", region="Theorem 5", scenarios=("ch5-sim",)),
    Spec("cbf-unicycle", "ricl.controllers.unicycle_cbf", "UnicycleSafetyFilter", "ricl, OSQP",
         (_POSE, Input("z_nom", 2, "m/s, rad/s", limit=SPEED)), "z (`filter(...)` for status, slack, time)", dt=False,
         scenarios=("cbf-keepout", "cbf-crowd")),
    Spec("cbf-arm", "ricl.controllers.arm_cbf", "ArmWorkspaceFilter", "ricl, OSQP",
         (*_ARM, Input("tau_nom", 2, "N m", "τ_nom", limit=FORCE), Input("f", 2, "N", limit=FORCE)), "τ", dt=False,
         scenarios=("cbf-arm",)),
    Spec("redundant-impedance", "ricl.controllers.redundant_impedance", "RedundantImpedanceController",
         "(3.25)–(3.35) read in joint space (any URDF arm, ≥ 3 joints)",
         (Input("q", 7, "rad", limit=ANGLE), Input("qd", 7, "rad/s", "q̇", limit=SPEED), Input("f", 3, "N", limit=FORCE),
          Input("x_r", 3, "m", limit=POSITION)), "τ",
         scenarios=("ch3-7dof", "cbf-arm-7dof")),
]}


def input_limits(cls: str) -> dict[str, float]:
    """{input: physical range} of the controller class named ``cls`` (its spec's inputs)."""
    for spec in SPECS.values():
        if spec.cls == cls:
            return {i.name: i.limit for i in spec.inputs}
    return {}


def readme_table() -> list[str]:
    """The README's controller table, a row per spec."""
    return ["| name | thesis | `step` takes → returns |", "|---|---|---|",
            *(f"| `{s.name}` | {s.section} | {s.takes() if s.inputs else s.returns} |" for s in SPECS.values())]
