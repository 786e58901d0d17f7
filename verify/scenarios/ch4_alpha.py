"""4.4 case 1 over alpha, Fig. 4.11: "the robot trajectory deviates more from the desired trajectory if a larger
alpha is selected", read on the robot (the sentence's object) and, beside it, on the social reference."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ricl.verify.claims import Check, Claim
from ricl.verify.parts import social_loop

SCHEMA = social_loop.SCHEMA

#: what each key means: those of the social scenario it sweeps
FIELDS = social_loop.FIELDS


@dataclass
class AlphaRun:
    cfg: dict
    runs: list
    wall_time_s: float


def run(cfg: dict) -> AlphaRun:
    t0 = time.perf_counter()
    return AlphaRun(cfg, social_loop.alpha_sweep(cfg), time.perf_counter() - t0)


#: the position columns of each body in the social loop's state (reference xi_r first, then the robot)
BODIES = {"robot": slice(5, 7), "reference": slice(0, 2)}


def _deviation(r, who: str = "robot") -> float:
    """max_t |p(t) - xi_d(t)| of the robot's (or the reference's) position p."""
    return float(np.linalg.norm(r.trace.x[:, BODIES[who]] - r.trace.signals["xi_d"], axis=1).max())


def summary(r: AlphaRun) -> dict:
    return {"alpha": [x.cfg["social"]["alpha"] for x in r.runs],
            "max_deviation_from_desired_robot": [_deviation(x) for x in r.runs],
            "max_deviation_from_desired_reference": [_deviation(x, "reference") for x in r.runs],
            "runs": [social_loop.summary(x) for x in r.runs], "dt": r.cfg["dt"], "seed": r.cfg["seed"],
            "wall_time_s": r.wall_time_s}


def trace(r: AlphaRun):
    return r.runs[-1].trace


def _trend(who: str):
    """The deviation of ``who`` (a key of :data:`BODIES`) from the desired path must grow with alpha."""
    name = {"robot": "the robot", "reference": "the reference xi_r"}[who]

    def check(r: AlphaRun) -> Check:
        a = [x.cfg["social"]["alpha"] for x in r.runs]
        d = [_deviation(x, who) for x in r.runs]
        order = np.argsort(a)
        steps = np.diff(np.array(d)[order])
        return Check(float(steps.min()) if steps.size else 0.0, f"alpha = {np.array(a)[order].tolist()}: max "
                     f"deviation of {name} from xi_d = {np.round(np.array(d)[order], 4).tolist()} m (must increase "
                     "with alpha)", {"alpha": a, "deviation": d})
    return check


#: every run of the sweep uses chapter 4's social scenario's controllers
gain_documents = social_loop.gain_documents


CLAIMS = [Claim("ch4.alpha-trend", "4.4, Fig. 4.11", "the robot deviates more from the desired path as alpha grows",
                "strict increase", _trend("robot"), strict=True),
          Claim("ch4.alpha-trend-reference", "4.4, Fig. 4.11", "read on the social reference instead of the robot: "
                "xi_r deviates more from the desired path as alpha grows", "strict increase", _trend("reference"),
                strict=True)]


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch4:ALPHA_FIGURES",)
