"""Sweep speed-up on Dask: ``python benchmarks/bench_sweep.py [SAMPLES [REPEATS]]`` (default 1000, 1).

Target (issue 8): a 1000-sample sweep of ch5-kobuki over the initial pose and the zone position
finishes on this 2-core machine, gives the same aggregate with 1 and 2 workers (same seed), and
runs >= 1.7x faster on 2 workers than on 1 (both through a Dask LocalCluster, so that the
comparison is of the same code path; the serial in-process path is timed too).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # as in Dask's workers: the serial path on equal terms

import json
import statistics
import sys
import time

import timing

from ricl.verify import sweep

VARY = {"initial_pose.0": "uniform(-0.3, 0.3)", "initial_pose.1": "uniform(-0.3, 0.3)",
        "initial_pose.2": "uniform(-0.5, 0.5)", "humans.0.center.0": "uniform(0.8, 1.4)",
        "humans.0.center.1": "uniform(-0.6, 0.0)"}


def main(samples: int = 1000, repeats: int = 1) -> dict:
    spec = sweep.SweepSpec("ch5-kobuki", VARY, samples, seed=7)
    sweep.run(sweep.SweepSpec("ch5-kobuki", VARY, 4, seed=99))          # warm the compiled-model cache
    sweep._Dask(1, None).close()                                         # and this process's Dask imports
    res, wall = {}, {"serial": [], "dask-1": [], "dask-2": []}
    for _ in range(repeats):   # the three paths in turn, so that load falls on all alike
        for label, workers in (("serial", 1), ("dask-1", None), ("dask-2", 2)):
            t0 = time.perf_counter()
            if workers is None:   # one worker process through Dask: the same path as dask-2
                res[label] = _dask_one(spec)
            else:
                res[label] = sweep.run(spec, workers=workers)
            wall[label].append(time.perf_counter() - t0)
    same = res["serial"]["claims"] == res["dask-1"]["claims"] == res["dask-2"]["claims"]
    med = {k: statistics.median(v) for k, v in wall.items()}
    out = {"samples": samples, "wall_s": wall, "speedup_2_vs_1_dask": med["dask-1"] / med["dask-2"],
           "speedup_2_vs_serial": med["serial"] / med["dask-2"], "same_aggregate": same,
           "fraction_holds": {k: v["fraction_holds"] for k, v in res["dask-2"]["claims"].items()}}
    print(json.dumps(out, indent=2))
    timing.emit("sweep", [timing.row("6", f"ch5-kobuki sweep, {samples} samples, 2 Dask workers", wall["dask-2"],
                                     wall["serial"], "serial, in-process", unit="s", scale=1.0,
                                     goal="speed-up (1 / ratio) >= 1.8"),
                          timing.row("6", f"ch5-kobuki sweep, {samples} samples, 2 Dask workers", wall["dask-2"],
                                     wall["dask-1"], "1 Dask worker", unit="s", scale=1.0)],
                {"same_aggregate": same})
    return out


def _dask_one(spec):
    """sweep.run with a LocalCluster of one worker process."""
    orig = sweep.executor
    sweep.executor = lambda workers=1, scheduler=None, notes=None: sweep._Dask(1, None)
    try:
        return sweep.run(spec, workers=1)
    finally:
        sweep.executor = orig


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))   # [SAMPLES [REPEATS]]
