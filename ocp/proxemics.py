r"""Proxemics (4.2.1) and the social proxemics potential fields (4.14)-(4.15), symbolic.

g(xi) = (xi - xi_p)' Q (xi - xi_p) - R^2 measures the distance to a zone of radius R around the
human at xi_p (Q shapes it).  Keep-out field (4.14): U = alpha / g.  Enter-but-keep-out field
(4.15): U = alpha g_r + alpha (R_a^2 - R_r^2)^2 / g_r.  The interaction force is taken as
f_i = -grad U (repulsive); (4.16) as printed, f_i = +grad U, would pull the robot into the zone
(docs/deviations.md).  Humans move with constant velocity, xi_p(t) = center + velocity t.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError

#: the four zones of 4.2.1 as (inner, outer) radii [m] around the human
ZONES = {"intimate": (0.0, 0.45), "personal": (0.45, 1.2), "social": (1.2, 3.6), "public": (3.6, float("inf"))}


@dataclass(frozen=True)
class Human:
    """A human at ``center`` [m] moving with ``velocity`` [m/s]; ``radius`` is the zone kept
    out of (R_z^r); ``enter_radius`` (R_z^a > radius) selects the field (4.15).

    Parameters
    ----------
    center : array_like, shape (2,)
        Position of the human at t = 0 [m].
    velocity : array_like, shape (2,)
        Constant walking velocity [m/s].
    Q : (2, 2) array_like
        Shape of the zone (symmetric PD, dimensionless; I for a circle).
    radius : float
        Radius R_z^r of the zone kept out of [m], > 0.
    enter_radius : float, optional
        Radius R_z^a > ``radius`` at which the field (4.15) starts [m]; default: no enter radius.
    """

    center: np.ndarray
    velocity: np.ndarray
    Q: np.ndarray
    radius: float
    enter_radius: float | None = None

    @staticmethod
    def make(center, velocity=(0.0, 0.0), Q=1.0, radius=ZONES["personal"][1], enter_radius=None,
             field: str = "humans.0") -> Human:
        Qm = validate.positive_definite(f"{field}.Q", validate.square(f"{field}.Q", Q, 2))
        r = validate.positive(f"{field}.radius", radius)
        if enter_radius is not None and validate.positive(f"{field}.enter_radius", enter_radius) <= r:
            raise InputError(f"{field}.enter_radius", f"must exceed radius = {r} (the zone entered surrounds the one "
                             "kept out of)")
        return Human(validate.vector(f"{field}.center", center, 2), validate.vector(f"{field}.velocity", velocity, 2),
                     Qm, r, None if enter_radius is None else float(enter_radius))

    def position(self, t):
        if isinstance(self.center, np.ndarray):
            return ca.DM(self.center) + ca.DM(self.velocity) * t
        return self.center + self.velocity * t    # symbolic (see :func:`parametric`)

    def g(self, xi, t):
        """The barrier of (5.9), (xi - xi_p)' Q (xi - xi_p) - R^2: > 0 outside the zone kept out of."""
        d = xi - self.position(t)
        return ca.mtimes([d.T, ca.DM(self.Q), d]) - self.radius**2

    def margin(self, xi, t):
        """Distance to the zone boundary [m] (negative inside) for Q = I, else g."""
        if np.allclose(self.Q, np.eye(2)):
            return ca.norm_2(xi - self.position(t)) - self.radius
        return self.g(xi, t)

    def potential(self, xi, t, alpha):
        g = self.g(xi, t)
        if self.enter_radius is None:
            return alpha / g                                                     # (4.14)
        return alpha * g + alpha * (self.enter_radius**2 - self.radius**2) ** 2 / g  # (4.15)


def parametric(humans: list[Human]) -> tuple[list[Human], ca.SX, np.ndarray]:
    """The ``humans`` with centre, velocity and radius read from one symbol (5 entries per human, at least
    one): that symbol and its value.  A loop built from them compiles once for every zone of the same
    number and shape (Q, enter_radius stay numbers), as a sweep over the zones' positions needs.

    Parameters
    ----------
    humans : list of Human
        At least one human; their centres [m], velocities [m/s] and radii [m] become symbols.
    """
    par = ca.SX.sym("humans", max(5 * len(humans), 1))
    sym = [Human(par[5 * i:5 * i + 2], par[5 * i + 2:5 * i + 4], h.Q, par[5 * i + 4], h.enter_radius)
           for i, h in enumerate(humans)]
    value = np.concatenate([np.r_[h.center, h.velocity, h.radius] for h in humans]) if humans else np.zeros(1)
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
        raise InputError(field, f"must be a list of ricl.ocp.proxemics.Human (centre, velocity, Q, radius; see "
                         f"Human.make); got {humans!r}")
    return list(humans)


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
