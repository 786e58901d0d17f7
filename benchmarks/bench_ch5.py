"""Chapter-5 speed figures: ``python benchmarks/bench_ch5.py``.

Target (issue 5): ch5-sim over its full horizon (100 s) at dt = 1 ms with 250-node networks
< 10 s wall.  Measured as whole ``ricl simulate ch5-sim`` processes: "cold" with an empty
compiled-model cache (a fresh TMPDIR: the RK4 step is generated and compiled, ~3 s), "warm" with
the cache that run left (medians of 3).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _process(env) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "verify.cli", "simulate", "ch5-sim", "--json"], check=True,
                   capture_output=True, env=env)
    return time.perf_counter() - t0


def main() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "TMPDIR": tmp}
        cold = _process(env)
        warm = statistics.median(_process(env) for _ in range(3))
    result = {"ch5_sim_100s_cold_process_s": cold, "ch5_sim_100s_warm_process_s": warm}
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
