"""JSON encoding of results: numpy arrays as lists, complex as [re, im], and the non-finite numbers
as the strings "nan", "inf" and "-inf" (JSON has no such numbers), so that a reader can tell them from
null, which means "not applicable"."""

from __future__ import annotations

import json
import math

import numpy as np

#: how nan, inf and -inf are written
NON_FINITE = ("nan", "inf", "-inf")


def plain(obj):
    """Recursively convert ``obj`` into JSON-safe Python values."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [plain(obj.real), plain(obj.imag)]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else NON_FINITE[0 if math.isnan(obj) else 1 if obj > 0 else 2]
    return obj


def dumps(obj) -> str:
    return json.dumps(plain(obj), indent=2)
