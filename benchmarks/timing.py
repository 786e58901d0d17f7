"""Shared timing helpers of the issue-26 benchmarks: samples, medians with min–max, ratios to a floor.

Every figure is a list of wall-clock samples; a row compares ricl's figure with a floor (or peer)
measured in the same run, interleaved so that machine load affects both alike.  ``emit`` prints
the rows and stores them as ``benchmarks/results/NAME.json`` (written to a temporary file and
renamed), which ``performance_table.py`` turns into the README's performance table.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

RESULTS = Path(__file__).with_name("results")


def interleaved(fns: dict[str, Callable[[], object]], repeats: int, warmup: int = 1) -> dict[str, list[float]]:
    """Wall seconds of each callable, ``repeats`` rounds, each round calling every one once."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    out: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            out[k].append(time.perf_counter() - t0)
    return out


def summary(samples: list[float], scale: float = 1.0) -> dict:
    """Median, min and max of ``samples`` times ``scale``, and the number of samples."""
    xs = [s * scale for s in samples]
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "repeats": len(xs)}


def row(item: str, what: str, ricl: list[float], floor: list[float], floor_is: str, *,
        unit: str = "ms", scale: float = 1e3, goal: str = "") -> dict:
    """One comparison: ricl's samples against the floor's, both in ``unit`` (seconds times ``scale``)."""
    r, f = summary(ricl, scale), summary(floor, scale)
    return {"item": item, "what": what, "unit": unit, "ricl": r, "floor": f, "floor_is": floor_is,
            "ratio": r["median"] / f["median"], "goal": goal}


def machine() -> dict:
    """What the figures were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
            "date": time.strftime("%Y-%m-%d")}


def fmt(s: dict, unit: str) -> str:
    """``median (min–max) unit`` with three significant digits."""
    return f"{s['median']:.3g} ({s['min']:.3g}–{s['max']:.3g}) {unit}"


def emit(name: str, rows: list[dict], extra: dict | None = None) -> dict:
    """Print the rows and store them in ``results/NAME.json`` (atomically)."""
    doc = {"benchmark": name, "machine": machine(), "rows": rows, **(extra or {})}
    for r in rows:
        print(f"[{r['item']}] {r['what']}: ricl {fmt(r['ricl'], r['unit'])}, {r['floor_is']} "
              f"{fmt(r['floor'], r['unit'])}, ratio {r['ratio']:.2f} (n = {r['ricl']['repeats']})"
              + (f"; goal {r['goal']}" if r["goal"] else ""))
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    os.replace(tmp, path)
    return doc
