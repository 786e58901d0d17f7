"""A reader finds where an equation of the thesis is implemented with one grep of its number: each
numbered equation that ricl implements (or reads differently, in docs/deviations.md) is cited
literally, "(N.M)", in the package's source, not only inside a range such as "(5.9)-(5.17)"."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCE = "\n".join(p.read_text() for pkg in ("ocp", "controllers", "verify") for p in (ROOT / pkg).rglob("*.py"))

#: the thesis's numbered equations that ricl implements, checks or reads
IMPLEMENTED = [
    "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "2.10", "2.11", "2.12", "2.13", "2.14", "2.15", "2.16",
    "2.17", "2.19", "2.20", "2.21", "2.22", "2.24", "2.25", "2.26", "2.27", "2.28", "2.32", "3.1", "3.2", "3.3",
    "3.4", "3.5", "3.7", "3.9", "3.11", "3.12", "3.13", "3.14", "3.18", "3.20", "3.21", "3.22", "3.23", "3.24",
    "3.25", "3.26", "3.32", "3.33", "3.34", "3.35", "3.36", "3.42", "3.43", "3.44", "3.45", "3.46", "3.49",
    "3.50", "4.1", "4.3", "4.4", "4.5", "4.8", "4.9", "4.14", "4.15", "4.16", "4.17", "4.18", "4.20", "4.21",
    "4.22", "4.23", "4.24", "4.26", "4.27", "4.28", "4.29", "4.30", "4.33", "4.34", "4.35", "4.39", "4.40",
    "4.46", "5.1", "5.2", "5.3", "5.4", "5.5", "5.6", "5.8", "5.9", "5.10", "5.11", "5.12", "5.13", "5.14",
    "5.15", "5.16", "5.17", "5.20", "5.21", "5.22", "5.23", "5.26", "5.27", "5.28", "5.29", "5.30", "5.32",
    "5.33", "5.34", "5.35", "5.37", "5.38", "5.39", "5.40", "5.43", "5.47", "5.49", "5.51", "5.52", "5.57",
    "5.58", "5.59", "5.61",
]


@pytest.mark.parametrize("number", IMPLEMENTED)
def test_equation_is_cited_where_it_is_implemented(number):
    assert f"({number})" in SOURCE, f"({number}) is implemented but cited nowhere literally"


def test_the_list_has_no_repeats():
    assert len(IMPLEMENTED) == len(set(IMPLEMENTED))
