"""Issue 42 item 1: a 1000-human crowd's memory, flat in the horizon.

``python benchmarks/bench_crowd.py`` runs cbf-crowd with 1000 walking humans (``ricl.verify.parts.filter_loop.crowd``)
for 60 s and, as its floor, for 5 s, each in a fresh process (the peak resident memory is the process's, from
``getrusage``), the run, its claims and its summary; a horizon-independent run has a ratio near 1.  The rows go to
``results/crowd.json`` (``performance_table.py``: the README's table).
"""

from __future__ import annotations

import json
import subprocess
import sys

import timing

CHILD = r"""
import json, resource, sys, time
from ricl.verify import scenarios, schema
from ricl.verify.parts.filter_loop import crowd
sc = scenarios.get("cbf-crowd")
cfg = schema.plain(sc.resolve([f"horizon={sys.argv[1]}"]))
cfg["humans"] = crowd(1000)
t0 = time.perf_counter()
r = sc.run(cfg)
verdicts = {v.id: v.verdict for v in sc.claims(r)}
sc.summary(r)
print(json.dumps({"peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "verdicts": verdicts,
                  "seconds": time.perf_counter() - t0}))
"""


def peak(horizon: float) -> dict:
    """The peak resident memory [MB] of a fresh process running the crowd for ``horizon`` seconds."""
    out = subprocess.run([sys.executable, "-c", CHILD, str(horizon)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    long, short = peak(60.0), peak(5.0)
    print(json.dumps({"60 s": long, "5 s": short}, indent=1))
    if long["verdicts"] != short["verdicts"]:
        print("the verdicts differ between the horizons (not a memory question; see the runs above)")
    timing.emit("crowd", [timing.row("1", "cbf-crowd, 1000 humans, 60 s: peak memory (run, claims, summary)",
                                     [long["peak_mb"]], [short["peak_mb"]], "the same crowd for 5 s", unit="MB",
                                     scale=1.0, goal="<= 1 GB, flat in the horizon")])


if __name__ == "__main__":
    main()
