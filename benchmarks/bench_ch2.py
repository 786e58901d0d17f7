"""Chapter-2 speed figures (medians over repeats): run ``python benchmarks/bench_ch2.py``.

Targets (issue 2): ``ricl lqr`` on a 3-state problem < 1.0 s for the whole process;
``ricl adp`` on ch2-mds < 2 s; one policy-iteration step from collected data < 1 ms.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def wall(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def toml_of(cfg: dict) -> str:
    lines = []
    for table, values in cfg.items():
        if not isinstance(values, dict):
            continue
        lines.append(f"[{table}]")
        for k, v in values.items():
            if v is not None:
                lines.append(f"{k} = {json.dumps(v)}")
    return "\n".join(lines) + "\n"


def main() -> dict:
    from ricl.controllers import adp
    from ricl.verify import adp_world, interaction_input, scenarios

    ricl = shutil.which("ricl") or str(Path(sys.executable).with_name("ricl"))
    cfg = scenarios.get("ch2-mds").parameters()
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "ch2-mds.toml")
        Path(path).write_text(toml_of(cfg))
        lqr_s = wall([ricl, "lqr", path, "--json"], 10)
        adp_s = wall([ricl, "adp", path, "--json"], 5)
    pr = interaction_input.problem(cfg)
    settings = interaction_input.adp_settings(cfg)
    data = adp_world.collect(pr, settings)
    ev = adp._Evaluator(data, pr.Q, pr.R)
    K = pr.default_K0()
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        ev.solve(K)
    pi_us = (time.perf_counter() - t0) / n * 1e6
    loop = adp_world.Loop(pr, 1e-3)
    s0 = np.zeros(loop.sim.nx)
    s0[:pr.p] = pr.xi0
    par = np.concatenate([K.ravel(order="F"), [1.0]])
    loop.sim.run(s0, 1000, p=par)
    reps = [time.perf_counter()]
    for _ in range(20):
        loop.sim.run(s0, 1000, p=par)
        reps.append(time.perf_counter())
    rk4_ms = statistics.median(np.diff(reps)) * 1e3
    result = {"ricl_lqr_process_s": lqr_s, "ricl_adp_ch2_mds_process_s": adp_s,
              "policy_iteration_step_us": pi_us, "rk4_1000_steps_ms": rk4_ms}
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
