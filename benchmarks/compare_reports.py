"""Compare two ``report.json`` files: ``python benchmarks/compare_reports.py OLD NEW``.

A refactoring must leave every verdict and every number of ``ricl report`` as it was. This script
walks both documents and lists each difference by its path; it ignores what is not a result of the
computation: wall times and other timings (keys ending in ``wall_time_s`` or ``_us``, and :data:`TIMINGS`), the
``reproducibility`` block (versions, git revision) and the report's own ``path``. Floats must be
equal to ``--rtol`` (default 0: bit-identical). Exit status 0 when nothing differs, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

IGNORED = ("reproducibility", "path")


#: what the MuJoCo scenarios time of their own runs (seconds of physics and of the controller, simulated seconds
#: per wall second)
TIMINGS = ("physics_s", "controller_s", "real_time_factor")


def _ignored(key: str) -> bool:
    return key in IGNORED or key in TIMINGS or key.endswith("wall_time_s") or key.endswith("_us")


def differences(old, new, rtol: float = 0.0, path: str = "") -> list[str]:
    """Every path where ``old`` and ``new`` differ, with both values."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for key in sorted(set(old) | set(new)):
            if _ignored(key):
                continue
            if key not in old or key not in new:
                out.append(f"{path}.{key}: only in {'new' if key not in old else 'old'}")
                continue
            out += differences(old[key], new[key], rtol, f"{path}.{key}")
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{path}: length {len(old)} -> {len(new)}"]
        pairs = enumerate(zip(old, new, strict=True))
        return [d for i, (a, b) in pairs for d in differences(a, b, rtol, f"{path}[{i}]")]
    if isinstance(old, float) and isinstance(new, float):
        same = (old == new or (math.isnan(old) and math.isnan(new))
                or math.isclose(old, new, rel_tol=rtol, abs_tol=0.0))
        return [] if same else [f"{path}: {old!r} -> {new!r}"]
    return [] if old == new and type(old) is type(new) else [f"{path}: {old!r} -> {new!r}"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rtol", type=float, default=0.0, help="relative tolerance on floats (default 0)")
    args = p.parse_args(argv)
    with open(args.old) as f_old, open(args.new) as f_new:
        diffs = differences(json.load(f_old), json.load(f_new), args.rtol)
    print("\n".join(diffs) if diffs else "identical (timings and reproducibility block aside)")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
