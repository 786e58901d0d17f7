"""A human's motion law is one class (ricl.ocp.motion): the barriers, the compile-once loops, the safety filter,
the figures and the MuJoCo loop all read a human's centre through it.  A motion law written here, in the test, runs
through each of them; and the thesis's constant velocity agrees with itself numerically, over arrays and
symbolically."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pytest

from ricl.controllers.unicycle_cbf import UnicycleSafetyFilter
from ricl.ocp.errors import InputError
from ricl.ocp.motion import ConstantVelocity, Motion
from ricl.ocp.proxemics import Human, parametric, zone_function


@dataclass(frozen=True)
class Circling(Motion):
    """A human walking a circle of ``radius`` around ``hub`` at angular rate ``omega`` (a user's law)."""

    hub: object
    radius: object
    omega: object
    size = 4

    def _angle(self, t):
        return self.omega * t

    def position(self, t):
        if isinstance(t, ca.SX | ca.MX) or not isinstance(self.omega, float):
            a = self._angle(t)
            return ca.vertcat(self.hub[0] + self.radius * ca.cos(a), self.hub[1] + self.radius * ca.sin(a))
        a = np.asarray(self._angle(np.asarray(t, float)))
        return np.stack([self.hub[0] + self.radius * np.cos(a), self.hub[1] + self.radius * np.sin(a)], axis=-1)

    def rate(self, t):
        if isinstance(t, ca.SX | ca.MX) or not isinstance(self.omega, float):
            a = self._angle(t)
            return ca.vertcat(-self.radius * self.omega * ca.sin(a), self.radius * self.omega * ca.cos(a))
        a = np.asarray(self._angle(np.asarray(t, float)))
        return np.stack([-self.radius * self.omega * np.sin(a), self.radius * self.omega * np.cos(a)], axis=-1)

    def parameters(self):
        return np.r_[self.hub, self.radius, self.omega]

    def symbolic(self, p):
        return Circling(p[0:2], p[2], p[3])


CIRCLE = Circling(np.array([2.0, 0.5]), 0.8, 0.3)


def test_constant_velocity_is_one_law_numerically_over_arrays_and_symbolically():
    m = ConstantVelocity.make([1.0, -0.5], [0.2, 0.1])
    t = ca.SX.sym("t")
    f = ca.Function("p", [t], [m.position(t), m.rate(t)])
    times = np.array([0.0, 0.7, 3.0])
    P, V = m.position(times), m.rate(times)
    for k, tk in enumerate(times):
        np.testing.assert_allclose(m.position(tk), [1.0 + 0.2 * tk, -0.5 + 0.1 * tk], rtol=0, atol=1e-15)
        np.testing.assert_allclose(P[k], m.position(tk), rtol=0, atol=0)
        np.testing.assert_allclose(np.asarray(f(tk)[0]).ravel(), P[k], rtol=0, atol=1e-15)
        np.testing.assert_allclose(np.asarray(f(tk)[1]).ravel(), V[k], rtol=0, atol=0)
    # the group evaluation (what the filter uses) is the same law as each motion's own
    Pg, Vg = ConstantVelocity.states([m, ConstantVelocity.make([0.0, 0.0])])(times)
    np.testing.assert_array_equal(Pg[:, 0], P)
    np.testing.assert_array_equal(Vg[:, 0], V)
    assert ConstantVelocity.make([0, 0]).at_rest() and not m.at_rest()


def test_a_users_motion_law_drives_the_barrier_and_the_compile_once_loop():
    h = Human.make(motion=CIRCLE, radius=0.4)
    for t in (0.0, 1.3, 5.0):
        c = CIRCLE.position(t)
        xi = np.array([0.3, -0.2])
        assert float(h.g(ca.DM(xi), t)) == pytest.approx(float(np.sum((xi - c) ** 2) - 0.16), abs=1e-12)
    # the parametric humans (one compiled loop for every placement) read the same law from the parameter vector
    sym, par, value = parametric([h, Human.make([1.0, 1.0], [0.1, 0.0])])
    xi, t = ca.SX.sym("xi", 2), ca.SX.sym("t")
    g = ca.Function("g", [xi, t, par], [ca.vertcat(*[s.g(xi, t) for s in sym])])
    direct = zone_function([h, Human.make([1.0, 1.0], [0.1, 0.0])])
    for tk in (0.0, 2.0, 7.5):
        np.testing.assert_allclose(np.asarray(g([0.5, 0.1], tk, value)).ravel(),
                                   np.asarray(direct([0.5, 0.1], tk)).ravel(), rtol=0, atol=1e-12)


def test_the_safety_filter_reads_a_users_motion_law():
    """At every time the filter's zone row is the motion's position and velocity; a constant-velocity human placed
    where the circling one is, moving as it moves at that instant, gives the filter the same row and command."""
    circling = UnicycleSafetyFilter([Human.make(motion=CIRCLE, radius=0.4)], lookahead=0.1)
    pose, z_nom = np.array([1.0, 0.0, 0.3]), np.array([0.3, 0.2])
    times = np.array([0.0, 2.0, 4.0])
    rows = circling.parameters(times)
    for k, t in enumerate(times):
        p, v = CIRCLE.position(t), CIRCLE.rate(t)
        np.testing.assert_allclose(rows[k, :4], np.r_[p, v], rtol=0, atol=0)
        # the constant-velocity human that is there now, moving so, seen at the same t
        twin = UnicycleSafetyFilter([Human.make(p - v * t, v, radius=0.4)], lookahead=0.1)
        np.testing.assert_allclose(twin.parameters(t), circling.parameters(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(twin.filter(pose, z_nom, t).u, circling.filter(pose, z_nom, t).u, rtol=0,
                                   atol=1e-9)


def test_the_default_group_evaluation_is_each_motions_own():
    """A motion law that does not batch its group (Motion.states' default) gives what its own methods give."""
    group = [CIRCLE, Circling(np.array([0.0, 0.0]), 1.0, -0.1)]
    P, V = Circling.states(group)(np.array([0.5, 1.5]))
    for i, m in enumerate(group):
        np.testing.assert_array_equal(P[:, i], m.position(np.array([0.5, 1.5])))
        np.testing.assert_array_equal(V[:, i], m.rate(np.array([0.5, 1.5])))


def test_the_figures_and_the_mujoco_loop_place_a_human_by_its_motion(monkeypatch):
    """The zones figure draws each snapshot where the motion puts the centre; the torque loop moves MuJoCo's human
    bodies to the motion's positions."""
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ricl.verify.figures import ch5

    seen = []
    monkeypatch.setattr(ch5, "zone_snapshots", lambda ax, t, centers, *a, **k: seen.append(centers))
    times = np.array([0.0, 3.0, 6.0])
    fig, ax = plt.subplots()
    ch5.zones(ax, [Human.make(motion=CIRCLE, radius=0.4)], times)
    plt.close(fig)
    np.testing.assert_allclose(seen[0][:, 0, :], CIRCLE.position(times), rtol=0, atol=0)

    from ricl.verify.parts import torque_loop

    class Measured(Exception):
        pass

    class Plant:   # records where the loop puts the humans, then stops the loop at the first measurement
        def __init__(self):
            self.placed = []

        def move_humans(self, xy):
            self.placed.append(np.array(xy))

        def measure(self):
            raise Measured

    plant = Plant()
    with pytest.raises(Measured):
        torque_loop.drive(plant, None, None, np.zeros((3, 5)), np.zeros((3, 5)), [Human.make(motion=CIRCLE)], 2.0)
    np.testing.assert_allclose(plant.placed[0][0], CIRCLE.position(0.0), rtol=0, atol=0)


def test_a_human_takes_a_position_or_a_motion_not_both():
    with pytest.raises(InputError, match="humans.0.motion"):
        Human.make([0.0, 0.0], motion=CIRCLE)
    with pytest.raises(InputError, match="must be a ricl.ocp.motion.Motion"):
        Human.make(motion="walking")
