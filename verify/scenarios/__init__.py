"""The built-in scenarios: name -> chapter, description, parameters, and the module that runs it.

A scenario module provides ``SCHEMA`` (defaults), ``run(cfg)``, ``summary(run)``, ``trace(run)``, ``CLAIMS``,
``FIGURES`` (the "module:TABLE"s of :mod:`ricl.verify.figures` that draw its runs), ``FIELDS`` (what each
parameter means, with its unit: :mod:`ricl.verify.schema`), ``gain_documents(cfg)`` (the ``ricl check``
documents of its controllers) and, optionally, ``SWEEP_VARY`` (the keys ``ricl report --sweep`` varies).
Modules are imported only when used.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from ricl.ocp.errors import InputError
from ricl.verify import config, schema


@dataclass(frozen=True)
class Scenario:
    name: str
    chapter: int | str  # the thesis chapter, or "cbf" for the safety filters (no chapter of the thesis)
    description: str
    module: str   # the module of this package that runs it (``ricl.verify.scenarios.<module>``)
    overrides: dict = field(default_factory=dict)

    def _mod(self):
        return importlib.import_module(f"{__name__}.{self.module}")

    def parameters(self) -> dict:
        """Every key ``--set`` accepts, with this scenario's defaults."""
        return config.merge(self._mod().SCHEMA, self.overrides)

    def fields(self) -> dict:
        """What each dotted key means (:class:`ricl.verify.schema.Field`, with its check)."""
        return self._mod().FIELDS

    def describe(self) -> dict[str, dict]:
        """Every key ``--set`` accepts, dotted, with its default, unit and one-line description."""
        return schema.describe(self.parameters(), self._mod().FIELDS)

    def resolve(self, sets: list[str] | None = None) -> schema.Config:
        """The defaults with ``--set`` overrides applied, merged onto the schema (unknown keys refused)
        and parsed: every field's check runs here, before any work."""
        return schema.resolve(self._mod().SCHEMA, self._mod().FIELDS, sets, self.parameters())

    def run(self, cfg: dict | None = None, controller=None):
        """The run of ``cfg``: :meth:`resolve`'s Config, or a plain (nested) dict of overrides of this scenario's
        defaults (``{"dt": 0.002, "gains": {"L1": 2.0}}``; an unknown key or a bad value is refused by name), or
        None for the defaults.  ``controller``: a user's controller object in place of the scenario's own law (the
        scenarios of :meth:`takes_controller`; the claims about the thesis's law then fail their precondition,
        saying so).  The result is tagged with this scenario's name, so that :func:`ricl.plot` finds its
        figures."""
        if cfg is None:
            cfg = self.resolve()
        elif not isinstance(cfg, schema.Config):
            if not isinstance(cfg, dict):
                raise InputError("cfg", f"must be a dict of parameters (see ricl.scenario({self.name!r})"
                                        f".parameters()) or None for the defaults, got {type(cfg).__name__}")
            cfg = schema.parse(config.merge(self.parameters(), config.plain(cfg)), self._mod().FIELDS)
        if controller is None:
            result = self._mod().run(cfg)
        elif not self.takes_controller():
            raise InputError("controller", f"{self.name} runs its own law; a user's controller runs in "
                                           f"{', '.join(n for n in SCENARIOS if SCENARIOS[n].takes_controller())}")
        else:
            result = self._mod().run(cfg, controller=controller)
        try:
            result.scenario_name = self.name
        except AttributeError:   # a result that takes no attributes: ricl.plot then needs scenario=
            pass
        return result

    def takes_controller(self) -> bool:
        """Whether a user's controller can run in this scenario (its module's ``run`` takes ``controller``)."""
        import inspect

        return "controller" in inspect.signature(self._mod().run).parameters

    def summary(self, result) -> dict:
        return self._mod().summary(result)

    def claims(self, result, only: str | None = None, certify: dict | None = None):
        """The verdicts of the claims that apply to ``result`` (``only``: of that claim id alone; ``certify``: the
        certifier's options, for the region claims, :meth:`ricl.verify.claims.Claim.evaluate`)."""
        from ricl.verify.claims import evaluate

        return evaluate([c for c in self._mod().CLAIMS if only is None or c.id == only], result, self.parameters(),
                        certify)

    def trace(self, result):
        """The run as one :class:`ricl.ocp.simulate.Trace` (for ``ricl simulate --out``)."""
        return self._mod().trace(result)

    def figures(self) -> dict:
        """{name: run -> Figure} of the scenario's module's ``FIGURES`` ("module:TABLE" of
        :mod:`ricl.verify.figures`, imported here: matplotlib only when a figure is asked for)."""
        out = {}
        for ref in self._mod().FIGURES:
            module, _, table = ref.partition(":")
            out.update(getattr(importlib.import_module(f"ricl.verify.figures.{module}"), table))
        return out

    def caption(self, name: str) -> dict:
        """Figure ``name``'s caption: ``title``, ``look`` (what to look for) and ``thesis`` (the thesis figure it
        reproduces, the kind of thesis figure it is for a scenario of ricl's own, or "ricl, no thesis figure")."""
        from ricl.verify.figures.plotting import Caption

        c = getattr(self.figures()[name], "caption", None) or Caption(name.replace("_", " "), "")
        mine = THESIS_FIGURES.get(self.name, {}).get(name)
        thesis = (mine if mine else f"ricl's scenario; the thesis draws this for its own cases in {c.thesis}"
                  if c.thesis else "ricl, no thesis figure")
        return {"title": c.title, "look": c.look, "thesis": thesis}

    def draw(self, result, name: str):
        """Figure ``name`` of ``result`` with its title, or None where the run has no such part (a filter that is
        off)."""
        from ricl.verify.figures.plotting import titled

        fig = self.figures()[name](result)
        return None if fig is None else titled(fig, f"{self.name}: {self.caption(name)['title']}")

    def figure(self, result, name: str):
        """The figure ``name`` (one of :meth:`figures`) of a run of this scenario, as a matplotlib Figure drawn
        on the caller's backend, titled (its caption: :meth:`caption`)."""
        figures = self.figures()
        if name not in figures:
            raise InputError("figure", f"{self.name} draws {', '.join(figures)}; got {name!r}")
        fig = self.draw(result, name)
        if fig is None:
            raise InputError("figure", f"{name!r} is not drawn for this run of {self.name} (a part it does not have, "
                                       "e.g. a filter that is off)")
        return fig

    def gain_documents(self, cfg: dict) -> list[dict]:
        """The ``ricl check`` documents of the scenario's controllers, from its resolved parameters."""
        return self._mod().gain_documents(cfg)

    def sweep_vary(self) -> dict | None:
        """What ``ricl report --sweep`` varies by default (None: the scenario gets no robustness section)."""
        return getattr(self._mod(), "SWEEP_VARY", None)


#: the thesis figure each figure of a thesis scenario reproduces (scenario -> figure name -> thesis figure)
THESIS_FIGURES = {
    "ch2-mds": {"position": "Fig. 2.3", "force": "Fig. 2.4", "gain_error": "Fig. 2.5"},
    "ch2-mds-q10": {"position": "Fig. 2.7", "force": "Fig. 2.8", "gain_error": "Fig. 2.9"},
    "ch2-ds": {"position": "Fig. 2.10", "force": "Fig. 2.11", "gain_error": "Fig. 2.12"},
    "ch2-mds-arm": {"position": "Fig. 2.3 (with the arm inside)", "tracking": "Fig. 2.6"},
    "ch3-ke110": {"actual": "Fig. 3.2(a)", "reference": "Fig. 3.2(b)", "force": "Fig. 3.3", "cost": "Fig. 3.4"},
    "ch3-ke300": {"actual": "Fig. 3.5(a)", "reference": "Fig. 3.5(b)"},
    "ch3-ke10": {"actual": "Fig. 3.6(a)", "reference": "Fig. 3.6(b)"},
    "ch3-q100": {"actual": "Fig. 3.7(a)", "reference": "Fig. 3.7(b)"},
    "ch3-r100": {"actual": "Fig. 3.8(a)", "reference": "Fig. 3.8(b)"},
    "ch3-experiment": {"actual": "Fig. 3.10(a) (the experiment, simulated)", "reference": "Fig. 3.10(b)",
                       "force": "Fig. 3.11", "cost": "Fig. 3.12"},
    "ch3-trends": {"paths": "Figs. 3.2, 3.5-3.8 (their equilibrium iterates, side by side)"},
    "ch4-tracking": {"trajectory": "Fig. 4.7", "tracking_error": "Fig. 4.8", "velocities": "Fig. 4.9",
                     "parameters": "Fig. 4.10"},
    **{f"ch4-keepout-a{t}": {"paths": f"Fig. 4.11 (alpha = {a})"} for t, a in
       (("0", "0"), ("05", "0.5"), ("1", "1"), ("2", "2"))},
    "ch4-keepout-alpha": {"paths": "Fig. 4.11"},
    "ch4-follow": {"paths": "Fig. 4.12"},
    "mj-ch4-lumibot": {"paths": "Fig. 4.11 (alpha = 1), on MuJoCo"},
    "ch5-sim": {"paths": "Fig. 5.1", "tracking": "Fig. 5.2", "weights": "Fig. 5.3", "velocities": "Fig. 5.4"},
    "ch5-kobuki": {"paths": "Fig. 5.6", "velocities": "Fig. 5.7"},
    "ch5-kobuki-unconstrained": {"paths": "Fig. 5.8", "velocities": "Fig. 5.9"},
    "mj-ch5-kobuki": {"paths": "Fig. 5.6, on MuJoCo", "velocities": "Fig. 5.7, on MuJoCo"},
}

def plot(result, name: str, scenario: str | None = None):
    """A figure of a scenario's run, titled, drawn on the caller's backend (a notebook shows it inline).

    Parameters
    ----------
    result : a run, ``ricl.scenario(NAME).run(...)``.
    name : the figure's name, one the scenario draws (``ricl.scenario(NAME).figures()`` lists them, e.g.
        "paths" for the mobile-robot scenarios).
    scenario : the scenario's name when ``result`` does not carry it.

    Returns
    -------
    matplotlib.figure.Figure
    """
    name_of = scenario or getattr(result, "scenario_name", None)
    if name_of is None:
        raise InputError("scenario", "name the scenario the result comes from, e.g. ricl.plot(result, 'paths', "
                                     "scenario='ch5-kobuki')")
    return get(name_of).figure(result, name)


# cbf-crowd: ricl.verify.cbf.crowd(10, seed=4), written out so that every human is a --set path
_CROWD = [{"center": list(c), "velocity": list(v), "Q": 1.0, "radius": 0.45, "enter_radius": None} for c, v in (
    ((1.177, 1.406), (0.014, 0.048)),
    ((1.505, 0.97), (-0.0468, 0.0176)),
    ((2.19, 0.731), (0.0253, 0.0431)),
    ((2.332, 1.071), (-0.0334, -0.0372)),
    ((3.043, 0.679), (0.05, -0.0007)),
    ((3.451, -0.46), (0.05, -0.002)),
    ((4.121, -0.267), (0.05, 0.0001)),
    ((4.37, -0.427), (-0.0483, 0.0129)),
    ((5.149, -1.293), (0.0294, -0.0405)),
    ((5.518, -0.562), (-0.0082, -0.0493)),)]

# Thesis-matching: everything has settled 1 s after exploration, so a 6 s horizon shows it all.
_THESIS_MDS = {"environment": {"kind": "mass-damping-stiffness", "M": 0.01, "C": 0.01, "G": 1.0},
               "reference": {"U": -18.0, "V": 1.0, "z0": 0.2}, "horizon": 6.0}
_THESIS_DS = {"environment": {"kind": "damping-stiffness", "M": None, "C": 0.001, "G": 1.0},
              "reference": {"U": -18.0, "V": 1.0, "z0": 0.2}, "horizon": 6.0}
_PLAUSIBLE = {"reference": {"U": -0.5, "V": 1.0, "z0": 0.2}}

SCENARIOS = {s.name: s for s in [
    Scenario("ch2-mds", 2, "2.3.2 case 1: mass-damping-stiffness environment fitted to the thesis's "
             "printed gains (M=C=0.01, G=1, U=-18), Q1=Q2=R=1", "ch2",
             {**_THESIS_MDS, "weights": {"Q1": 1.0, "Q2": 1.0, "R": 1.0}}),
    Scenario("ch2-mds-q10", 2, "2.3.2 case 2: as ch2-mds with Q1=10", "ch2",
             {**_THESIS_MDS, "weights": {"Q1": 10.0, "Q2": 1.0, "R": 1.0}}),
    Scenario("ch2-ds", 2, "2.3.3: damping-stiffness environment fitted to the thesis (C=0.001, G=1, "
             "U=-18), Q2=R=1", "ch2", {**_THESIS_DS, "weights": {"Q2": 1.0, "R": 1.0}}),
    Scenario("ch2-mds-plausible", 2, "physically plausible mass-damping-stiffness environment "
             "(M=C=G=1, U=-0.5), Q1=Q2=R=1", "ch2",
             {"environment": {"kind": "mass-damping-stiffness", "M": 1.0, "C": 1.0, "G": 1.0}, **_PLAUSIBLE}),
    Scenario("ch2-ds-plausible", 2, "physically plausible damping-stiffness environment (C=G=1, "
             "U=-0.5), Q2=R=1", "ch2",
             {"environment": {"kind": "damping-stiffness", "M": None, "C": 1.0, "G": 1.0}, **_PLAUSIBLE}),
    Scenario("ch2-mds-2d", 2, "two-dimensional coupled mass-damping-stiffness environment (n=2) "
             "tracking a decaying circle, 8 s of exploration in 0.1 s intervals", "ch2",
             {"environment": {"kind": "mass-damping-stiffness", "M": [[1.0, 0.1], [0.1, 0.8]],
                              "C": [[1.0, 0.2], [0.2, 0.5]], "G": [[2.0, -0.5], [-0.5, 1.0]]},
              "reference": {"U": [[-0.3, 2.0], [-2.0, -0.3]], "V": [[1.0, 0.0], [0.0, 1.0]], "z0": [0.2, 0.0]},
              "adp": {"explore_time": 8.0}}),
    Scenario("ch2-mds-noise", 2, "ch2-mds-plausible with measurement noise std 1e-3 on x, x', f and "
             "10 s of data in 0.5 s intervals: the method's fragile side", "ch2",
             {"environment": {"kind": "mass-damping-stiffness", "M": 1.0, "C": 1.0, "G": 1.0}, **_PLAUSIBLE,
              "adp": {"noise_std": 1e-3, "explore_time": 10.0, "interval": 0.5}, "horizon": 30.0}),
    Scenario("ch2-mds-noise-window", 2, "ch2-mds-noise with the window-averaged estimator (ricl's "
             "improvement over plain least squares)", "ch2",
             {"environment": {"kind": "mass-damping-stiffness", "M": 1.0, "C": 1.0, "G": 1.0}, **_PLAUSIBLE,
              "adp": {"noise_std": 1e-3, "explore_time": 10.0, "interval": 0.5, "estimator": "window"},
              "horizon": 30.0}),
    Scenario("ch2-mds-arm", 2, "ch2-mds with the real inner loop of 2.3.1: the 2-link arm (m = 2 kg, l = 0.2 m) "
             "under Slotine-Li adaptive control tracks the impedance model's virtual trajectory", "ch2_arm",
             {**_THESIS_MDS, "weights": {"Q1": 1.0, "Q2": 1.0, "R": 1.0}}),
    Scenario("ch3-ke110", 3, "3.4.2: 2-link arm (Table 3.1), radial force field K_E = 110 N/m, Q = R = 1, "
             "quadratic Bezier reference; Algorithm 1, the quadratic-model, COBYQA and Bayesian learners (measured "
             "costs only) and the identified-model learner (also the measured forces and joint signals) against the "
             "optimum theta*",
             "ch3",
             {"field": {"stiffness": 110.0}}),
    Scenario("ch3-ke300", 3, "3.4.2: as ch3-ke110 with a strong field, K_E = 300 N/m", "ch3",
             {"field": {"stiffness": 300.0}}),
    Scenario("ch3-ke10", 3, "3.4.2: as ch3-ke110 with a weak field, K_E = 10 N/m", "ch3",
             {"field": {"stiffness": 10.0}}),
    Scenario("ch3-q100", 3, "3.4.3: K_E = 110 N/m, Q = 100 I, R = 1", "ch3",
             {"weights": {"Q": 100.0, "R": 1.0}}),
    Scenario("ch3-r100", 3, "3.4.3: K_E = 110 N/m, Q = 1, R = 100 I", "ch3",
             {"weights": {"Q": 1.0, "R": 100.0}}),
    Scenario("ch3-experiment", 3, "3.5 analogue: Table 3.2 arm pushing into a deformable surface (wall at "
             "0.565 m, 1000 N/m) along x, minimum-jerk reference (3.50) over 50 s, impedance stiffness 3000 N/m, "
             "Q = 2000, R = 0.001, 16 trials", "ch3",
             {"arm": "table-3.2", "q0": [0.63, -1.26], "environment": "wall",
              "wall": {"position": 0.015, "stiffness": 1000.0}, "parametrisation": "minimum-jerk",
              "weights": {"Q": 2000.0, "R": 0.001}, "task": {"start": [0.0, 0.0], "end": [0.05, 0.0], "duration": 50.0},
              "impedance": {"M_D": 1.0, "C_D": 120.0, "G_D": 3000.0, "K": 5.0, "Gamma_psi": 0.1},
              "theta0": [1.0], "trials": 16, "ground_truth": {"lower": [0.0], "upper": [1.5], "grid": 7}}),
    Scenario("ch3-7dof", 3, "chapter 3 on a URDF arm (default ricl's 7-joint arm; arm.urdf, arm.base, arm.tip for "
             "yours): the joint-space reading of the adaptive impedance law (3.25)-(3.35) with a null-space posture "
             "term, Bezier reference (3.45) through a 3-D radial field (3.49), K_E = 110 N/m; Algorithm 1 learns "
             "theta over 4 iterates (18 trials) first", "urdf_arm"),
    Scenario("mj-ch3-experiment", 3, "ch3-experiment on MuJoCo (needs pip install 'ricl[mujoco]'): the Table 3.2 "
             "arm with 5 N m joint motors and a tip force sensor (noise 0.02 N) pressing a plate on a 1000 N/m "
             "spring; the factory's adaptive impedance controller inside, Algorithm 1 over 4 iterates outside, "
             "against the same on ricl's model", "mj_ch3"),
    Scenario("ch3-trends", 3, "3.4.2-3.4.3 as measurable statements: the optimum theta* for K_E = 0, 10, 110, "
             "300 N/m, Q = 1, 100 and R = 1, 100", "ch3_trends"),
    Scenario("ch4-tracking", 4, "4.4 first experiment (4.46): unicycle of 5.5, |v_c| <= 0.35, |omega_c| <= 0.3, "
             "saturated kinematic control (4.26)-(4.30) + adaptive robust dynamic control (4.39)-(4.40)",
             "ch4"),
    Scenario("ch4-tracking-kanayama", 4, "the same task with Kanayama's kinematic law [77] and a perfect "
             "inner loop: the unconstrained baseline", "ch4",
             {"controller": "kanayama", "inner": "perfect"}),
    Scenario("ch4-tracking-saturated-kanayama", 4, "ch4-tracking with Kanayama's law as the nominal z_0 inside the "
             "soft saturation and auxiliary system (ricl's alternative to the least-squares (4.30))", "ch4",
             {"nominal": "kanayama"}),
    *[Scenario(f"ch4-keepout-a{tag}", 4, f"4.4 case 1: keep out of the personal zone (1.2 m) of a static human at "
               f"[3.0, sin 3.0] on the desired path, alpha = {a}, m = 0.5, delta = 0.01", "ch4_social",
               {"social": {"alpha": a}}) for tag, a in (("0", 0.0), ("05", 0.5), ("1", 1.0), ("2", 2.0))],
    Scenario("mj-ch4-lumibot", 4, "ch4-keepout-a1 on MuJoCo (plant = 'mujoco'): the social reference "
             "(4.17) around a static human, the factory's saturated kinematic and robust dynamic controllers driving "
             "the wheel motors (0.5 N m) of a two-wheeled base with the chapter's m0 = 2 kg, I0 = 0.5 kg m^2 on a "
             "floor of friction 0.8; the human a moving body; the same claims, and the gap to ricl's model (4.9)",
             "ch4_social", {"social": {"alpha": 1.0}, "plant": "mujoco", "compare": []}),
    Scenario("ch4-keepout-alpha", 4, "4.4 case 1 for alpha = 0, 0.5, 1, 2: the deviation from the desired path "
             "grows with alpha", "ch4_alpha"),
    Scenario("ch4-follow", 4, "4.4 case 2: follow a human walking at 0.1 m/s into the personal zone (1.2 m) while "
             "staying out of the intimate zone (0.45 m), field (4.15)", "ch4_social",
             {"desired": {"kind": "human", "speed": 0.1}, "social": {"alpha": 2.0},
              "humans": [{"center": [1.0, 0.5], "velocity": [0.1, 0.0], "Q": 1.0, "radius": 0.45,
                          "enter_radius": 1.2}],
              "initial_pose": [-0.5, 0.0, 0.0]}),
    Scenario("ch5-kobuki", 5, "5.6 in simulation: barrier-Lyapunov kinematic control (5.9)-(5.17), |v|, |omega| <= "
             "0.4, keep-out zone R = 0.4 m around [1.0, -0.3], x_r = 0.2 t, y_r = sin(x_r), perfect inner loop",
             "ch5_kinematic"),
    Scenario("ch5-kobuki-unconstrained", 5, "the same task with Kanayama's law [77] and no constraint (Figs. "
             "5.8-5.9)", "ch5_kinematic", {"controller": "kanayama"}),
    Scenario("ch5-kobuki-cut", 5, "ch5-kobuki from [0, -0.6, 0] with a 0.25 m zone at [0.26, -0.31], on the path "
             "Kanayama's law takes but 0.39 m clear of the reference (Assumption 1)", "ch5_kinematic",
             {"initial_pose": [0.0, -0.6, 0.0],
              "humans": [{"center": [0.26, -0.31], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 0.25,
                          "enter_radius": None}]}),
    Scenario("ch5-kobuki-cut-unconstrained", 5, "ch5-kobuki-cut with Kanayama's law [77]: it drives through the "
             "zone (the violation of Figs. 5.8-5.9)", "ch5_kinematic",
             {"controller": "kanayama", "initial_pose": [0.0, -0.6, 0.0],
              "humans": [{"center": [0.26, -0.31], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 0.25,
                          "enter_radius": None}]}),
    Scenario("mj-ch5-kobuki", 5, "ch5-kobuki on MuJoCo (plant = 'mujoco'): the factory's "
             "barrier-Lyapunov controller drives a Kobuki-like differential-drive base (2.35 kg, wheel-velocity "
             "servos with a 0.5 N m torque limit, floor friction 0.8) through velocity commands; the same claims, "
             "and the gap to ricl's model with its perfect inner loop", "ch5_kinematic", {"plant": "mujoco"}),
    Scenario("ch5-sim", 5, "5.5: barrier-Lyapunov kinematic control + adaptive neural dynamic control (250 RBF nodes "
             "per element) with actual-velocity limits |v| <= 0.15, |omega| <= 0.25, keep-out zone R = 0.4 m at "
             "[1.8, 0.9], x_r = 0.03 t, y_r = cos(x_r)", "ch5_dynamic"),
    Scenario("cbf-keepout", "cbf", "ch4 keep-out task (personal zone 1.2 m of a static human at [3.0, sin 3.0] on the "
             "desired path x = 0.1 t, y = sin x): Kanayama's law [77] guarded by the OSQP CBF filter (look-ahead "
             "0.1 m, gamma = 1/s) and the box |v| <= 0.35, |omega| <= 0.3", "cbf"),
    Scenario("cbf-crowd", "cbf", "the same task through 10 humans walking at 0.05 m/s in seeded directions, keeping "
             "out of each intimate zone (0.45 m)", "cbf", {"humans": _CROWD}),
    Scenario("cbf-vs-blf", "cbf", "ch5-kobuki-cut (0.25 m zone at [0.26, -0.31], |v|, |omega| <= 0.4, x_r = 0.2 t, "
             "y_r = sin x_r): chapter 5's barrier-Lyapunov controller vs Kanayama + CBF filter (look-ahead 0.05 m: "
             "the robot starts 0.14 m from the zone)", "cbf",
             {"initial_pose": [0.0, -0.6, 0.0], "v_max": 0.4, "omega_max": 0.4, "horizon": 30.0,
              "reference": {"speed": 0.2, "phase": 0.0}, "compare_blf": True,
              "filter": {"enabled": True, "lookahead": 0.05, "gamma": 1.0, "reverse": True},
              "humans": [{"center": [0.26, -0.31], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 0.25,
                          "enter_radius": None}]}),
    Scenario("cbf-arm", "cbf", "chapter-3 arm (Table 3.1, K_E = 110 N/m, theta = [0.3, 0.25]) whose reference "
             "crosses a workspace limit x1 <= 0.1 m: adaptive impedance control (3.34) guarded by a second-order "
             "CBF filter on the joint torques (|tau| <= 50 N m)", "cbf_arm"),
    Scenario("cbf-arm-7dof", "cbf", "ch3-7dof with the second-order CBF filter on the joint torques (|tau| <= 80 N m) "
             "keeping the end effector inside a workspace box (x_3 <= 3 cm above the start, "
             "0.1 m or more on the other sides) that the reference's bulge leaves by 2 cm", "urdf_arm",
             {"filter": {"enabled": True}, "trials": 0}),
]}


def get(name: str) -> Scenario:
    """A built-in scenario.

    Parameters
    ----------
    name : one of :func:`names` (``ricl scenarios`` lists them).

    Returns
    -------
    :class:`Scenario` : ``resolve(sets)`` its parameters with ``--set``-style overrides, ``run(cfg)``,
        ``summary(result)``, ``claims(result)``, ``draw(result, figure)``.
    """
    if name not in SCENARIOS:
        raise InputError("NAME", f"unknown scenario {name!r}; available: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def names() -> list[str]:
    """The built-in scenarios' names, in the report's order."""
    return list(SCENARIOS)
