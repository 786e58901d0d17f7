"""A newcomer's first hour, timed: ``python benchmarks/bench_newcomer.py``.

On a fresh clone of the committed HEAD, in a temporary folder, as the README's two set-up lines run them:

1. line 1's venv and ``pip install .`` (the venv alone timed too), then its ``ricl report`` with an empty
   compiled-code cache (a machine that never ran ricl) and once more with the cache it left;
2. line 2 in a fresh venv: its ``pip install '.[dev]'``, then its test command;
3. the README's falsification example (``ricl sweep ch4-tracking --falsify ...``) against one run of the same
   scenario and claims (``ricl verify``).

Each is one sample (the whole run takes 15-30 minutes on 2 cores). The rows are stored in
``results/newcomer.json``; ``performance_table.py`` puts them in the README's table and the README's set-up
paragraph quotes them from there.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import timing

ROOT = Path(__file__).resolve().parents[1]


def _timed(cmd: str | list[str], cwd: Path, env: dict, tail: int = 0, log: Path | None = None) -> float:
    """Wall seconds of ``cmd``; ``tail`` > 0 prints the last lines of its output (the tests' durations) and every
    line that reports a failure; ``log`` keeps its whole output (stdout, then stderr)."""
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, env=env, shell=isinstance(cmd, str), capture_output=True, text=True)
    took = time.perf_counter() - t0
    if log is not None:
        log.write_text(r.stdout + "\n" + r.stderr)
    if r.returncode not in (0, 1):   # a falsification that finds its counterexample exits 1
        raise SystemExit(f"{cmd} exited {r.returncode}:\n{r.stderr[-2000:]}")
    print(f"  {took:8.1f} s  {cmd if isinstance(cmd, str) else ' '.join(cmd)}", flush=True)
    if tail:
        lines = r.stdout.splitlines()
        print("\n".join([x for x in lines[:-tail] if x.startswith(("FAILED", "ERROR"))] + lines[-tail:]), flush=True)
    if log is not None:
        print(f"  (the whole output: {log})", flush=True)
    return took


def _readme_line(k: int) -> tuple[str, str]:
    """The README's set-up line ``k`` (1 or 2) as its venv-and-install part and its last command."""
    text = (ROOT / "README.md").read_text()
    line = re.match(r"# ricl\n\n```\n(.*?)```", text, flags=re.S).group(1).splitlines()[k - 1]
    *install, last = line.split(" && ")
    return " && ".join(install), last


def _readme_falsification() -> list[str]:
    """The arguments of the README's ``ricl sweep ... --falsify`` command, as a shell would split them."""
    text = re.sub(r"\\\n\s*", "", (ROOT / "README.md").read_text())
    line = next(x for x in text.splitlines() if x.startswith("ricl sweep") and "--falsify" in x)
    return shlex.split(line)[1:]


def main() -> dict:
    with tempfile.TemporaryDirectory(prefix="ricl-newcomer-") as tmp:
        clone, cache = Path(tmp) / "ricl", Path(tmp) / "cache"
        subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
        cache.mkdir(mode=0o700)
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        env["RICL_CACHE_DIR"] = str(cache)
        venv = _timed("python3 -m venv .venv", clone, env)
        shutil.rmtree(clone / ".venv")
        venv_install, report = _readme_line(1)
        install = _timed(venv_install, clone, env)
        cold = _timed(report, clone, env)
        warm = _timed(".venv/bin/ricl report --out report-again", clone, env)
        shutil.rmtree(clone / ".venv")
        venv_install, run_tests = _readme_line(2)
        dev = _timed(venv_install, clone, env)
        tests = _timed(f"{run_tests} -p no:cacheprovider --durations=30 -rf", clone, env, tail=40,
                       log=Path(tempfile.gettempdir()) / "ricl-newcomer-tests.log")
        ricl = str(clone / ".venv" / "bin" / "ricl")
        falsify = _timed([ricl, *_readme_falsification()], clone, env)
        one = _timed([ricl, "verify", "ch4-tracking", "--set", "horizon=5"], clone, env)
    rows = [
        timing.row("36", "README line 1, fresh machine: venv, pip install ., ricl report (empty compile cache)",
                   [install + cold], [warm], "ricl report again (cache warm)", unit="s", scale=1.0,
                   goal="stated in the README"),
        timing.row("36", "README line 1: venv + pip install .", [install], [venv], "python3 -m venv alone",
                   unit="s", scale=1.0),
        timing.row("36", "README line 2: venv + pip install '.[dev]' + the tests", [dev + tests], [tests],
                   "the tests alone", unit="s", scale=1.0, goal="tests <= 10 min on an idle 2-core machine"),
        timing.row("36", "README's falsification example (ch4-tracking, ch4.gains-4.34)", [falsify], [one],
                   "one ricl verify of the scenario", unit="s", scale=1.0, goal="stated in the README"),
    ]
    return timing.emit("newcomer", rows)


if __name__ == "__main__":
    main()
    sys.exit(0)
