"""Environments of chapter 3 as CasADi expressions: the radial force field (3.49) and a
stiff 1-D wall (the deformable surface of the experiment in 3.5).

Each also identifies its numbers from measured interaction: ``identify(X, F)`` fits them to the
positions X (k, 2) [m] where a force F (k, 2) [N] was measured, by linear least squares on the
samples in contact, and returns None when the samples cannot determine them."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError


@dataclass(frozen=True)
class RadialField:
    """(3.49): f = K_E (r0 - r) n inside the disc r <= r0, 0 outside; n points from the centre
    ``center`` [m] to the interaction point, ``stiffness`` K_E [N/m], ``radius`` r0 [m].  The centre has
    2 entries (the thesis's plane) or 3 (a ball, for a spatial arm).

    Parameters
    ----------
    center : array_like, shape (2,) or (3,)
        Centre of the field's disc (or ball) [m].
    radius : float
        Radius r0 of the region in contact [m], > 0.
    stiffness : float
        Stiffness K_E of the environment [N/m], >= 0.
    """

    center: np.ndarray
    radius: float
    stiffness: float

    def __post_init__(self):
        c = validate.vector("field.center", self.center)
        if c.size not in (2, 3):
            raise InputError("field.center", f"expected 2 entries (planar) or 3 (spatial), got {c.size}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", validate.positive("field.radius", self.radius))
        object.__setattr__(self, "stiffness", validate.positive("field.stiffness", self.stiffness, allow_zero=True))

    def parameters(self) -> np.ndarray:
        """[center (2 or 3), radius, stiffness]: the numbers :meth:`force` may take symbolically."""
        return np.array([*self.center, self.radius, self.stiffness])

    def force(self, x, p=None):
        """Interaction force on the robot at position x; ``p`` overrides :meth:`parameters`
        (e.g. with CasADi symbols, so that one compiled loop serves many fields)."""
        p, m = self.parameters() if p is None else p, self.center.size
        d = x - ca.vertcat(*[p[i] for i in range(m)])
        r = ca.sqrt(ca.dot(d, d) + 1e-12)  # n is undefined at the centre itself
        return p[m + 1] * ca.fmax(0.0, p[m] - r) * d / r

    def function(self) -> ca.Function:
        x = ca.SX.sym("x", self.center.size)
        return ca.Function("field", [x], [self.force(x)], ["x"], ["f"])

    @classmethod
    def identify(cls, X, F, noise: float = 0.0) -> RadialField | None:
        """The field (3.49) that explains forces F measured at positions X.

        Inside the disc each force points away from the centre c, so c is the least-squares
        intersection of the lines through X_k along F_k; then |F_k| = K_E r0 - K_E |X_k - c| is
        linear in (K_E r0, K_E).  Exact for noise-free samples; ``noise`` (the force sensor's standard
        deviation per component [N]) keeps only forces above 10 noise as contact, and the lines are
        weighted by |F|^2 since a noisy force's direction errs by ~noise/|F|.  None with fewer than
        three contact samples or (nearly) parallel forces, which leave c undetermined.
        """
        X, F = _contact(X, F, noise)
        if len(X) < 3:
            return None
        mag = np.linalg.norm(F, axis=1)
        n = F / mag[:, None]
        P = (mag**2)[:, None, None] * (np.eye(X.shape[1])[None] - n[:, :, None] * n[:, None, :])   # across a line
        A = P.sum(axis=0)
        if np.linalg.cond(A) > 1e8:
            return None
        c = np.linalg.solve(A, np.einsum("kij,kj->i", P, X))
        d = np.linalg.norm(X - c, axis=1)
        (k_r0, k), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(d), -d]), mag, rcond=None)
        if not (k > 0 and k_r0 > 0):
            return None
        return cls(c, k_r0 / k, k)


@dataclass(frozen=True)
class Wall:
    """A deformable surface along x (3.5 analogue): f = -stiffness (x - position) for x > position
    (pushes back toward smaller x), 0 before contact; acts on coordinate ``axis``.

    Parameters
    ----------
    position : float
        Position of the undeformed surface along ``axis`` [m].
    stiffness : float
        Stiffness of the surface [N/m], >= 0.
    axis : int, optional
        Index of the coordinate the wall acts on (0 = x, the default).
    """

    position: float
    stiffness: float
    axis: int = 0

    def __post_init__(self):
        object.__setattr__(self, "position", validate.number("wall.position", self.position))
        object.__setattr__(self, "stiffness", validate.positive("wall.stiffness", self.stiffness, allow_zero=True))
        if self.axis not in (0, 1) or isinstance(self.axis, bool):
            raise InputError("wall.axis", f"must be 0 (x) or 1 (y), got {self.axis!r}")

    def parameters(self) -> np.ndarray:
        """[position, stiffness]."""
        return np.array([self.position, self.stiffness])

    def force(self, x, p=None):
        p = self.parameters() if p is None else p
        pen = ca.fmax(0.0, x[self.axis] - p[0])
        e = np.zeros(2)
        e[self.axis] = 1.0
        return -p[1] * pen * ca.DM(e)

    @classmethod
    def identify(cls, X, F, axis: int = 0, noise: float = 0.0) -> Wall | None:
        """The wall that explains forces F measured at positions X: F_axis = -k x_axis + k position
        on the contact samples (forces above 10 ``noise`` [N]), linear in (k, k position).  None with
        fewer than three contact samples or no spread of their penetration."""
        X, F = _contact(X, F, noise)
        if len(X) < 3 or np.ptp(X[:, axis]) <= 1e-9 * max(1.0, np.abs(X[:, axis]).max()):
            return None
        (slope, icpt), *_ = np.linalg.lstsq(np.column_stack([X[:, axis], np.ones(len(X))]), F[:, axis], rcond=None)
        if not slope < 0:
            return None
        return cls(icpt / -slope, -slope, axis)


def _contact(X, F, noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The finite samples in contact: a force above round-off (1e-9 of the largest) and above 10
    ``noise`` (the force sensor's noise, a standard deviation per component [N]): the magnitude of a
    noisy force errs upward by ~noise^2/|F|, which would bias the fit of |F| near the cut."""
    noise = validate.positive("noise", noise, allow_zero=True)
    X, F = np.asarray(X, float).reshape(-1, 2), np.asarray(F, float).reshape(-1, 2)
    ok = np.isfinite(X).all(axis=1) & np.isfinite(F).all(axis=1)
    X, F = X[ok], F[ok]
    mag = np.linalg.norm(F, axis=1)
    if not mag.size or mag.max() == 0:
        return X[:0], F[:0]
    keep = mag > max(1e-9 * mag.max(), 10.0 * noise)
    return X[keep], F[keep]
