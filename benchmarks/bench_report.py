"""Issue 26, item 6: the whole ``ricl report`` (``python benchmarks/bench_report.py [OLD_REPORT_DIR]``).

One ``ricl report`` process on all built-in scenarios (``--workers`` default: 2 on 2 cores), its compiled
code cached by an earlier run.  The floor is the schedule's lower bound from the same run: the
scenarios' own times (the ``[i/N] name: X s`` progress lines) summed and divided by the workers, or the
longest scenario if that is longer.  Given an earlier report folder, the verdicts of both are compared
claim by claim (same verdict for every claim of every scenario).  Goal: <= 60 s on 2 cores.
"""

from __future__ import annotations

import json
import os
import re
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


def main(argv: list[str]) -> dict:
    workers = min(os.cpu_count() or 1, 2)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "ricl.verify.cli", "report", "--out", tmp, "--workers",
                            str(workers)], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        times = {m.group(1): float(m.group(2)) for m in map(LINE.match, p.stderr.splitlines() + p.stdout.splitlines())
                 if m}
        html = (Path(tmp) / "index.html").stat().st_size if (Path(tmp) / "index.html").exists() else None
        same = None
        if argv:
            old, new = verdicts(Path(argv[0])), verdicts(Path(tmp))
            same = old == new
            for key in sorted(set(old) | set(new)):
                if old.get(key) != new.get(key):
                    print(f"verdict differs: {key}: {old.get(key)} -> {new.get(key)}")
    floor = max(sum(times.values()) / workers, max(times.values(), default=0.0))
    rows = [timing.row("6", f"ricl report, {len(times)} scenarios, {workers} workers", [wall], [floor],
                       "scenario times / workers", unit="s", scale=1.0, goal="<= 60 s")]
    print(f"index.html: {html} bytes")
    return timing.emit("report", rows, {"same_verdicts_as": argv[0] if argv else None, "same_verdicts": same,
                                        "index_html_bytes": html, "scenario_times_s": times})


if __name__ == "__main__":
    main(sys.argv[1:])
