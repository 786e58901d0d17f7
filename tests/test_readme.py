"""Every Python snippet of the README runs as written (a pasted snippet must not raise NameError)."""

import re
from pathlib import Path

import pytest

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()
SNIPPETS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_the_readme_has_python_snippets():
    assert len(SNIPPETS) >= 2


@pytest.mark.parametrize("k", range(len(SNIPPETS)))
def test_a_readme_snippet_runs(k):
    exec(compile(SNIPPETS[k], f"README snippet {k}", "exec"), {})


def test_the_performance_table_is_the_one_the_stored_results_give():
    """No speed figure in the README's table is typed: it is what benchmarks/performance_table.py renders
    from benchmarks/results/*.json (the script exits 1 when the README differs)."""
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "performance_table.py"
    r = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, "README's performance table is stale: run python benchmarks/performance_table.py"
