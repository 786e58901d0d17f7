r"""Gaussian radial-basis-function networks (5.1)-(5.4) and the GL operator (5.5), vectorised.

phi_i(kappa) = exp(-(kappa - nu_i)' (kappa - nu_i) / delta_i^2) (5.2);  a_hat = w' phi (5.4).
A matrix function A(kappa) (n1 x n2) is approximated element-wise,
A_hat = {W}' . {Phi}, with a weight vector and a basis vector per element (5.5).

Centres and widths are data (``RBFLayer``); every evaluation is a matrix expression over all
nodes at once (no Python loop over nodes), so 250 nodes per element cost one CasADi
expression each.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError


@dataclass(frozen=True)
class RBFLayer:
    """Centres ``centers`` (n_w, n_kappa) and widths ``widths`` (n_w,) of the Gaussians (5.2).

    Parameters
    ----------
    centers : (n_w, n_kappa) ndarray
        Centres of the Gaussians, in the input's units.
    widths : (n_w,) ndarray
        Their widths, same units.
    """

    centers: np.ndarray
    widths: np.ndarray

    def __post_init__(self):
        c = validate.matrix("rbf.centers", self.centers)
        w = validate.vector("rbf.widths", self.widths, c.shape[0])
        if np.any(w <= 0):
            raise InputError("rbf.widths", "every width must be > 0")
        object.__setattr__(self, "centers", c)
        object.__setattr__(self, "widths", w)

    @property
    def n(self) -> int:
        return self.centers.shape[0]

    @staticmethod
    def grid(n_nodes: int, n_inputs: int, low: float = -10.0, high: float = 10.0, seed: int = 0,
             width: float | None = None) -> RBFLayer:
        """``n_nodes`` centres spread evenly over [low, high]^n_inputs (a scrambled Halton
        sequence, seeded: 5.5 gives 250 nodes "evenly distributed in [-10, 10]", which no regular
        grid does in several dimensions), common width (default: twice the mean spacing per axis,
        2 (high - low) / n_nodes^(1/n_inputs); with the spacing itself the Gaussians overlap too
        little and a least-squares fit of sin x cos(y/2) misses by 0.1 instead of 4e-4))."""
        from ricl.ocp.sequences import scrambled

        low, high = validate.number("low", low), validate.number("high", high)
        if high <= low:
            raise InputError("high", f"must be > low = {low:g}, got {high:g}")
        u = scrambled("halton", n_inputs, n_nodes, seed)
        centers = low + (high - low) * u
        w = width if width is not None else 2.0 * (high - low) / n_nodes ** (1.0 / n_inputs)
        return RBFLayer(centers, np.full(n_nodes, float(w)))

    def phi(self, kappa):
        """(n_w,) basis vector (5.2) for a CasADi or numpy input kappa (n_kappa,); a numpy
        batch (N, n_kappa) gives (N, n_w)."""
        C = self.centers
        if isinstance(kappa, (ca.SX, ca.MX)):
            # -|kappa - c_i|^2 / w_i^2 expanded: (2 c_i' kappa - |c_i|^2 - |kappa|^2) / w_i^2, one
            # matrix-vector product instead of n_kappa differences and squares per node
            w2 = self.widths**2
            lin = ca.mtimes(ca.DM(2 * C / w2[:, None]), kappa) - ca.DM((C * C).sum(1) / w2)
            return ca.exp(lin - ca.dot(kappa, kappa) * ca.DM(1 / w2))
        k = np.asarray(kappa, float)
        if k.ndim == 2:  # a batch (N, n_kappa) -> (N, n_w)
            d2 = (k * k).sum(1)[:, None] - 2 * k @ C.T + (C * C).sum(1)[None, :]
            return np.exp(-np.maximum(d2, 0.0) / self.widths**2)
        d = k[None, :] - C
        return np.exp(-np.sum(d * d, axis=1) / self.widths**2)


def gl_product(W, Phi, shape: tuple[int, int]):
    """The GL operator (5.5): A_hat[i, j] = W[i, j]' Phi[i, j].

    ``W`` and ``Phi`` are (n1 n2, n_w) stacks of the per-element weight and basis vectors in
    row-major element order; the result is the (n1, n2) matrix (CasADi or numpy).

    Parameters
    ----------
    W : (n1 n2, n_w) array_like or casadi.SX
        Weight vectors, one row per matrix element.
    Phi : (n1 n2, n_w) array_like or casadi.SX
        Basis vectors, one row per element.
    shape : tuple of int
        (n1, n2).
    """
    n1, n2 = shape
    if isinstance(W, (ca.SX, ca.MX)) or isinstance(Phi, (ca.SX, ca.MX)):
        return ca.reshape(ca.sum2(W * Phi), n2, n1).T
    return np.sum(np.asarray(W) * np.asarray(Phi), axis=1).reshape(n1, n2)
