"""What every reference-adaptation learner returns, and the rules they share: the trials budget
and the ranking of failed trials."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError


@dataclass
class LearningResult:
    """Every trial (theta, V) in the order run; ``accepted`` indexes the iterates theta^j.

    Attributes
    ----------
    thetas : list of ndarray
        Every trial's theta, in the order run.
    V : list of float
        Every trial's cost (3.9).
    accepted : list of int
        Indices of the iterates theta^j.
    notes : list of str
        Why the learner stopped early, if it did.
    """

    thetas: list = field(default_factory=list)
    V: list = field(default_factory=list)
    accepted: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def theta(self) -> np.ndarray:
        """The best parameter found (the last accepted iterate for Algorithm 1)."""
        return np.asarray(self.thetas[self.accepted[-1]])

    @property
    def V_final(self) -> float:
        return float(self.V[self.accepted[-1]])

    def record(self, theta, v) -> int:
        self.thetas.append(np.asarray(theta, float).copy())
        self.V.append(float(v))
        return len(self.V) - 1

    def run_keep_best(self, trial: Callable, theta) -> int:
        """Run and record one trial; accept it when it is the best so far (the model-based learners)."""
        i = self.record(theta, trial(theta))
        if not self.accepted or finite(self.V[i]) < finite(self.V[self.accepted[-1]]):
            self.accepted.append(i)
        return i


#: the most closed-loop runs one learning may take (each is a whole trial; the thesis uses 10-16)
MAX_TRIALS = 10_000

#: the Bayesian learner refits its kriging model to every run before each new one (O(n^3)); the
#: identified-model learner, which fits and searches its model after every run, has the same cap
BAYESIAN_MAX_TRIALS = 200


def budget(trials, most: int = MAX_TRIALS) -> int:
    """The trials budget, an integer in [2, most].

    Parameters
    ----------
    trials : int
        The requested number of runs.
    most : int, optional
        Largest allowed.
    """
    trials = validate.integer("trials", trials, 2)
    if trials > most:
        raise InputError("trials", f"expected at most {most} closed-loop runs for this learner, got {trials}")
    return trials


def finite(v: float) -> float:
    """Failed trials (non-finite V) rank last.

    Parameters
    ----------
    v : float
        A cost.
    """
    return v if np.isfinite(v) else np.inf

