"""Chapter-4 speed figures (medians): run ``python benchmarks/bench_ch4.py``.

Target (issue 4): 60 s of ch4-tracking at dt = 1 ms < 0.5 s wall.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

from ricl.ocp.simulate import Simulator
from ricl.verify import config
from ricl.verify.scenarios import ch4


def main() -> dict:
    cfg = config.merge(ch4.SCHEMA, {})
    t0 = time.perf_counter()
    ch4.run(cfg)
    first = time.perf_counter() - t0  # includes building and compiling the loop
    ode, *_ = ch4._functions(cfg)
    sim = Simulator(ode, cfg["dt"], jit=True)
    x0 = np.concatenate([cfg["initial_pose"], np.zeros(9)])
    sim.final_state(x0, 60000)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        sim.final_state(x0, 60000)
        times.append(time.perf_counter() - t0)
    full = statistics.median([_timed(lambda: ch4.run(cfg)) for _ in range(3)])
    result = {"ch4_tracking_60s_steps_only_s": statistics.median(times), "ch4_tracking_run_s": full,
              "ch4_tracking_first_run_with_compile_s": first}
    print(json.dumps(result, indent=2))
    return result


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
