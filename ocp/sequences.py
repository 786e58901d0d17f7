"""Scrambled low-discrepancy point sets (``scipy.stats.qmc``'s Sobol and Halton sequences), kept on disk.

A point set is a function of (kind, dimension, count, seed) and scipy's version alone, so it is computed once
and stored as ``.npy`` in the folder of ricl's compiled code (:func:`ricl.ocp.native.cache_folder`).  A later
process loads it without importing ``scipy.stats``, whose import is a large part of a short scenario's
time in a new process (a sweep's worker, a ``ricl verify`` call).  A stored file that does not hold an (n, d) array
of finite numbers in [0, 1) is computed and written again.
"""

from __future__ import annotations

import numpy as np

from .files import staged

KINDS = ("sobol", "halton")


def scrambled(kind: str, d: int, n: int, seed: int) -> np.ndarray:
    """The first ``n`` points of the scrambled ``kind`` sequence in [0, 1)^d, as scipy's
    ``qmc.Sobol(d, scramble=True, seed=seed).random(n)`` (or ``qmc.Halton``) returns them.

    Parameters
    ----------
    kind : {"sobol", "halton"}
        The sequence.
    d : int
        Dimension, >= 1.
    n : int
        Number of points, >= 1 (a power of two keeps a Sobol set balanced).
    seed : int
        Seed of the scrambling, >= 0.
    """
    import scipy

    from .native import cache_folder

    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    try:
        path = cache_folder() / f"{kind}-d{d}-n{n}-seed{seed}-scipy{scipy.__version__}.npy"
    except (OSError, ValueError):   # no private cache folder: computed every time
        return _compute(kind, d, n, seed)
    try:
        U = np.load(path, allow_pickle=False)
        if U.shape == (n, d) and U.dtype == np.float64 and np.all((U >= 0) & (U < 1)):
            return U
    except (OSError, ValueError):
        pass
    U = _compute(kind, d, n, seed)
    try:
        with staged(path) as tmp:
            np.save(tmp, U)
    except OSError:
        pass
    return U


def _compute(kind: str, d: int, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    engine = qmc.Sobol(d, scramble=True, seed=seed) if kind == "sobol" else qmc.Halton(d=d, scramble=True, seed=seed)
    return engine.random(n)
