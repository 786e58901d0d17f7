r"""Proxemics (4.2.1) and the social proxemics potential fields (4.14)-(4.15), symbolic.

g(xi) = (xi - xi_p)' Q (xi - xi_p) - R^2 measures the distance to a zone of radius R around the
human at xi_p (Q shapes it).  Keep-out field (4.14): U = alpha / g.  Enter-but-keep-out field
(4.15): U = alpha g_r + alpha (R_a^2 - R_r^2)^2 / g_r.  The interaction force is taken as
f_i = -grad U (repulsive); (4.16) as printed, f_i = +grad U, would pull the robot into the zone
(docs/deviations.md).  A human's centre xi_p(t) follows its motion law (:mod:`ricl.ocp.motion`; the thesis's
humans walk at constant velocity, xi_p(t) = center + velocity t).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError
from .motion import ConstantVelocity, Motion

#: the four zones of 4.2.1 as (inner, outer) radii [m] around the human
ZONES = {"intimate": (0.0, 0.45), "personal": (0.45, 1.2), "social": (1.2, 3.6), "public": (3.6, float("inf"))}


@dataclass(frozen=True)
class Human:
    """A human whose zone centre moves by ``motion``; ``radius`` is the zone kept out of (R_z^r); ``enter_radius``
    (R_z^a > radius) selects the field (4.15).

    Parameters
    ----------
    motion : ricl.ocp.motion.Motion
        The centre's motion law xi_p(t) [m] (:class:`ricl.ocp.motion.ConstantVelocity` for the thesis's humans).
    Q : (2, 2) array_like
        Shape of the zone (symmetric PD, dimensionless; I for a circle).
    radius : float
        Radius R_z^r of the zone kept out of [m], > 0.
    enter_radius : float, optional
        Radius R_z^a > ``radius`` at which the field (4.15) starts [m]; default: no enter radius.
    """

    motion: Motion
    Q: np.ndarray
    radius: float
    enter_radius: float | None = None

    @staticmethod
    def make(center=None, velocity=(0.0, 0.0), Q=1.0, radius=ZONES["personal"][1], enter_radius=None,
             field: str = "humans.0", motion: Motion | None = None) -> Human:
        """A checked human: at ``center`` [m] walking with ``velocity`` [m/s] (constant), or moving by ``motion``."""
        if motion is None:
            motion = ConstantVelocity.make(center, velocity, field)
        elif center is not None or np.any(np.asarray(velocity, float) != 0):
            raise InputError(f"{field}.motion", "give either center (and velocity) or a motion, not both")
        elif not isinstance(motion, Motion):
            raise InputError(f"{field}.motion", f"must be a ricl.ocp.motion.Motion; got {type(motion).__name__}")
        Qm = validate.positive_definite(f"{field}.Q", validate.square(f"{field}.Q", Q, 2))
        r = validate.positive(f"{field}.radius", radius)
        if enter_radius is not None and validate.positive(f"{field}.enter_radius", enter_radius) <= r:
            raise InputError(f"{field}.enter_radius", f"must exceed radius = {r} (the zone entered surrounds the one "
                             "kept out of)")
        return Human(motion, Qm, r, None if enter_radius is None else float(enter_radius))

    def position(self, t):
        """xi_p(t) [m] by the human's motion: a (2,) array for a number t ((N, 2) for N times), a CasADi vector for
        a symbol."""
        return self.motion.position(t)

    def _casadi_position(self, t):
        """xi_p(t) as a CasADi vector, so that the barriers are CasADi expressions whatever xi and t are."""
        p = self.motion.position(t)
        return ca.DM(p) if isinstance(p, np.ndarray) else p

    @property
    def center(self) -> np.ndarray:
        """The centre at t = 0 [m] of a human walking at constant velocity."""
        return self._constant().center

    @property
    def velocity(self) -> np.ndarray:
        """The walking velocity [m/s] of a human walking at constant velocity."""
        return self._constant().velocity

    def _constant(self) -> ConstantVelocity:
        if not isinstance(self.motion, ConstantVelocity):
            raise AttributeError(f"this human moves by {type(self.motion).__name__}, not at constant velocity: "
                                 "read its position(t) and motion.rate(t)")
        return self.motion

    def g(self, xi, t):
        """The barrier of (5.9), (xi - xi_p)' Q (xi - xi_p) - R^2: > 0 outside the zone kept out of."""
        d = xi - self._casadi_position(t)
        return ca.mtimes([d.T, ca.DM(self.Q), d]) - self.radius**2

    def margin(self, xi, t):
        """Distance to the zone boundary [m] (negative inside) for Q = I, else g."""
        if np.allclose(self.Q, np.eye(2)):
            return ca.norm_2(xi - self._casadi_position(t)) - self.radius
        return self.g(xi, t)

    def potential(self, xi, t, alpha):
        g = self.g(xi, t)
        if self.enter_radius is None:
            return alpha / g                                                     # (4.14)
        return alpha * g + alpha * (self.enter_radius**2 - self.radius**2) ** 2 / g  # (4.15)


def parametric(humans: list[Human]) -> tuple[list[Human], ca.SX, np.ndarray]:
    """The ``humans`` with their motions' parameters (:meth:`ricl.ocp.motion.Motion.parameters`) and radii read
    from one symbol (at least one entry): that symbol and its value.  A loop built from them compiles once for every
    zone of the same number, motion law and shape (Q, enter_radius stay numbers), as a sweep over the zones'
    positions needs.

    Parameters
    ----------
    humans : list of Human
        At least one human; their motions' parameters and radii [m] become symbols.
    """
    sizes = [h.motion.size + 1 for h in humans]
    par = ca.SX.sym("humans", max(sum(sizes), 1))
    offsets = np.cumsum([0, *sizes])
    sym = [Human(h.motion.symbolic(par[o:o + k - 1]), h.Q, par[o + k - 1], h.enter_radius)
           for h, o, k in zip(humans, offsets, sizes, strict=False)]
    value = np.concatenate([np.r_[h.motion.parameters(), h.radius] for h in humans]) if humans else np.zeros(1)
    return sym, par, value


def zone_function(humans: list[Human], kind: str = "g") -> ca.Function:
    """``(xi, t) -> [one value per human]``: each zone's barrier g of (5.9) (``kind="g"``) or its
    :meth:`Human.margin` (``kind="margin"``), from the zones' own expressions; ``.map(N)`` evaluates a
    whole trace at once.

    Parameters
    ----------
    humans : list of Human
        The zones.
    kind : {"g", "margin"}, optional
        The barrier g of (5.9) (dimensionless) or the distance to the zone's boundary [m].
    """
    xi, t = ca.SX.sym("xi", 2), ca.SX.sym("t")
    value = {"g": Human.g, "margin": Human.margin}[kind]
    out = ca.vertcat(*[value(h, xi, t) for h in humans]) if humans else ca.SX.zeros(0)
    return ca.Function(f"zone_{kind}", [xi, t], [out], ["xi", "t"], [kind])


def humans_list(humans, field: str = "humans") -> list[Human]:
    """``humans`` as a list, refused by ``field`` unless every entry is a :class:`Human`.

    Parameters
    ----------
    humans : Human or sequence of Human
        The humans.
    field : str, optional
        The field name quoted in an error.
    """
    if not isinstance(humans, list | tuple) or not all(isinstance(h, Human) for h in humans):
        raise InputError(field, f"must be a list of ricl.ocp.proxemics.Human (motion, Q, radius; see "
                         f"Human.make); got {humans!r}")
    return list(humans)


#: the most humans a configuration may list (cbf-crowd runs 1000)
MAX_HUMANS = 2000


def humans_from_tables(tables, field: str = "humans") -> list[Human]:
    """Humans from a list of tables {center, velocity, Q, radius, enter_radius} (a scenario's or a
    gain file's ``humans``), each refused by its path ``humans.i.key``.

    Parameters
    ----------
    tables : sequence of dict
        One table per human: ``center`` [m], ``velocity`` [m/s], ``Q``, ``radius`` [m] and optionally
        ``enter_radius`` [m].
    field : str, optional
        The field name that prefixes each error's path.
    """
    if not isinstance(tables, list):
        raise InputError(field, "must be a list of tables {center, velocity, Q, radius, enter_radius}")
    if len(tables) > MAX_HUMANS:
        raise InputError(field, f"at most {MAX_HUMANS} humans (a limit on the run's size: each is a zone of every "
                                f"filter step and a barrier of the laws); got {len(tables)}")
    out = []
    for i, h in enumerate(tables):
        if not isinstance(h, dict):
            raise InputError(f"{field}.{i}", "must be a table")
        unknown = set(h) - {"center", "velocity", "Q", "radius", "enter_radius"}
        if unknown:
            raise InputError(f"{field}.{i}.{sorted(unknown)[0]}", "unknown key; allowed: center, velocity, Q, radius, "
                             "enter_radius")
        if "center" not in h:
            raise InputError(f"{field}.{i}.center", "missing: each human needs a center [x, y] in m")
        out.append(Human.make(h["center"], h.get("velocity", (0.0, 0.0)), h.get("Q", 1.0), h.get("radius", 1.2),
                              h.get("enter_radius"), field=f"{field}.{i}"))
    return out


def interaction_force(humans: list[Human], xi, t, alpha):
    """f_i = -grad_xi sum_h U_h (the repulsive reading of (4.16)).

    Parameters
    ----------
    humans : list of Human
        The humans whose potentials (4.15) add up.
    xi : casadi.SX, shape (2,)
        Position of the robot [m].
    t : casadi.SX
        Time [s].
    alpha : casadi.SX or float
        Strength of the potential [N m], the alpha of (4.15).
    """
    if not humans:
        return ca.SX.zeros(2)
    U = sum(h.potential(xi, t, alpha) for h in humans)
    return -ca.gradient(U, xi)
