"""Issue 26, item 6: the whole ``ricl report``
(``python benchmarks/bench_report.py [OLD_REPORT_DIR] [REPEATS]``).

``REPEATS`` (default 1) ``ricl report`` processes in turn on all built-in scenarios (``--workers``
default: 2 on 2 cores), their compiled code cached by an earlier run.  The floor is the schedule's lower
bound from the same run: the scenarios' own times (the ``[i/N] name: X s`` progress lines) summed and
divided by the workers, or the longest scenario if that is longer; the stored scenario times are each
scenario's median over the runs.  Given an earlier report folder, the verdicts of every run are compared
with it claim by claim (same verdict for every claim of every scenario).  Goal: <= 60 s on 2 cores.
"""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import timing

LINE = re.compile(r"^\[\d+/\d+\] (\S+): ([0-9.]+) s")


def verdicts(folder: Path) -> dict:
    doc = json.loads((folder / "report.json").read_text())
    return {(s["name"], c["id"]): c["verdict"] for s in doc["scenarios"] for c in s["claims"]}


def once(workers: int, old: Path | None) -> tuple[float, dict, int | None, bool | None]:
    """One report run: its wall time [s], the scenarios' times [s], index.html's size and whether every
    verdict equals ``old``'s (None without ``old``)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "ricl.verify.cli", "report", "--out", tmp, "--workers",
                            str(workers)], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        times = {m.group(1): float(m.group(2)) for m in map(LINE.match, p.stderr.splitlines() + p.stdout.splitlines())
                 if m}
        html = (Path(tmp) / "index.html").stat().st_size if (Path(tmp) / "index.html").exists() else None
        same = None
        if old is not None:
            before, after = verdicts(old), verdicts(Path(tmp))
            same = before == after
            for key in sorted(set(before) | set(after)):
                if before.get(key) != after.get(key):
                    print(f"verdict differs: {key}: {before.get(key)} -> {after.get(key)}")
    return wall, times, html, same


def main(argv: list[str]) -> dict:
    workers = min(os.cpu_count() or 1, 2)
    old = next((Path(a) for a in argv if not a.isdigit()), None)
    repeats = next((int(a) for a in argv if a.isdigit()), 1)
    runs = [once(workers, old) for _ in range(repeats)]
    walls = [r[0] for r in runs]
    floors = [max(sum(t.values()) / workers, max(t.values(), default=0.0)) for _, t, _, _ in runs]
    times = {name: statistics.median(t[name] for _, t, _, _ in runs if name in t) for name in runs[0][1]}
    html = runs[-1][2]
    same = None if old is None else all(r[3] for r in runs)
    rows = [timing.row("6", f"ricl report, {len(times)} scenarios, {workers} workers", walls, floors,
                       "scenario times / workers", unit="s", scale=1.0, goal="<= 60 s")]
    print(f"index.html: {html} bytes")
    return timing.emit("report", rows, {"same_verdicts_as": str(old) if old else None, "same_verdicts": same,
                                        "index_html_bytes": html, "scenario_times_s": times})


if __name__ == "__main__":
    main(sys.argv[1:])
