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
