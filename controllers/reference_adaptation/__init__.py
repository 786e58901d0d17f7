r"""Reference adaptation (section 3.2): learn the trajectory parameter theta from measured trials;
the environment is never read.

``trial`` is any callable theta -> V (one closed-loop run of the robot, its cost (3.9)).  Learners,
one module each, all dispatched by :func:`learn`:

* ``"algorithm1"`` (default, thesis-faithful): Algorithm 1 with the update (3.18)
  theta^{j+1} = theta^j - sigma^j V(theta^j), gradient magnitudes from (3.23)/(3.24), the 2^m
  sign trials of steps 3 and 5, and the sigma reset of 3.5.2.
* ``"cobyqa"``: a derivative-free trust-region method on quadratic models of the measured
  costs (scipy's COBYQA, after Powell), which converges to a stationary point of V.
* ``"quadratic-model"``: ricl's trust-region Newton on a least-squares quadratic model.
* ``"bayesian"``: Bayesian optimisation (efficient global optimisation): a star of runs around
  theta0 and the Newton step it defines, then a Gaussian-process model of log V over a box around
  theta0, expected improvement, and the model's minimum; it looks beyond the basin of theta0,
  which the local learners cannot.

* ``"identified-model"`` (ricl's, :mod:`.identified_model`): ``trial`` returns the run's record, from
  which ``model`` identifies the environment and the arm; it learns on the identified closed loop.

Every learner counts each closed-loop run as a trial and returns every run (:class:`LearningResult`).
"""

from __future__ import annotations

from collections.abc import Callable

from ricl.ocp import validate
from ricl.ocp.errors import InputError

from .algorithm1 import algorithm1, rate
from .bayesian import bayesian
from .cobyqa import cobyqa
from .identified_model import identified_model
from .quadratic_model import quadratic_model
from .result import BAYESIAN_MAX_TRIALS, MAX_TRIALS, LearningResult, budget

#: the learners that see only the measured cost V(theta)
LEARNERS = ("algorithm1", "quadratic-model", "cobyqa", "bayesian")
#: and the learner that also identifies the environment and the arm from the runs' records
ALL_LEARNERS = (*LEARNERS, "identified-model")

_COST_ONLY = {"algorithm1": algorithm1, "cobyqa": cobyqa, "quadratic-model": quadratic_model, "bayesian": bayesian}

__all__ = ["ALL_LEARNERS", "BAYESIAN_MAX_TRIALS", "LEARNERS", "MAX_TRIALS", "LearningResult", "ReferenceAdaptation",
           "algorithm1", "bayesian", "cobyqa", "identified_model", "learn", "quadratic_model"]


def learn(name: str, trial: Callable, theta0, trials: int, *, model=None, **options) -> LearningResult:
    """Run learner ``name`` (one of ALL_LEARNERS) for at most ``trials`` runs of ``trial``.

    ``model`` is the identified-model learner's (``identify(records)`` and ``costs(thetas, fitted)``, see
    :func:`.identified_model.identified_model`); the cost-only learners take none.

    Parameters
    ----------
    name : str
        One of ``ALL_LEARNERS``.
    trial : callable
        theta -> V (3.9) (the identified-model learner: theta -> a trial's record).
    theta0 : (m,) array_like
        The first trial, theta's units.
    trials : int
        Most closed-loop runs.
    model : object, optional
        The identified-model learner's model; the others take none.
    **options
        The chosen learner's own keyword arguments.
    """
    validate.one_of("learner", name, ALL_LEARNERS)
    if name != "identified-model":
        if model is not None:
            raise InputError("model", f"the {name} learner sees only the measured cost; it takes no model")
        return _COST_ONLY[name](trial, theta0, trials, **options)
    if not (callable(getattr(model, "identify", None)) and callable(getattr(model, "costs", None))):
        raise InputError("model", "the identified-model learner needs model= with identify(records) (the numbers "
                         "the runs so far determine) and costs(thetas, fitted) (V predicted from them); "
                         f"got {model!r}")
    return identified_model(trial, model, theta0, trials, **options)


class ReferenceAdaptation:
    """A reference-adaptation learner (section 3.2) for a user's trials.

    ``run(trial)`` calls ``trial(theta) -> V`` (one closed-loop run of the robot, its measured
    cost (3.9)) at most ``trials`` times and returns the :class:`LearningResult`.  For
    ``"identified-model"``, ``trial(theta)`` returns the run's record instead (its ``V`` and the samples
    the model identifies from), and ``run`` also takes ``model=`` (see
    :func:`.identified_model.identified_model`).

    Parameters
    ----------
    learner : one of ALL_LEARNERS; "algorithm1" (default) is the thesis's.
    theta0 : the initial trajectory parameter, in theta's units ([m] for the Bezier reference (3.45),
        dimensionless for the minimum-jerk one (3.50)).
    trials : closed-loop runs at most [-].
    eta : Algorithm 1's rate scale, 0 < eta < 2 [dimensionless].
    probe : Algorithm 1's first step, in theta's units.
    radius : the model-based learners' initial trust radius, in theta's units (the Bayesian learner
        searches theta0 +- 4 radius; the identified-model learner's first step too).
    seed : seed of the Bayesian learner's candidate sets [-].
    """

    def __init__(self, learner: str = "algorithm1", theta0=(0.2, 0.3), trials: int = 10, eta: float = 1.0,
                 probe: float = 0.05, radius: float = 0.1, seed: int = 0):
        validate.one_of("learner", learner, ALL_LEARNERS)
        self.learner, self.theta0 = learner, validate.vector("theta0", theta0)
        self.trials = budget(trials, MAX_TRIALS if learner in ("algorithm1", "quadratic-model", "cobyqa")
                              else BAYESIAN_MAX_TRIALS)
        eta = rate(eta)   # every option is checked, also those this learner leaves unused
        probe, radius = validate.positive("probe", probe), validate.positive("radius", radius)
        seed = validate.integer("seed", seed, 0)
        if learner == "algorithm1":
            self.options = {"eta": eta, "probe": probe}
        else:
            self.options = {"radius": radius, **({"seed": seed} if learner == "bayesian" else {})}

    def run(self, trial: Callable, *, model=None) -> LearningResult:
        return learn(self.learner, trial, self.theta0, self.trials, model=model, **self.options)
