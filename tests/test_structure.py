"""The house rules: every scenario with gains declares its gain checks, no scenario module borrows a
private name of another, and the package's modules import one another without a circle."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from ricl.verify import scenarios
from ricl.verify.gain_check import check
from ricl.verify.schema import Field, describe, leaves

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("ocp", "controllers", "verify")
#: the tables whose values are a controller's gains
GAIN_TABLES = ("gains", "impedance", "adp", "neural", "filter", "kanayama")


@pytest.mark.parametrize("name", scenarios.names())
def test_a_scenario_with_gains_declares_their_check(name):
    sc = scenarios.get(name)
    cfg = sc.resolve()
    docs = sc.gain_documents(cfg)
    if any(isinstance(cfg.get(t), dict) for t in GAIN_TABLES):
        assert docs, f"{name} has gains ({[t for t in GAIN_TABLES if t in cfg]}) and no gain check"
    for doc in docs:
        assert check(doc)["conditions"], doc


def _modules() -> dict[str, ast.Module]:
    """Every module of the package by its import name (``ricl.verify.scenarios.ch4``)."""
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(("ricl", *parts[:-1])) if parts[-1] == "__init__" else ".".join(("ricl", *parts))
            out[name] = ast.parse(path.read_text(), str(path))
    return out


MODULES = _modules()
PACKAGE_NAMES = {m for m in MODULES if any(k.startswith(m + ".") for k in MODULES)}


def _resolve(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    package = module if module in PACKAGE_NAMES else module.rsplit(".", 1)[0]
    base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
    return f"{base}.{node.module}" if node.module else base


def _imports(module: str, tree: ast.Module, top_level_only: bool):
    """(imported module, names) of ``tree``'s imports (module level only, when asked)."""
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            target = _resolve(module, node)
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                yield (sub, None) if sub in MODULES else (target, alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("ricl.verify.scenarios.")))
def test_no_scenario_module_imports_a_private_name(module):
    tree = MODULES[module]
    private = [f"{target}.{name}" for target, name in _imports(module, tree, top_level_only=False)
               if target.startswith("ricl.") and name and name.startswith("_")]
    aliases = {a.asname or a.name: f"{_resolve(module, n)}.{a.name}" for n in ast.walk(tree)
               if isinstance(n, ast.ImportFrom) for a in n.names}
    private += [f"{aliases[n.value.id]}.{n.attr}" for n in ast.walk(tree)
                if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id in aliases
                and aliases[n.value.id] in MODULES and n.attr.startswith("_") and not n.attr.startswith("__")]
    assert not private, private


def test_no_import_circle():
    graph = {m: {t for t, _ in _imports(m, tree, top_level_only=False) if t in MODULES and t != m}
             for m, tree in MODULES.items()}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m: str, path: list[str]) -> bool:
        state[m] = 1
        for t in graph[m]:
            if state.get(t) == 1:
                cycle.extend([*path, m, t])
                return True
            if state.get(t) is None and visit(t, [*path, m]):
                return True
        state[m] = 2
        return False

    for m in graph:
        if state.get(m) is None and visit(m, []):
            break
    assert not cycle, " -> ".join(cycle)


def test_direction_of_dependence():
    """ocp imports neither controllers nor verify; controllers never imports verify (docs/design.md, "Packages and
    the direction of imports")."""
    bad = [(m, t) for m, tree in MODULES.items() for t, _ in _imports(m, tree, top_level_only=False)
           if (m.startswith("ricl.ocp") and t.startswith(("ricl.controllers", "ricl.verify")))
           or (m.startswith("ricl.controllers") and t.startswith("ricl.verify"))]
    assert not bad, bad


@pytest.mark.parametrize("name", scenarios.names())
def test_every_parameter_has_a_unit_and_a_description(name):
    fields = scenarios.get(name).describe()   # refuses a parameter without a description, or the reverse
    assert set(fields) == set(leaves(scenarios.get(name).parameters()))
    assert all(f["description"].strip() and "\n" not in f["description"] for f in fields.values())
    assert all(f["unit"] is None or f["unit"].strip() for f in fields.values())


def test_describe_refuses_an_undescribed_parameter():
    with pytest.raises(KeyError, match="without a description: \\['gains.L9'\\]"):
        describe({"gains": {"L9": 1.0}}, {})
    with pytest.raises(KeyError, match="without a parameter: \\['dt'\\]"):
        describe({}, {"dt": Field("s", "step")})


def _all_claims():
    from ricl.verify.claims import Claim

    out = {}
    for name in scenarios.names():
        for c in scenarios.get(name)._mod().CLAIMS:
            assert isinstance(c, Claim)
            out[c.id] = c
    return out


@pytest.mark.parametrize("cid", sorted(_all_claims()))
def test_every_claim_says_what_kind_of_result_it_is(cid):
    from ricl.verify.claims import KINDS

    kind = _all_claims()[cid].kind
    assert callable(kind) or kind in KINDS, kind


def test_a_finding_counts_once_and_a_baseline_violation_is_no_failure():
    from ricl.verify.claims import counts, failing

    v = [{"id": "ch4.gains-4.34", "kind": "finding", "verdict": "violated"},
         {"id": "ch4.gains-4.34", "kind": "finding", "verdict": "violated"},
         {"id": "ch4.velocity-limits", "kind": "baseline", "verdict": "violated"},
         {"id": "ch4.theorem2-bound", "kind": "thesis", "verdict": "violated"},
         {"id": "ch4.theorem3", "kind": "thesis", "verdict": "holds"}]
    c = counts(v)
    assert c["finding"]["violated"] == 1 and c["baseline"]["violated"] == 1
    assert c["thesis"] == {"holds": 1, "violated": 1, "precondition-failed": 0}
    assert [failing(x) for x in v] == [False, False, False, True, False]


def test_no_scenario_module_has_a_module_level_getattr():
    """Scenario modules name their figures as data ("module:TABLE"); nothing is looked up through __getattr__."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "verify" / "scenarios"
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        assert not [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "__getattr__"], path.name


def _scenario_imports(path) -> set[str]:
    """What of ``ricl.verify.scenarios`` a file imports: its modules (statically, or by a string handed to
    importlib), or the registry itself (``"registry"``)."""
    import ast

    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module.startswith("ricl.verify.scenarios."):
                out.add(node.module.rsplit(".", 1)[1])
            elif node.module == "ricl.verify.scenarios":
                out.add("registry")
            elif node.module == "ricl.verify" and any(a.name == "scenarios" for a in node.names):
                out.add("registry")
        elif (isinstance(node, ast.Call) and "import_module" in ast.unparse(node.func)
              and "ricl.verify.scenarios" in ast.unparse(node.args[0])):
            out.add(ast.unparse(node.args[0]))
    return out


def test_figures_parts_and_checks_import_no_scenario_and_scenarios_no_sibling():
    """A scenario module says what is measured and claimed of a run; what runs is a part (verify/parts).  No
    figure, part, region check, gain check or ledger imports a scenario module or the registry, and no scenario
    module imports another."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "verify"
    readers = [*(root / "figures").glob("*.py"), *(root / "parts").glob("*.py"), root / "region.py",
               root / "gain_check.py", root / "ledger.py"]
    found = {p.name: _scenario_imports(p) for p in readers}
    found.update({p.name: _scenario_imports(p) - {"registry"} for p in (root / "scenarios").glob("*.py")
                  if p.name != "__init__.py"})
    assert not {k: v for k, v in found.items() if v}, found


@pytest.mark.parametrize("part", sorted(__import__("ricl.verify.gain_check", fromlist=["LOOPS"]).LOOPS))
def test_a_region_checks_loop_has_its_scenarios_parameters(part):
    """``ricl check --region`` runs a law on a part's loop with the part's defaults, and a counterexample's ricl
    verify line is written against them: they must be the scenario's (a registry override would part them)."""
    import importlib

    from ricl.verify.gain_check import LOOPS

    mod = importlib.import_module(f"ricl.verify.parts.{part}")
    assert scenarios.get(LOOPS[part]).parameters() == mod.SCHEMA
