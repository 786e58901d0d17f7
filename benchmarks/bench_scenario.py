"""Issue 26, item 1: what a scenario's run costs beyond its simulation (``python benchmarks/bench_scenario.py``).

For 60 s of ch4-tracking-kanayama and for a ch5-kobuki sweep sample (a zone position the process has
not run before; its loop is compiled once for every placement), interleaved, warm (compiled code
cached): the scenario's ``run`` in-process against
- its simulation: ``Simulator.run`` of the same steps with the same signals in the chain, and
- the bare chain: the same steps without signals, and ``final_state`` (no trajectory at all).
Goal: run <= 1.5x its simulation.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import timing

from ricl.ocp.simulate import Simulator
from ricl.verify import scenarios, schema
from ricl.verify.parts import barrier_loop, mobile
from ricl.verify.scenarios import ch4

REPEATS = 15


def ch4_rows() -> list[dict]:
    sc = scenarios.get("ch4-tracking-kanayama")
    cfg = sc.resolve([])
    c = schema.parse(cfg, ch4.FIELDS)
    ode, sig, *_ = ch4._functions(c)
    dt, n = float(c.dt), int(round(c.horizon / c.dt))
    with_signals = Simulator(ode, dt, jit=True, signals=sig)
    bare = Simulator(ode, dt, jit=True)
    x0 = np.concatenate([c.initial_pose, np.zeros(9)])
    s = timing.interleaved({"run": lambda: sc.run(cfg), "sim": lambda: with_signals.run(x0, n),
                            "bare": lambda: bare.run(x0, n), "final": lambda: bare.final_state(x0, n)}, REPEATS)
    what = "ch4-tracking-kanayama 60 s"
    return [timing.row("1", what, s["run"], s["sim"], "Simulator.run with signals", goal="<= 1.5"),
            timing.row("1", what, s["run"], s["bare"], "Simulator.run, no signals"),
            timing.row("1", what, s["run"], s["final"], "final_state")]


def ch5_rows() -> list[dict]:
    sc = scenarios.get("ch5-kobuki")
    rng = np.random.default_rng(0)
    centers = iter(rng.uniform(0.8, 1.4, 10 * (REPEATS + 2)))

    def sample():   # a fresh zone position each call, as in a sweep
        return sc.run(sc.resolve([f"humans.0.center.0={next(centers):.6f}"]))

    c = schema.parse(sc.resolve([]), barrier_loop.FIELDS)
    ode, sig, _, par = barrier_loop.loop_functions(c, mobile.humans_of(c), parametric=True)
    dt, n = float(c.dt), int(round(c.horizon / c.dt))
    with_signals = Simulator(ode, dt, jit=True, signals=sig)
    x0 = np.concatenate([c.initial_pose, c.eta0])
    s = timing.interleaved({"run": sample, "sim": lambda: with_signals.run(x0, n, p=par),
                            "final": lambda: with_signals.final_state(x0, n, p=par)}, REPEATS)
    what = "ch5-kobuki sweep sample"
    return [timing.row("1", what, s["run"], s["sim"], "Simulator.run with signals", goal="<= 1.5"),
            timing.row("1", what, s["run"], s["final"], "final_state")]


def main() -> dict:
    return timing.emit("scenario", ch4_rows() + ch5_rows())


if __name__ == "__main__":
    main()
