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


def _numpydoc_entries(doc: str, section: str = "Parameters") -> set[str] | None:
    """The names a numpydoc ``section`` documents ("name : type" or "a, b : type" at a line's start), or None
    when the docstring has no such section."""
    import re

    if not re.search(rf"^{section}\n-{{{len(section)}}}$", doc, flags=re.M):
        return None
    body = re.split(rf"^{section}\n-+$", doc, maxsplit=1, flags=re.M)[1]
    body = re.split(r"^\w[\w ]*\n-{4,}$", body, maxsplit=1, flags=re.M)[0]      # up to the next section
    return {n.strip().lstrip("*") for line in re.findall(r"^(\**\w[\w, *]*?) :", body, flags=re.M)
            for n in line.split(",")}


@pytest.fixture
def numpydoc_entries():
    """``numpydoc_entries(doc, section="Parameters")``: the names the section documents (None without one)."""
    return _numpydoc_entries
