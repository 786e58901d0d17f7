"""Every public class and function of ricl.ocp and ricl.controllers documents each of its parameters in a
numpydoc section (Parameters; a dataclass may list its fields under Attributes instead)."""
import importlib
import inspect
import pkgutil

import pytest

import ricl.controllers
import ricl.ocp


def _public():
    for pkg in (ricl.ocp, ricl.controllers):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name.rsplit(".", 1)[1].startswith("_"):
                continue
            module = importlib.import_module(info.name)
            names = getattr(module, "__all__", None) or [n for n in vars(module) if not n.startswith("_")]
            for name in names:
                obj = getattr(module, name)
                if (inspect.isclass(obj) or inspect.isfunction(obj)) and obj.__module__ == module.__name__:
                    yield f"{info.name}.{name}"


def _parameters(obj) -> list[str]:
    sig = inspect.signature(obj.__init__ if inspect.isclass(obj) else obj)
    return [p.name for p in sig.parameters.values()
            if p.name not in ("self", "cls")
            and p.kind not in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)]


PUBLIC = sorted(set(_public()))


def test_the_walk_finds_the_public_api():
    assert len(PUBLIC) > 150 and "ricl.ocp.riccati.solve_care" in PUBLIC


@pytest.mark.parametrize("qualname", PUBLIC)
def test_public_object_documents_its_parameters(qualname, numpydoc_entries):
    module, name = qualname.rsplit(".", 1)
    obj = getattr(importlib.import_module(module), name)
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{qualname}: no docstring"
    params = _parameters(obj)
    if not params:
        return
    entries = numpydoc_entries(doc)
    if entries is None and inspect.isclass(obj):
        entries = numpydoc_entries(doc, "Attributes")
    assert entries is not None, f"{qualname}: no numpydoc Parameters section"
    assert not set(params) - entries, f"{qualname}: no entry for {sorted(set(params) - entries)}"
