"""LAPACK's drivers called directly on the small dense matrices of ricl's input checks and certificates.

For a 3x3 matrix numpy.linalg's wrappers (type dispatch, error state, copies) cost several times the LAPACK call
itself; these take float64 (complex128 for :func:`singular_values`) arrays, call the driver through
``scipy.linalg.lapack`` and fall back to numpy.linalg where the driver reports a failure, so that the answer is
numpy's whenever LAPACK's is not available.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack


def eigenvalues(a: np.ndarray) -> np.ndarray:
    """The eigenvalues of the real square matrix ``a`` (complex; LAPACK ``dgeev``, no eigenvectors).

    Parameters
    ----------
    a : (n, n) ndarray
        A real float64 matrix.
    """
    wr, wi, _, _, info = lapack.dgeev(a, compute_vl=0, compute_vr=0)
    if info != 0:
        return np.linalg.eigvals(a)
    return wr + 1j * wi


def symmetric_eigenvalues(a: np.ndarray) -> np.ndarray:
    """The eigenvalues, ascending, of the real symmetric matrix ``a`` (LAPACK ``dsyev``, its lower triangle).

    Parameters
    ----------
    a : (n, n) ndarray
        A real symmetric float64 matrix.
    """
    w, _, info = lapack.dsyev(a, compute_v=0, lower=1)
    if info != 0:
        return np.linalg.eigvalsh(a)
    return w


def singular_values(m: np.ndarray) -> np.ndarray:
    """The singular values, descending, of the real or complex matrix ``m`` (LAPACK ``dgesdd`` / ``zgesdd``).

    Parameters
    ----------
    m : (r, c) ndarray
        A float64 or complex128 matrix.
    """
    _, s, _, info = (lapack.zgesdd if np.iscomplexobj(m) else lapack.dgesdd)(m, compute_uv=0)
    if info != 0:
        return np.linalg.svd(m, compute_uv=False)
    return s


def positive_definite(a: np.ndarray) -> bool:
    """Whether the symmetric ``a`` is positive definite: its Cholesky factorisation exists (LAPACK ``dpotrf``).

    Parameters
    ----------
    a : (n, n) ndarray
        A real symmetric float64 matrix.
    """
    return lapack.dpotrf(a)[1] == 0


def solve_positive_definite(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """X with ``a`` X = ``b`` for a symmetric positive definite ``a`` (LAPACK ``dposv``: Cholesky).

    Parameters
    ----------
    a : (n, n) ndarray
        A real symmetric positive definite float64 matrix.
    b : (n,) or (n, k) ndarray
        The right-hand side(s).
    """
    _, x, info = lapack.dposv(a, b)
    if info != 0:
        return np.linalg.solve(a, b)
    return x


def frobenius(a: np.ndarray) -> float:
    """||a||_F of a real array (one dot product, no copy).

    Parameters
    ----------
    a : ndarray
        A real float64 array of any shape.
    """
    v = a.ravel()
    return math.sqrt(float(np.dot(v, v)))
