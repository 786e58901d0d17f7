"""The gain files ricl ships (``examples/gains/*.toml``, installed as package data): ``ricl examples`` lists
them, ``ricl examples NAME`` prints one, so that ``ricl examples ch4-saturated-kinematic > g.toml && ricl check
g.toml`` works from an installed wheel as from a clone."""

from __future__ import annotations

from importlib import resources

from ricl.ocp.errors import InputError


def _folder():
    return resources.files("ricl") / "examples" / "gains"


def names() -> list[str]:
    """The shipped gain files' names (``ch4-saturated-kinematic.toml``, ...), sorted."""
    return sorted(p.name for p in _folder().iterdir() if p.name.endswith(".toml"))


def text(name: str) -> str:
    """The text of the shipped gain file ``name`` (with or without ``.toml``).

    Parameters
    ----------
    name : str
        One of :func:`names`, its ``.toml`` suffix optional."""
    file = name if name.endswith(".toml") else f"{name}.toml"
    if file not in names():
        raise InputError("NAME", f"no shipped gain file {name!r}; ricl ships {', '.join(names())}")
    return (_folder() / file).read_text(encoding="utf-8")


def summary(name: str) -> tuple[str, str]:
    """``(controller, first comment line)`` of the shipped gain file ``name``.

    Parameters
    ----------
    name : str
        One of :func:`names`."""
    from ricl.verify.config import tomllib

    body = text(name)
    what = next((line.lstrip("# ").strip() for line in body.splitlines() if line.startswith("#")), "")
    return str(tomllib.loads(body).get("controller", "?")), what
