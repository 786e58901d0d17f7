"""The code base passes ruff (configured in pyproject.toml)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is part of the dev extra; install with pip install '.[dev]'")
    root = Path(__file__).resolve().parent.parent
    r = subprocess.run([ruff, "check", str(root)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
