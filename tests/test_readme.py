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


ROOT = Path(__file__).resolve().parent.parent
SETUP = re.match(r"# ricl\n\n```\n(.*?)```", README, flags=re.S)
CONSOLE = re.findall(r"```console\n(.*?)```", README, flags=re.S)


def test_ci_runs_the_readmes_set_up_lines_verbatim_in_order():
    """.ci/run holds both set-up lines character for character, each on a line of its own, in the README's order,
    each after a fresh ``rm -rf .venv`` (a venv holding only what its line installs)."""
    assert SETUP, "the README opens with its set-up block"
    lines = SETUP.group(1).splitlines()
    assert len(lines) == 2 and "pip install . " in lines[0] and "ricl report" in lines[0]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    at = [ci.index(line) for line in lines]
    assert at == sorted(at)
    for k in at:
        assert "rm -rf .venv" in "\n".join(ci[max(at[:at.index(k)] or [0]):k])


def _sessions(block: str) -> list[tuple[str, str]]:
    """``$ command`` lines and the output shown under each."""
    out: list[tuple[str, list[str]]] = []
    for line in block.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        else:
            out[-1][1].append(line)
    return [(cmd, "\n".join(shown).rstrip()) for cmd, shown in out]


def test_the_readme_has_console_sessions():
    assert CONSOLE and all(_sessions(b) for b in CONSOLE)


@pytest.mark.parametrize("k", range(len(CONSOLE)))
def test_a_readme_console_session_prints_what_it_shows(k, tmp_path):
    """Each ``$`` line runs in bash (one shell, in order, the README's ``# NAME.toml`` files in its folder) and
    prints exactly the lines shown under it, exit codes included (``echo $?``)."""
    import os
    import subprocess
    import sys

    for body in re.findall(r"```toml\n(.*?)```", README, flags=re.S):
        named = re.fullmatch(r"# (\S+\.toml)", body.splitlines()[0])
        if named:
            (tmp_path / named.group(1)).write_text(body)
    sessions = _sessions(CONSOLE[k])
    script = "".join(f"__rc=$?; printf '\\n@@@{i}@@@\\n'; (exit $__rc); {{ {cmd}; }} 2>&1\n"
                     for i, (cmd, _) in enumerate(sessions))
    env = {**os.environ, "COLUMNS": "120", "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    printed = re.split(r"\n@@@\d+@@@\n", "\n" + r.stdout)[1:]
    assert len(printed) == len(sessions), r.stdout + r.stderr
    for (cmd, shown), got in zip(sessions, printed, strict=True):
        assert got.rstrip() == shown, f"$ {cmd}"


def test_every_design_citation_names_a_section_of_docs_design_md():
    """The design document is in the repository, and every ``docs/design.md, "Section"`` citation names one of
    its sections."""
    sections = set(re.findall(r"^## (.+)$", (ROOT / "docs" / "design.md").read_text(), flags=re.M))
    sections = {s.strip("`") for s in sections} | {s.replace("`", "") for s in sections}
    cited, stale = [], []
    for path in [*ROOT.glob("*.py"), *(p for d in ("ocp", "controllers", "verify", "tests") for p in (ROOT / d)
                                     .rglob("*.py"))]:
        if path.name == "test_readme.py":
            continue
        text = path.read_text()
        stale += [str(path)] if "DESIGN.md" in text else []
        cited += [(path.name, c) for c in re.findall(r'docs/design\.md, "([^"]+)"', text.replace("\n", " "))]
    assert not stale
    assert cited and not [(f, c) for f, c in cited if re.sub(r"\s+", " ", c) not in sections]


def _blocks() -> list[tuple[str, str]]:
    """The README's fenced blocks as (info string, body), fences paired in order."""
    out, info, body = [], None, []
    for line in README.splitlines():
        if line.startswith("```"):
            if info is None:
                info, body = line[3:].strip(), []
            else:
                out.append((info, "\n".join(body)))
                info = None
        elif info is not None:
            body.append(line)
    return out


def _commands() -> list[str]:
    """Every ``ricl ...`` command of the README's plain and ``sh`` blocks, continuation lines joined, comments
    dropped."""
    cmds = []
    for info, body in _blocks():
        if info not in ("", "sh"):
            continue
        for cmd in re.sub(r"\\\n\s*", "", body).splitlines():
            cmd = re.sub(r"\s+#.*$", "", cmd).strip()
            if cmd.startswith("ricl "):
                cmds.append(cmd)
    return cmds


#: commands the README shows that the tests do not run as written, and what runs them instead
NOT_RUN_HERE = {
    "my_arm.urdf": "a user's own URDF (placeholders); tests/test_urdf_arm.py runs this form on a URDF file with base "
                   "and tip",
    "--samples 1000": "minutes; benchmarks/bench_sweep.py (1000 samples by default) sweeps ch5-kobuki on 2 workers",
    "--falsify": "minutes; benchmarks/bench_newcomer.py runs this command and times it",
}


def test_every_readme_command_runs_as_written_in_order(tmp_path):
    """The README's shell commands, pasted in order into one folder holding its ``# NAME.toml`` files, exit 0
    (or 1 where the README says a check fails); the few that take minutes or a user's own file are named in
    NOT_RUN_HERE with what runs them."""
    import os
    import subprocess
    import sys

    for body in re.findall(r"```toml\n(.*?)```", README, flags=re.S):
        named = re.fullmatch(r"# (\S+\.toml)", body.splitlines()[0])
        if named:
            (tmp_path / named.group(1)).write_text(body)
    cmds = _commands()
    skipped = [c for c in cmds if any(k in c for k in NOT_RUN_HERE)]
    assert len(skipped) == len(NOT_RUN_HERE), skipped
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    for cmd in cmds:
        if cmd in skipped:
            continue
        r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, f"$ {cmd}\n{r.stderr[-2000:]}"
