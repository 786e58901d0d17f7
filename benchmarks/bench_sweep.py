"""Sweep speed-up on Dask: ``python benchmarks/bench_sweep.py [SAMPLES [REPEATS]]`` (default 1000, 1).

Target (issue 42, item 7): a 40-sample sweep of ch5-kobuki over the initial pose and the zone position runs
>= 1.8x faster on 2 workers than serially in-process, with the same aggregate.  Timed in turn: the serial
path, Dask with 1 worker and with 2, and the floor of two workers on this machine: two plain processes
started together, each running half the samples (no scheduler; what two cores give two independent
processes, whose shared caches and clock make each slower than one alone).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # as in Dask's workers: the serial path on equal terms

import json
import statistics
import subprocess
import sys
import time
from dataclasses import asdict

import timing

from ricl.verify import sweep

VARY = {"initial_pose.0": "uniform(-0.3, 0.3)", "initial_pose.1": "uniform(-0.3, 0.3)",
        "initial_pose.2": "uniform(-0.5, 0.5)", "humans.0.center.0": "uniform(0.8, 1.4)",
        "humans.0.center.1": "uniform(-0.6, 0.0)"}


def main(samples: int = 1000, repeats: int = 1) -> dict:
    spec = sweep.SweepSpec("ch5-kobuki", VARY, samples, seed=7)
    sweep.run(sweep.SweepSpec("ch5-kobuki", VARY, 4, seed=99))          # warm the compiled-model cache
    sweep._Dask(1, None).close()                                         # and this process's Dask imports
    res, wall = {}, {"serial": [], "dask-1": [], "dask-2": [], "pair": []}
    for _ in range(repeats):   # the paths in turn, so that load falls on all alike
        for label, workers in (("serial", 1), ("dask-1", None), ("dask-2", 2), ("pair", 0)):
            t0 = time.perf_counter()
            if workers == 0:
                _pair(spec)
            elif workers is None:   # one worker process through Dask: the same path as dask-2
                res[label] = _dask_one(spec)
            else:
                res[label] = sweep.run(spec, workers=workers)
            wall[label].append(time.perf_counter() - t0)
    same = res["serial"]["claims"] == res["dask-1"]["claims"] == res["dask-2"]["claims"]
    med = {k: statistics.median(v) for k, v in wall.items()}
    out = {"samples": samples, "wall_s": wall, "speedup_2_vs_1_dask": med["dask-1"] / med["dask-2"],
           "speedup_pair_vs_serial": med["serial"] / med["pair"],
           "speedup_2_vs_serial": med["serial"] / med["dask-2"], "same_aggregate": same,
           "fraction_holds": {k: v["fraction_holds"] for k, v in res["dask-2"]["claims"].items()}}
    print(json.dumps(out, indent=2))
    timing.emit("sweep", [timing.row("6", f"ch5-kobuki sweep, {samples} samples, 2 Dask workers", wall["dask-2"],
                                     wall["serial"], "serial, in-process", unit="s", scale=1.0,
                                     goal="speed-up (1 / ratio) >= 1.8"),
                          timing.row("6", f"ch5-kobuki sweep, {samples} samples, 2 Dask workers", wall["dask-2"],
                                     wall["pair"], "two plain processes, half the samples each (the machine's "
                                     "floor for two)", unit="s", scale=1.0),
                          timing.row("6", f"ch5-kobuki sweep, {samples} samples, 2 Dask workers", wall["dask-2"],
                                     wall["dask-1"], "1 Dask worker", unit="s", scale=1.0)],
                {"same_aggregate": same})
    return out


def _pair(spec) -> None:
    """The samples split between two plain Python processes started together (even and odd indices, each run
    serially): what two cores give two independent processes here, with no scheduler between them."""
    code = ("import sys; from ricl.verify import sweep; sweep.evaluate_batch(eval(sys.argv[1]), "
            "list(range(int(sys.argv[2]), int(sys.argv[3]), 2)))")
    procs = [subprocess.Popen([sys.executable, "-c", code, repr(asdict(spec)), str(k), str(spec.samples)])
             for k in (0, 1)]
    for p in procs:
        if p.wait() != 0:
            raise RuntimeError("a process of the pair failed")


def _dask_one(spec):
    """sweep.run with a LocalCluster of one worker process."""
    orig = sweep.executor
    sweep.executor = lambda workers=1, scheduler=None, notes=None, **_: sweep._Dask(1, None)
    try:
        return sweep.run(spec, workers=1)
    finally:
        sweep.executor = orig


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))   # [SAMPLES [REPEATS]]
