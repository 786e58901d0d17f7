import numpy as np
import pytest

from ricl.ocp.environment import Environment
from ricl.ocp.interaction import InteractionProblem, Weights
from ricl.ocp.reference import Exosystem


def make_problem(kind="mass-damping-stiffness", M=1.0, C=1.0, G=1.0, U=-0.5, V=1.0, z0=0.2,
                 Q1=1.0, Q2=1.0, R=1.0):
    mass = kind == "mass-damping-stiffness"
    env = Environment(kind, C=C, G=G, M=M if mass else None)
    return InteractionProblem(env, Exosystem(U, V, z0), Weights(Q2=Q2, R=R, Q1=Q1 if mass else None))


@pytest.fixture
def problem_factory():
    return make_problem


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
