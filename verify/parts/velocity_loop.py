"""The loop of a velocity-commanded unicycle in a user's code (5.6: the Kobuki takes velocity commands): measure the
pose, ask a kinematic controller for z_c, hold it on the plant for one period.  ``mj-ch5-kobuki`` drives the
factory's controller through it on MuJoCo and on ricl's model; ``ch5-kobuki`` drives a user's controller through it
(``ricl verify ch5-kobuki --controller module:factory``).  The trace it gives is in ch5-kobuki's format, so that
the family's claims and figures read it unchanged."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ricl.ocp import mujoco_loop, mujoco_plants
from ricl.ocp.errors import InputError
from ricl.ocp.plant import refusal
from ricl.ocp.simulate import Trace
from ricl.verify.parts import mobile, plant_gap


def drive(plant, ctrl, reference: ca.Function, n: int, dt: float,
          source: str = "reference") -> tuple[Trace, dict, list]:
    """At each of ``n`` periods dt, measure the pose, ask ``ctrl.step(t, pose, p_r, z_r, dt)`` for z_c (p_r, z_r of
    ``reference(t)``), hold it on ``plant`` (:class:`ricl.ocp.plant.Plant`) for dt.  Returns the trace (state
    [pose, eta] at each sample, eta the controller's where it has one, u = z_c), the measurements per sample (the
    velocities z, and ``slip`` where the plant reports it), and the time [s] spent in [plant, controller].  A
    controller's refusal is :func:`ricl.ocp.plant.refusal`'s (``source``: the keys that set the reference).  On a
    MuJoCo base under a factory controller the periods run in C (:func:`ricl.ocp.mujoco_loop.base_velocity`, the same
    samples), their time counted as the plant's."""
    T = dt * np.arange(n + 1)
    X, U = np.empty((n + 1, 6)), np.empty((n, 2))
    measured: dict[str, list] = {}
    t_plant = t_ctrl = 0.0
    R = np.asarray(reference.map(n + 1)(T[None, :]), float).T                 # [p_r (3), z_r (2)] per sample
    t0 = time.perf_counter()
    start = _native(plant, ctrl, T, R, dt, X, U, measured)
    t_plant += time.perf_counter() - t0
    for k in range(start or 0, n + 1):
        t0 = time.perf_counter()
        if k == start:   # measured by the native loop, which left this period's step to this loop
            m = {"pose": X[k, :3].copy()}
        else:
            m = plant.measure()
            for key, v in m.items():
                measured.setdefault(key, []).append(v)
            X[k, :3] = m["pose"]
            X[k, 3:] = ctrl.eta if getattr(ctrl, "n_eta", 0) else 0.0
        t1 = time.perf_counter()
        if k == n:
            t_plant += t1 - t0
            break
        try:
            U[k] = ctrl.step(T[k], m["pose"], R[k, :3], R[k, 3:], dt)
        except InputError as exc:
            raise refusal(exc, T[k], k, m, source) from None
        t2 = time.perf_counter()
        plant.apply(U[k], dt)
        t_plant += time.perf_counter() - t2 + t1 - t0
        t_ctrl += t2 - t1
    tr = Trace(T, X, U, ["x", "y", "theta", *mobile.ETA_STATES])
    return tr, {k: np.array(v) for k, v in measured.items()}, [t_plant, t_ctrl]


def _native(plant, ctrl, T, R, dt, X, U, measured: dict) -> int | None:
    """The periods :func:`ricl.ocp.mujoco_loop.base_velocity` runs in C for a MuJoCo base and a factory controller
    (their rows into X, U and ``measured``): the first period it left to the Python loop, or None (none run)."""
    if not isinstance(plant, mujoco_plants.DifferentialDrive):
        return None
    rows = mujoco_loop.base_rows(T.size - 1, X=X, U=U)
    start = mujoco_loop.base_velocity(plant, ctrl, T, R, dt, rows)
    if start is not None:
        mujoco_loop.measured_until(rows, start, measured)
    return start


def signals_on(tr: Trace, sig: ca.Function, measured: dict) -> Trace:
    """``tr`` with the family's signals ``sig`` evaluated on its recorded states (the zones' barriers and margins as
    (samples, humans) arrays) and z the measured velocities."""
    tr = plant_gap.with_signals(tr, sig, measured, ("g", "g_reference", "margin_robot", "margin_reference"))
    tr.signals["z"] = measured["z"]                                            # the actual velocities
    return tr
