"""The loop of a torque-driven unicycle in a user's code (4.9): measure the pose and velocities, a kinematic law
gives z_c, the dynamic law gives the generalised force tau from z_c and its backward difference, held on the plant
for one period.  ``mj-ch4-lumibot`` drives the factory's ``saturated-kinematic`` and ``robust-dynamic`` through it
on MuJoCo and on ricl's reduced model; the trace it gives is in the social scenarios' state layout, so that their
claims and figures read it unchanged."""

from __future__ import annotations

import time

import numpy as np

from ricl.ocp import mujoco_loop, mujoco_plants
from ricl.ocp.errors import InputError
from ricl.ocp.plant import refusal
from ricl.ocp.simulate import Trace
from ricl.verify.parts import mobile


def drive(plant, kin, dyn, reference: np.ndarray, targets: np.ndarray, humans, dt: float, source: str = "reference"):
    """The loop of a torque-driven base: at each period, the humans' bodies moved, the pose and velocities
    measured, z_c from the kinematic law, tau from the dynamic law (z_c' by backward difference), held on the
    plant for dt (the trace's psi the dynamic law's estimate where it has robust-dynamic's, zeros otherwise); with
    ``dyn`` None the plant takes z_c itself (the perfect inner loop of
    :func:`ricl.ocp.plant.unicycle_kinematics`).  ``reference``: the social reference state per sample (n+1, 5), or
    None (a reference without state: ch4-tracking's); ``targets``: [p_r, z_r] per sample (n+1, 5).  Returns the
    trace in ch4-keepout's state layout (ch4-tracking's without ``reference``), u = the command
    applied (tau, or z_c), its signal ``z_c`` the kinematic law's commands (the last held), the measurements, and
    the time [s] in [plant, controllers].  A controller's refusal is :func:`ricl.ocp.plant.refusal`'s: of the
    reference, named by ``source`` (the keys that set it); of a measurement after the first period, a diverged run.
    On a MuJoCo base under the factory's controllers the periods run in C (:func:`ricl.ocp.mujoco_loop.base_torque`,
    the same samples), their time counted as the plant's."""
    n = targets.shape[0] - 1
    T = dt * np.arange(n + 1)
    ref = np.zeros((n + 1, 0)) if reference is None else reference
    X, U, Zc = np.empty((n + 1, ref.shape[1] + 12)), np.empty((n, 2)), np.empty((n, 2))
    measured: dict[str, list] = {}
    t_plant = t_ctrl = 0.0
    t0 = time.perf_counter()
    start = _native(plant, kin, dyn, T, ref, targets, humans, dt, X, U, Zc, measured)
    t_plant += time.perf_counter() - t0
    zc_prev = Zc[start - 1].copy() if start and start <= n else None
    for k in range(start or 0, n + 1):
        t0 = time.perf_counter()
        if k == start:   # moved and measured by the native loop, which left this period's steps to this loop
            at = ref.shape[1]
            m = {"pose": X[k, at:at + 3].copy(), "z": X[k, at + 3:at + 5].copy()}
        else:
            if humans and hasattr(plant, "move_humans"):
                plant.move_humans([h.motion.position(T[k]) for h in humans])
            m = plant.measure()
            for key, v in m.items():
                measured.setdefault(key, []).append(v)
            X[k] = np.concatenate([ref[k], m["pose"], m["z"], getattr(kin, "eta", np.zeros(3)) if
                                   getattr(kin, "n_eta", 0) else np.zeros(3), getattr(dyn, "psi_hat", np.zeros(4))])
        t1 = time.perf_counter()
        t_plant += t1 - t0
        if k == n:
            break
        try:
            z_c = Zc[k] = kin.step(T[k], m["pose"], targets[k, :3], targets[k, 3:], dt)
            if dyn is None:
                U[k] = z_c
            else:
                zc_dot = np.zeros(2) if zc_prev is None else (z_c - zc_prev) / dt
                zc_prev = z_c
                U[k] = dyn.step(T[k], m["pose"], m["z"], z_c, zc_dot, dt)
        except InputError as exc:
            raise refusal(exc, T[k], k, m, source) from None
        t2 = time.perf_counter()
        t_ctrl += t2 - t1
        plant.apply(U[k], dt)
        t_plant += time.perf_counter() - t2
    names = [*(["x_r", "y_r", "xd_r", "yd_r", "theta_r"] if reference is not None else []), "x", "y", "theta", "v",
             "omega", *mobile.ETA_STATES, "psi1", "psi2", "psi3", "psi4"]
    tr = Trace(T, X, U, names)
    tr.signals["z_c"] = np.vstack([Zc, Zc[-1:]])
    return tr, {k: np.array(v) for k, v in measured.items()}, [t_plant, t_ctrl]


def _native(plant, kin, dyn, T, ref, targets, humans, dt, X, U, Zc, measured: dict) -> int | None:
    """The periods :func:`ricl.ocp.mujoco_loop.base_torque` runs in C for a MuJoCo base under the factory's
    controllers (their rows into X, U, Zc and ``measured``): the first period it left to the Python loop, or None."""
    if not isinstance(plant, mujoco_plants.DifferentialDrive) or dyn is None:
        return None
    n = T.size - 1
    H = np.array([[h.motion.position(T[k]) for h in humans] for k in range(n + 1)], float) if humans else None
    rows = mujoco_loop.base_rows(n, X=X, U=U, Zc=Zc)
    start = mujoco_loop.base_torque(plant, kin, dyn, T, ref, targets, H, dt, rows)
    if start is not None:
        mujoco_loop.measured_until(rows, start, measured)
    return start
