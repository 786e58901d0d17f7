"""Every factory controller's ``step`` (issue 42, item 2): ``python benchmarks/bench_step.py``.

Target: each ``step`` <= 10 us.  Each controller made with its defaults (the blf and cbf ones with one zone,
impedance-adaptation with a 3-state problem while it explores) steps on float arrays of its inputs' sizes, the
calls of the controllers interleaved; the floor beside it is the same step's compiled function alone (its
native call on the packed argument, where the controller has one), so that the ratio is what ricl's Python
(the input checks, the bookkeeping) costs over the law's own arithmetic.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # tiny dense algebra is steadier on one BLAS thread

import time

import numpy as np
import timing

from ricl import controllers
from ricl.controllers.specs import SPECS
from ricl.ocp.proxemics import Human

CALLS = 3000
NEEDS = {"blf-kinematic": {"humans": [Human.make([1.0, -0.3], radius=0.4)]},
         "cbf-unicycle": {"humans": [Human.make([1.0, -0.3], radius=0.4)]},
         "impedance-adaptation": {"Q": np.eye(3), "R": np.eye(1), "K0": [[-1.0, -1.0, 1.0]], "explore_time": 100.0}}
#: a regular posture of each arm (the 7-joint arm's elbow and wrist bent)
GOOD_Q = {2: np.array([0.3, 1.2]), 7: np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])}
DT = 1e-3


def _inputs(name: str) -> list[np.ndarray]:
    return [GOOD_Q[i.size] if i.name == "q" else np.full(i.size, 0.1) for i in SPECS[name].inputs]


def _native(c):
    """The controller's compiled step function and its packed argument's size, or None."""
    fn = getattr(c, "_native", None) or getattr(c, "_tick", None)
    return fn if fn is not None and getattr(fn, "native", False) else None


def main() -> dict:
    names = [n for n, s in SPECS.items() if s.inputs]
    made = {n: controllers.make(n, **NEEDS.get(n, {})) for n in names}
    args = {n: _inputs(n) for n in names}
    for n, c in made.items():   # compiled and warm
        for k in range(3):
            c.step(k * DT, *args[n], *((DT,) if SPECS[n].dt else ()))
    times = {n: [] for n in names}
    floors = {n: [] for n in names}
    for k in range(CALLS):   # the controllers in turn, so that load falls on all alike
        t = (k + 3) * DT
        for n in names:
            c, a = made[n], args[n]
            extra = (DT,) if SPECS[n].dt else ()
            t0 = time.perf_counter()
            c.step(t, *a, *extra)
            times[n].append(time.perf_counter() - t0)
    for n in names:   # the compiled step alone, on the argument the last step packed
        fn = _native(made[n])
        if fn is None:
            continue
        x = fn._in.copy()
        for _ in range(CALLS):
            t0 = time.perf_counter()
            fn(x)
            floors[n].append(time.perf_counter() - t0)
    rows = []
    for n in names:
        floor, what = (floors[n], "its compiled step alone") if floors[n] else (times["adaptive-impedance"],
                                                                                  "adaptive-impedance's step")
        rows.append(timing.row("2", f"{n} step", times[n], floor, what, unit="µs", scale=1e6, goal="<= 10 µs"))
    return timing.emit("step", rows)


if __name__ == "__main__":
    main()
