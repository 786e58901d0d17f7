"""Environments of chapter 3 as CasADi expressions: the radial force field (3.49) and a
stiff 1-D wall (the deformable surface of the experiment in 3.5)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError


@dataclass(frozen=True)
class RadialField:
    """(3.49): f = K_E (r0 - r) n inside the disc r <= r0, 0 outside; n points from the centre
    ``center`` [m] to the interaction point, ``stiffness`` K_E [N/m], ``radius`` r0 [m]."""

    center: np.ndarray
    radius: float
    stiffness: float

    def __post_init__(self):
        object.__setattr__(self, "center", validate.vector("field.center", self.center, 2))
        object.__setattr__(self, "radius", validate.positive("field.radius", self.radius))
        object.__setattr__(self, "stiffness", validate.positive("field.stiffness", self.stiffness, allow_zero=True))

    def parameters(self) -> np.ndarray:
        """[center (2), radius, stiffness]: the numbers :meth:`force` may take symbolically."""
        return np.array([*self.center, self.radius, self.stiffness])

    def force(self, x, p=None):
        """Interaction force on the robot at position x; ``p`` overrides :meth:`parameters`
        (e.g. with CasADi symbols, so that one compiled loop serves many fields)."""
        p = self.parameters() if p is None else p
        d = x - ca.vertcat(p[0], p[1])
        r = ca.sqrt(ca.dot(d, d) + 1e-12)  # n is undefined at the centre itself
        return p[3] * ca.fmax(0.0, p[2] - r) * d / r

    def function(self) -> ca.Function:
        x = ca.SX.sym("x", 2)
        return ca.Function("field", [x], [self.force(x)], ["x"], ["f"])


@dataclass(frozen=True)
class Wall:
    """A deformable surface along x (3.5 analogue): f = -stiffness (x - position) for x > position
    (pushes back toward smaller x), 0 before contact; acts on coordinate ``axis``."""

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
