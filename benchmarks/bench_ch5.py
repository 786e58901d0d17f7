"""Chapter-5 speed figures: ``python benchmarks/bench_ch5.py``.

ch5-sim over its full horizon (100 s at dt = 1 ms, 250-node networks: 100,000 RK4 steps of an ODE of
~19,000 instructions).  Issue 26, item 2 (rows in ``results/ch5.json``):
- the scenario's ``run`` in-process, warm (its compiled library cached), against the floor: the same
  100,000 steps through the simulator's compiled chain alone (``final_state``), both interleaved;
- the chain against its own floor: 4 x 100,000 evaluations of the ODE alone (RK4 evaluates it four times a step),
  compiled with the same flags (:data:`ricl.ocp.native.FLAGS`), chained 400 at a time;
- whole ``ricl simulate ch5-sim`` processes: "cold" with an empty compiled-code cache (a fresh
  RICL_CACHE_DIR: the step, its chain and the monitored chain are generated and compiled), "warm"
  with the cache that run left, against the in-process run.  Goal: 100 s in <= 2 s warm.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import subprocess
import sys
import tempfile
import time

import casadi as ca
import numpy as np
import timing

from ricl.verify import scenarios, schema
from ricl.verify.parts import mobile
from ricl.verify.scenarios import ch5_dynamic


def _process(env) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ricl.verify.cli", "simulate", "ch5-sim", "--json"], check=True,
                   capture_output=True, env=env)
    return time.perf_counter() - t0


def _ode_evaluations(ode: ca.Function, x0: np.ndarray, evaluations: int, per_call: int = 400):
    """A callable evaluating ``ode`` ``evaluations`` times in compiled chains of ``per_call`` (x <- x + 1e-300 x',
    so that every evaluation is needed and the state barely moves)."""
    from ricl.ocp.simulate import BufferedCall, compiled

    x, t = ca.MX.sym("x", ode.size1_in(1)), ca.MX.sym("t")
    u, p = ca.MX.sym("u", ode.size1_in(2)), ca.MX.sym("p", ode.size1_in(3))
    # fold: the chain keeps only its last state (a mapaccum would store every one, 1510 numbers a step)
    chain = ca.Function("ode_eval", [x, t, u, p], [x + 1e-300 * ode(t, x, u, p)]).fold(per_call)
    T, U, P = ca.MX.sym("T", 1, per_call), ca.MX.sym("U", u.numel(), per_call), ca.MX.sym("P", p.numel(), per_call)
    last = ca.Function("ode_evals_last", [x, T, U, P], [chain(x, T, U, P)])
    call = BufferedCall(compiled(last)[0])
    args = [x0.copy(), np.zeros((1, per_call)), np.zeros((u.numel(), per_call)), np.zeros((p.numel(), per_call))]
    evaluate = call.bind(args, [np.empty(x0.size)])

    def run(keep=call):   # the buffer lives as long as the callable (BufferedCall.bind)
        for _ in range(evaluations // per_call):
            evaluate()
    return run


def main() -> dict:
    sc = scenarios.get("ch5-sim")
    cfg = sc.resolve([])
    sc.run(cfg)   # the compiled library into this user's cache
    c = schema.parse(cfg, ch5_dynamic.FIELDS)
    ode, _, mon, _, loop = ch5_dynamic._functions(c, mobile.humans_of(c))
    from ricl.ocp.simulate import Simulator

    sim = Simulator(ode, float(c.dt), jit=True, chunk=int(c["every"]), monitor=mon)
    x0 = loop.initial(p=c.initial_pose, z=np.zeros(2), eta=np.zeros(3), z_f=np.zeros(2))
    steps = int(round(c.horizon / c.dt))
    evals = _ode_evaluations(ode, x0, 4 * steps)
    s = timing.interleaved({"run": lambda: sc.run(cfg), "floor": lambda: sim.final_state(x0, steps), "ode": evals}, 3)
    with tempfile.TemporaryDirectory() as tmp:
        cold = [_process({**os.environ, "RICL_CACHE_DIR": tmp})]
        warm = [_process({**os.environ, "RICL_CACHE_DIR": tmp}) for _ in range(3)]
    rows = [timing.row("2", "ch5-sim 100 s, run in-process (warm)", s["run"], s["floor"],
                       "compiled chain alone (final_state)", unit="s", scale=1.0, goal="<= 2 s"),
            timing.row("2", "ch5-sim 100 s, compiled chain (final_state)", s["floor"], s["ode"],
                       "its ODE alone, 4 evaluations per step (RK4's floor)", unit="s", scale=1.0),
            timing.row("2", "ch5-sim 100 s, ricl simulate process (warm)", warm, s["run"], "in-process run",
                       unit="s", scale=1.0, goal="<= 2 s"),
            timing.row("2", "ch5-sim 100 s, ricl simulate process (cold cache)", cold, warm, "warm process",
                       unit="s", scale=1.0)]
    return timing.emit("ch5", rows)


if __name__ == "__main__":
    main()
