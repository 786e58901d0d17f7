"""The distribution installs one import name, ``ricl``, and ``import ricl`` is cheap and complete."""

from __future__ import annotations

import json
import subprocess
import sys
import sysconfig
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

import ricl

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("ocp", "controllers", "verify")


def _installed_files() -> list[str]:
    """The files of the installed distribution, as the wheel laid them out in site-packages.

    A normal install records the wheel's files; an editable install records only its finder, so the
    wheel is built here (pip, isolated build) and its member names are read instead.
    """
    # the dist-info in site-packages, not a ricl.egg-info that a build leaves in the source tree
    (dist,) = metadata.distributions(name="ricl", path=[sysconfig.get_paths()["purelib"]])
    direct = dist.read_text("direct_url.json")
    if direct is None or not json.loads(direct).get("dir_info", {}).get("editable"):
        return [str(f) for f in dist.files]
    out = Path(ROOT / "build" / "test-wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    wheel = max(out.glob("ricl-*.whl"), key=lambda p: p.stat().st_mtime)
    return zipfile.ZipFile(wheel).namelist()


@pytest.fixture(scope="module")
def installed() -> list[str]:
    return _installed_files()


def test_only_ricl_at_top_level(installed):
    top = {f.split("/")[0] for f in installed if not f.startswith("..") and ".dist-info" not in f.split("/")[0]}
    assert top == {"ricl"}, top


@pytest.mark.parametrize("folder", SOURCES)
def test_every_source_file_is_installed_under_ricl(installed, folder):
    have = set(installed)
    missing = [str(p.relative_to(ROOT)) for p in (ROOT / folder).rglob("*.py")
               if "__pycache__" not in p.parts and f"ricl/{p.relative_to(ROOT).as_posix()}" not in have]
    assert not missing, missing


def test_the_shipped_arm_descriptions_are_installed(installed):
    have = set(installed)
    missing = [p.name for p in (ROOT / "ocp" / "robots").glob("*.urdf") if f"ricl/ocp/robots/{p.name}" not in have]
    assert not missing and (ROOT / "ocp" / "robots" / "ricl_7dof.urdf").exists(), missing


def test_import_ricl_loads_nothing_heavy():
    code = ("import sys, ricl; heavy = [m for m in ('casadi', 'control', 'matplotlib', 'scipy') if m in sys.modules];"
            " print(','.join(heavy))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT.parent)
    assert r.returncode == 0 and r.stdout.strip() == "", r.stdout + r.stderr


@pytest.mark.parametrize("name", ricl.__all__)
def test_every_entry_point_resolves(name):
    assert getattr(ricl, name) is not None
    assert name in dir(ricl)


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_thing"):
        ricl.no_such_thing  # noqa: B018


def test_a_users_own_controllers_folder_does_not_shadow_ricl(tmp_path):
    (tmp_path / "controllers").mkdir()
    (tmp_path / "controllers" / "__init__.py").write_text("MINE = True\n")
    code = ("import controllers, ricl; assert controllers.MINE; "
            "print(type(ricl.make('kanayama')).__name__, ricl.controllers.make is ricl.make)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["KanayamaController", "True"]


def test_python_dash_m_ricl_is_the_command():
    r = subprocess.run([sys.executable, "-m", "ricl", "scenarios", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert [s["name"] for s in json.loads(r.stdout)] == ricl.scenarios()


def test_the_wheel_carries_py_typed_the_licence_and_the_docs_a_report_links(installed):
    have = set(installed)
    assert "ricl/py.typed" in have
    assert {"ricl/docs/deviations.md", "ricl/docs/learners.md"} <= have   # ricl.verify.report.deviations
    assert any(f.endswith(".dist-info/licenses/LICENSE") or f.endswith(".dist-info/LICENSE") for f in have), \
        [f for f in have if "dist-info" in f]
    assert (ROOT / "CHANGELOG.md").read_text().count(ricl.__version__) >= 1


def test_ricl_version_prints_the_packages_version():
    r = subprocess.run([sys.executable, "-m", "ricl", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"ricl {ricl.__version__}", (r.stdout, r.stderr)
    assert ricl.__version__ == metadata.version("ricl")


def test_importing_the_figures_keeps_a_notebooks_backend():
    """A notebook's backend (``%matplotlib inline``) survives importing ricl's figure code: only the
    ``ricl`` command selects Agg."""
    code = ("import matplotlib; matplotlib.use('svg'); import ricl.verify.figures.plotting, "
            "ricl.verify.figures.ch5, ricl.verify.report; print(matplotlib.get_backend())")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "svg", (r.stdout, r.stderr)


@pytest.mark.parametrize("name", [n for n in ricl.__all__ if n not in ("__version__", "available", "scenarios",
                                                                       "NumericalError")])
def test_every_entry_point_documents_its_parameters(name, numpydoc_entries):
    """numpydoc: ``ricl.NAME`` has a Parameters section with an entry per named parameter (``*args`` forms
    excepted: ``ricl.lqr`` documents A, B, Q, R)."""
    import inspect

    obj = getattr(ricl, name)
    entries = numpydoc_entries(inspect.getdoc(obj) or "")
    assert entries is not None, f"ricl.{name}: no numpydoc Parameters section"
    params = [p.name for p in inspect.signature(obj).parameters.values()
              if p.kind is not inspect.Parameter.VAR_POSITIONAL and p.name != "self"]
    assert not set(params) - entries, f"ricl.{name}: no entry for {sorted(set(params) - entries)}"


def test_the_wheel_carries_the_gain_files_and_ricl_examples_prints_one(installed, tmp_path):
    """``ricl examples NAME > g.toml && ricl check g.toml`` works from an installed wheel: the gain files are
    package data."""
    have = set(installed)
    shipped = sorted(p.name for p in (ROOT / "examples" / "gains").glob("*.toml"))
    assert shipped and all(f"ricl/examples/gains/{n}" in have for n in shipped)
    r = subprocess.run([sys.executable, "-m", "ricl", "examples", "--json"], capture_output=True, text=True)
    assert r.returncode == 0 and [e["name"] for e in json.loads(r.stdout)] == shipped, r.stderr
    r = subprocess.run([sys.executable, "-m", "ricl", "examples", "ch4-saturated-kinematic"], capture_output=True,
                       text=True)
    assert r.stdout == (ROOT / "examples" / "gains" / "ch4-saturated-kinematic.toml").read_text()
    (tmp_path / "g.toml").write_text(r.stdout)
    r = subprocess.run([sys.executable, "-m", "ricl", "check", str(tmp_path / "g.toml")], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stdout.startswith("saturated-kinematic: "), r.stderr


def test_an_unknown_example_is_refused_by_name():
    r = subprocess.run([sys.executable, "-m", "ricl", "examples", "nope"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("ricl: error: NAME: no shipped gain file 'nope'; ricl ships ")
    assert "Traceback" not in r.stderr


def test_mujoco_installs_with_ricl():
    """The thesis's experiments are part of the report a plain ``pip install .`` runs."""
    requires = metadata.requires("ricl") or []
    assert any(r.startswith("mujoco") and "extra ==" not in r for r in requires), requires
