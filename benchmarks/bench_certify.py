"""Certification speed (issue 39): ``python benchmarks/bench_certify.py``.

On the same regions: ricl.certify (branch and bound, then the arb recheck) against ricl's own falsifier
(:func:`ricl.verify.region.search`: 4096 Sobol samples and 8 IPOPT searches) and a plain grid (101 points per axis
through one ``Function.map``), medians of 3 interleaved rounds; boxes bounded per second; and what the thesis's
chapter-3 and chapter-4 gains give with ``ricl check --certify`` (status and seconds).  Targets: each certification
of a 2-3-dimensional inequality in seconds; the two gain files answer within 2 minutes each.
"""

from __future__ import annotations

import time
from pathlib import Path

import casadi as ca
import numpy as np
from timing import emit, interleaved, row

from ricl.verify import region
from ricl.verify.certify import certify
from ricl.verify.cli import main as ricl


def _problems() -> dict:
    """Lyapunov derivatives of known truth: V = |x|^2 along x' = -x + y, y' = -x - y + x^3 / 3 (2-D) and with
    z' = -z + x y (3-D); V' < 0 on the box outside a ball of radius 0.01."""
    x2 = ca.SX.sym("x", 2)
    f2 = ca.vertcat(-x2[0] + x2[1], -x2[0] - x2[1] + x2[0] ** 3 / 3)
    x3 = ca.SX.sym("x", 3)
    f3 = ca.vertcat(-x3[0] + x3[1], -x3[0] - x3[1] + x3[0] ** 3 / 3, -x3[2] + x3[0] * x3[1])
    return {"2-D": (x2, ca.jtimes(ca.sumsqr(x2), x2, f2), 1.0), "3-D": (x3, ca.jtimes(ca.sumsqr(x3), x3, f3), 0.8)}


def _grid(g: ca.Function, n: int, half: float, per_axis: int = 101):
    axes = [np.linspace(-half, half, per_axis)] * n
    pts = np.stack(np.meshgrid(*axes), axis=0).reshape(n, -1)
    f = g.map(pts.shape[1])
    return lambda: float(np.max(f(pts)))


def main() -> dict:
    rows, extra = [], {}
    for name, (x, vdot, half) in _problems().items():
        n = x.numel()
        g = ca.Function("g", [x], [vdot])
        lo, hi = -half * np.ones(n), half * np.ones(n)
        ball = (np.zeros(n), 0.01)
        result = certify(g, lo, hi, exclude=ball)
        assert result.status == "certified", result.summary()
        extra[f"{name}_boxes"] = len(result.boxes)
        extra[f"{name}_bounded"] = result.bounded
        names = [f"x{i}" for i in range(n)]
        ratio = vdot / ca.fmax(ca.sumsqr(x), 1e-4)
        t = interleaved({"certify": lambda g=g, lo=lo, hi=hi, ball=ball: certify(g, lo, hi, exclude=ball),
                         "falsifier": lambda r=ratio, x=x, names=names, lo=lo, hi=hi: region.search(
                             r, x, names, lo, hi),
                         "grid": _grid(g, n, half)}, repeats=3)
        rows.append(row(f"certify {name}", f"V' < 0 on [-{half}, {half}]^{n} outside a ball of radius 0.01 "
                        f"({len(result.boxes)} boxes, rechecked)", t["certify"], t["falsifier"],
                        "ricl's falsifier on the same box (a search, no proof)", unit="s", scale=1.0,
                        goal="seconds"))
        rows.append(row(f"grid {name}", f"a plain grid of 101^{n} points", t["certify"], t["grid"],
                        "the grid (a sample, no proof)", unit="s", scale=1.0))
        extra[f"{name}_boxes_per_s"] = result.bounded / float(np.median(t["certify"]))
    shipped = Path(__file__).resolve().parents[1] / "examples" / "gains"
    for gains in ("ch4-saturated-kinematic", "ch3-adaptive-impedance", "ch4-robust-dynamic"):
        t0 = time.perf_counter()
        rc = ricl(["check", str(shipped / f"{gains}.toml"), "--certify", "--json"])
        extra[f"{gains}_seconds"] = time.perf_counter() - t0
        extra[f"{gains}_exit"] = rc
    from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
    from ricl.ocp.proxemics import Human
    from ricl.verify.certify.feasibility import certify_band

    for label, velocity in (("static", (0.0, 0.0)), ("approaching", (-0.05, 0.0))):
        filt = UnicycleSafetyFilter([Human.make([3.0, 0.5], velocity, radius=1.2)])
        t0 = time.perf_counter()
        c = certify_band(filt, (0.0, 0.5))
        extra[f"cbf_{label}_band_0_0.5"] = {"status": c.status, "seconds": time.perf_counter() - t0,
                                            "boxes": len(c.boxes)}
    return emit("certify", rows, extra)


if __name__ == "__main__":
    out = main()
    print({k: v for k, v in out.items() if k not in ("rows", "machine")})
