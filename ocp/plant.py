r"""The plant a controller's loop talks to (docs/design.md, "Plants"): measurements in, commands out, at the
controller's rate, the plant integrating at its own.

A :class:`Plant` has a clock ``time`` [s], ``measure() -> {name: array}`` and ``apply(command, duration)``,
which holds ``command`` for ``duration`` seconds and advances the plant.  Two kinds implement it: ricl's own
models, compiled (:class:`CompiledPlant`: fixed-step RK4 of a CasADi ODE with the command held), and
MuJoCo models (:mod:`ricl.ocp.mujoco_plants`), which ricl did not derive.  :func:`linear` is x' = A x + B u
(chapter 2's interaction system (2.5)); :func:`unicycle_kinematics` is the unicycle of chapters 4-5 with the
perfect inner loop the thesis assumes for the Kobuki (5.6): z = z_c; :func:`unicycle_dynamics` the reduced model
(4.9) driven by the generalised force tau; :func:`serial_arm` the 2-link arm (3.1) or a URDF arm in contact with
a chapter-3 environment, driven by joint torques.
"""

from __future__ import annotations

from typing import Protocol

import casadi as ca
import numpy as np

from . import validate
from .errors import InputError, NumericalError
from .simulate import BufferedCall, densified, rk4_step
from .unicycle import H_matrix, RobotParameters, Unicycle


class Plant(Protocol):
    time: float

    def measure(self) -> dict[str, np.ndarray]:
        """What the robot's sensors report now, by name."""

    def apply(self, command: np.ndarray, duration: float) -> None:
        """Hold ``command`` for ``duration`` seconds (the controller's period) and advance the plant."""


def refusal(exc: InputError, t: float, k: int, measured, reference: str) -> InputError | NumericalError:
    """What a controller's refusal at period ``k`` (time ``t`` [s]) of a plant's loop means.  A refusal of the
    reference (an input not in ``measured``) is the reference's: an :class:`InputError` naming ``reference``, the
    configuration keys that set it.  A refusal of a measurement at k = 0 is the initial state's (``exc``); later,
    the plant's run left the controller's physical range (``controller.input_limits``: a plant step, gains or a
    plant too stiff for each other), a :class:`NumericalError` saying when, as a run of ricl's model whose state
    turns non-finite (:meth:`ricl.ocp.simulate.Trace.require_finite`).

    Parameters
    ----------
    exc : InputError
        The controller's refusal.
    t : float
        The period's time [s].
    k : int
        The period's index.
    measured : collection of str
        The names of the plant's measurements.
    reference : str
        The keys that set the reference, for the message (e.g. ``"desired, social, humans"``).
    """
    if exc.field not in measured:
        return InputError(reference, f"the reference they set is refused by the controller at t = {t:.4g} s: {exc}")
    if k == 0:
        return exc
    return NumericalError(f"the closed loop diverged: at t = {t:.4g} s (period {k}) the controller refused the "
                          f"plant's measurement ({exc}); the plant's step is too large for gains or a plant this "
                          "stiff (set it smaller, or milder gains)")


def ends_trial(exc: InputError | NumericalError, k: int, measured) -> bool:
    """Whether a controller's refusal at period ``k`` of a trial ends that trial as diverged (its cost NaN, as a run of
    ricl's model that goes non-finite) rather than being the configuration's error: a refusal of an input not in
    ``measured`` (the trial's reference, set by the parameter tried) at any period, of anything after the first.

    Parameters
    ----------
    exc : InputError or NumericalError
        The controller's refusal.
    k : int
        The period's index.
    measured : collection of str
        The names of the plant's measurements the controller takes.
    """
    field = getattr(exc, "field", None)
    return k > 0 or (field is not None and field not in measured)


def start_refused(exc: InputError | NumericalError, keys: dict) -> InputError | NumericalError:
    """A controller's refusal of a trial's first measurement (:func:`ends_trial` False), named by the configuration
    keys that set the trial's start: ``keys`` maps a measurement to them (e.g. the force to the environment's).

    Parameters
    ----------
    exc : InputError or NumericalError
        The controller's refusal.
    keys : dict
        Measurement name -> the keys that set it at the start.
    """
    field = getattr(exc, "field", None)
    if field not in keys:
        return exc
    return InputError(keys[field], "the trial's start they set gives a first measurement the controller refuses: "
                                   f"{exc}")


class CompiledPlant:
    """x' = ode(t, x, u, p) integrated by RK4 steps of ``dt`` with u held; ``outputs(x, u)`` (a CasADi
    Function with named outputs) gives the measurements.

    Parameters
    ----------
    ode : CasADi Function (t [s], x, u, p) -> x' (the state's units per s).
    x0 : initial state (nx,).
    outputs : CasADi Function (x, u) -> named measurements (their names are :meth:`measure`'s keys).
    dt : RK4 step [s]; :meth:`apply` durations must be multiples of it.
    p : constant parameters (np,) of ``ode``; default zeros.
    """

    def __init__(self, ode: ca.Function, x0, outputs: ca.Function, dt: float = 1e-3, p=None):
        self.x = validate.vector("x0", x0, ode.size1_in(1)).copy()
        self._x0 = self.x.copy()
        self.dt = validate.positive("dt", dt)
        self._p = np.zeros(ode.size1_in(3)) if p is None else np.ascontiguousarray(p, float).ravel()
        self._u, self._t, self._x_next = np.zeros(ode.size1_in(2)), np.zeros(1), np.empty_like(self.x)
        self.time = 0.0
        # the step and the outputs evaluated in place on these arrays (no CasADi conversion per step)
        step, read = BufferedCall(rk4_step(ode, self.dt, jit=True)), BufferedCall(densified(outputs))
        self._calls = (step, read)   # kept: their buffers hold the arrays
        self._names = list(outputs.name_out())
        self._values = [np.empty(read.f.numel_out(i)) for i in range(read.f.n_out())]
        self._advance = step.bind([self.x, self._t, self._u, self._p], [self._x_next])
        self._read = read.bind([self.x, self._u], self._values)
        self._steps_of: dict[float, int] = {}

    def reset(self) -> None:
        """Back to x0 at time 0 (a new trial)."""
        self.x[:] = self._x0
        self.time = 0.0

    def measure(self) -> dict[str, np.ndarray]:
        self._read()
        return {n: v.copy() for n, v in zip(self._names, self._values, strict=True)}

    def apply(self, command, duration: float) -> None:
        self._u[:] = validate.vector("command", command, self._u.size)
        if duration not in self._steps_of:
            self._steps_of[duration] = validate.steps("duration", duration, self.dt)
        for _ in range(self._steps_of[duration]):
            self._t[0] = self.time
            self._advance()
            self.x[:] = self._x_next
            self.time += self.dt


def linear(A, B, x0, dt: float = 1e-3) -> CompiledPlant:
    """x' = A x + B u with u held; measures ``x`` (the whole state: chapter 2's interaction system (2.5), whose
    state xi = [x'; x; z] a robot measures).

    Parameters
    ----------
    A : (n, n) array_like, in 1/s.
    B : (n, m) array_like, the state's units per s per unit of u.
    x0 : initial state (n,).
    dt : RK4 step [s].
    """
    A = validate.square("A", A)
    B = validate.matrix("B", B, (A.shape[0], None))
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x", A.shape[0]), ca.SX.sym("u", B.shape[1])
    ode = ca.Function("linear", [t, x, u, ca.SX.sym("par", 1)], [ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(B), u)])
    return CompiledPlant(ode, x0, ca.Function("linear_outputs", [x, u], [x], ["s", "u"], ["x"]), dt)


def unicycle_kinematics(pose0, dt: float = 1e-3) -> CompiledPlant:
    """p' = H(theta) z with the actual velocities z = z_c, the command (the thesis's perfect inner loop of
    5.6); measures ``pose`` [x, y, theta] and ``z`` [v, omega].

    Parameters
    ----------
    pose0 : initial pose [x, y, theta] in [m, m, rad].
    dt : RK4 step [s].
    """
    t, p, u = ca.SX.sym("t"), ca.SX.sym("p", 3), ca.SX.sym("z", 2)
    ode = ca.Function("unicycle_kinematics", [t, p, u, ca.SX.sym("par", 1)], [ca.mtimes(H_matrix(p[2]), u)])
    outputs = ca.Function("unicycle_outputs", [p, u], [p, u], ["p", "u"], ["pose", "z"])
    return CompiledPlant(ode, validate.vector("initial_pose", pose0, 3), outputs, dt)


def unicycle_dynamics(params: RobotParameters, pose0, dt: float = 1e-3) -> CompiledPlant:
    """p' = H z, M_1 z' + C_1 z + G_1 + F_1 = tau (4.9) from rest at ``pose0``, tau = [force, moment] held;
    measures ``pose`` and ``z``.

    Parameters
    ----------
    params : :class:`ricl.ocp.unicycle.RobotParameters` (masses in kg, lengths in m, frictions).
    pose0 : initial pose [x, y, theta] in [m, m, rad].
    dt : RK4 step [s].
    """
    robot = Unicycle(params)
    t, s, tau = ca.SX.sym("t"), ca.SX.sym("s", 5), ca.SX.sym("tau", 2)
    p, z = s[0:3], s[3:5]
    rhs = ca.vertcat(ca.mtimes(H_matrix(p[2]), z), robot.acceleration(p, z, tau))
    ode = ca.Function("unicycle_dynamics", [t, s, tau, ca.SX.sym("par", 1)], [rhs])
    outputs = ca.Function("unicycle_dynamic_outputs", [s, tau], [p, z], ["s", "tau"], ["pose", "z"])
    return CompiledPlant(ode, np.concatenate([validate.vector("initial_pose", pose0, 3), np.zeros(2)]), outputs, dt)


def serial_arm(arm, q0, environment, x_home, dt: float = 1e-3) -> CompiledPlant:
    """An arm from rest at ``q0`` in contact with ``environment`` (a force field of :mod:`ricl.ocp.force_field`,
    positions relative to ``x_home``), the joint torques held: the 2-link arm (3.1) (:class:`ricl.ocp.arm.TwoLinkArm`)
    or a URDF chain (:class:`ricl.ocp.urdf.SerialArm`), its true Psi simulated; measures ``q``, ``qd``, ``f``
    (exact: ``f_true`` too) and the tip's ``x`` (base frame).

    Parameters
    ----------
    arm : :class:`ricl.ocp.arm.TwoLinkArm` or :class:`ricl.ocp.urdf.SerialArm` (its true parameters Psi are
        simulated).
    q0 : initial joint angles [rad], one per joint.
    environment : a force field of :mod:`ricl.ocp.force_field` (``RadialField``, ``Wall``), in N on the tip; ``None``
        for free space.
    x_home : origin of the environment's positions [m], base frame (the tip's dimension).
    dt : RK4 step [s].
    """
    n = int(getattr(arm, "n", 2))
    q0 = validate.vector("q0", q0, n)
    home = ca.DM(validate.vector("x_home", x_home, np.asarray(arm.fk(q0), float).size))
    t, s, tau = ca.SX.sym("t"), ca.SX.sym("s", 2 * n), ca.SX.sym("tau", n)
    q, qd = s[:n], s[n:]
    x = arm.fk(q)
    f = ca.SX.zeros(home.numel()) if environment is None else environment.force(x - home)
    ode = ca.Function("serial_arm", [t, s, tau, ca.SX.sym("par", 1)],
                      [ca.vertcat(qd, arm.forward_dynamics(q, qd, tau, f, ca.DM(arm.psi)))])
    outputs = ca.Function("serial_arm_outputs", [s, tau], [q, qd, f, f, x], ["s", "tau"],
                          ["q", "qd", "f", "f_true", "x"])
    return CompiledPlant(ode, np.concatenate([q0, np.zeros(n)]), outputs, dt)
