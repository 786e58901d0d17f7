"""A MuJoCo plant's control periods in one native call: measure, the controller's compiled step, apply.

Through the :class:`ricl.ocp.plant.Plant` interface a period of the arm bench costs MuJoCo's own steps (~6 us)
plus ~20 us of Python around them: the sensor dictionary, the controller's argument checks and its ctypes call,
the command written back.  :func:`arm_trial` runs a whole trial's periods in C instead, with the same operations in
the same order: the sensors read as :meth:`ricl.ocp.mujoco_plants.PlanarArm.measure` reads them (the same noise
sequence), the factory controller's compiled step called on the same argument vector after the same range checks
(:func:`ricl.ocp.validate.step_arguments`), its finiteness check, ``mj_step`` the same number of times.  So the
samples are bit for bit those of the Python loop (a test compares them).  At the first period whose check fails it
stops before the step and returns that period, so that the caller's Python loop takes it over and refuses or
handles it as it always does; the controller's state is then the one before that step.

It needs a C compiler (:mod:`ricl.ocp.native`), the MuJoCo library the ``mujoco`` package loaded, and a controller
whose step is compiled; otherwise :func:`arm_trial` returns None and the caller's loop runs.
"""

from __future__ import annotations

import ctypes
import functools
import math
import subprocess
from pathlib import Path

import numpy as np

_SOURCE = r"""
#include <math.h>
typedef int (*law_t)(const double**, double**, void*, double*, int);
typedef void (*mj_step_t)(const void*, void*);

/* The arm bench's periods k = 0..n: row k measured (q, qd, f with the sensor's noise, f_true, x - x_home, the
   controller's state), then, for k < n, the controller's step on [t, dt, q, qd, f, x_r, state] and the torques held
   for `substeps` MuJoCo steps.  Returns n + 1 when every period ran, else the period whose check failed (its row
   measured, its step not taken). */
int ricl_arm_trial(int n, int substeps, double timestep, double dt, mj_step_t mj_step, const void* model,
                   void* data, const double* s, double* ctrl, const int* at, const double* noise, const double* T,
                   const double* X_r, const double* x_home, law_t law, const double** arg, double** res, void* iw,
                   double* work, double* in, const double* out, int n_state, const double* bound, double* X,
                   double* F, double* FT, double* Q, double* QD, double* W, double* TAU, double* time) {
  int k, i, j;
  for (k = 0; k <= n; ++k) {
    const double qw = s[at[6]], qx = s[at[6] + 1], qy = s[at[6] + 2], qz = s[at[6] + 3];
    const double fx = s[at[4]], fy = s[at[4] + 1];
    const double f0 = -((1 - 2 * (qy * qy + qz * qz)) * fx + 2 * (qx * qy - qw * qz) * fy);
    const double f1 = -(2 * (qx * qy + qw * qz) * fx + (1 - 2 * (qx * qx + qz * qz)) * fy);
    FT[2 * k] = f0;
    FT[2 * k + 1] = f1;
    F[2 * k] = noise ? f0 + noise[2 * k] : f0;
    F[2 * k + 1] = noise ? f1 + noise[2 * k + 1] : f1;
    Q[2 * k] = s[at[0]];
    Q[2 * k + 1] = s[at[1]];
    QD[2 * k] = s[at[2]];
    QD[2 * k + 1] = s[at[3]];
    X[2 * k] = s[at[5]] - x_home[0];
    X[2 * k + 1] = s[at[5] + 1] - x_home[1];
    for (i = 0; i < n_state; ++i) W[k * n_state + i] = in[10 + i];
    if (k == n) break;
    in[0] = T[k];
    in[1] = dt;
    in[2] = Q[2 * k];
    in[3] = Q[2 * k + 1];
    in[4] = QD[2 * k];
    in[5] = QD[2 * k + 1];
    in[6] = F[2 * k];
    in[7] = F[2 * k + 1];
    in[8] = X_r[2 * k];
    in[9] = X_r[2 * k + 1];
    for (i = 0; i < 8; ++i)
      if (!(fabs(in[2 + i]) <= bound[i])) return k;
    if (law(arg, res, iw, work, 0)) return k;
    double sum = 0;
    for (i = 0; i < 2 + n_state; ++i) sum += out[i];
    if (!isfinite(sum)) return k;
    TAU[2 * k] = ctrl[0] = out[0];
    TAU[2 * k + 1] = ctrl[1] = out[1];
    for (i = 0; i < n_state; ++i) in[10 + i] = out[2 + i];
    for (j = 0; j < substeps; ++j) mj_step(model, data);
    *time += substeps * timestep;
  }
  return n + 1;
}
"""

#: the sums of the controller's output stay Python's left-to-right ones only up to this size (DiscreteLaw's check)
_MOST_OUTPUTS = 64


@functools.cache
def _loop():
    """The compiled loop and MuJoCo's ``mj_step`` (ctypes), or None where either is unavailable."""
    import mujoco

    from .native import compile_source

    here = Path(mujoco.__file__).parent
    found = sorted(here.glob("libmujoco.so*")) + sorted(here.glob("libmujoco*.dylib")) + sorted(here.glob("mujoco.dll"))
    try:
        lib = ctypes.CDLL(str(compile_source("ricl_arm_trial", _SOURCE)))
        mj = ctypes.CDLL(str(found[0]))
    except (IndexError, OSError, RuntimeError, subprocess.CalledProcessError):   # no compiler, cache or library
        return None
    fn = lib.ricl_arm_trial
    fn.restype = ctypes.c_int
    return fn, ctypes.cast(mj.mj_step, ctypes.c_void_p)


def _ptr(a) -> int:
    return a.ctypes.data


def arm_trial(plant, controller, T: np.ndarray, X_r: np.ndarray, dt: float, x_home: np.ndarray, rows: dict):
    """Run ``plant`` (:class:`ricl.ocp.mujoco_plants.PlanarArm`) under ``controller`` (the factory's
    ``adaptive-impedance``, compiled) for the periods of ``T`` (n + 1 samples), the reference ``X_r`` (n + 1, 2),
    recording into ``rows`` (``x``, ``f``, ``f_true``, ``q``, ``qd``: (n + 1, 2); ``w``: (n + 1, n_state); ``tau``:
    (n + 1, 2)), as the Python loop of :class:`ricl.verify.scenarios.mj_ch3.MujocoTrial` does.  Returns the first
    period the loop did not complete (n + 1: every one; k: row k measured, its step for the caller to take), or
    None (nothing run) where the native loop is not available.

    Parameters
    ----------
    plant : PlanarArm
        The MuJoCo bench, at the trial's start.
    controller : AdaptiveImpedanceController
        The factory's controller, reset.
    T : (n + 1,) ndarray
        The periods' times [s].
    X_r : (n + 1, 2) ndarray
        The reference [m].
    dt : float
        The controller's period [s].
    x_home : (2,) ndarray
        The tip's home position [m], subtracted from the measured x.
    rows : dict of ndarray
        The trial's sample arrays, filled from row 0.
    """
    fn = getattr(controller, "_fn", None)
    loop = _loop()
    n = T.size - 1
    state = np.asarray(getattr(controller, "state", np.zeros(0)), float)
    if (loop is None or fn is None or not fn.native or fn.n_in != 10 + state.size
            or fn.n_out != 2 + state.size or fn.n_out > _MOST_OUTPUTS or not (math.isfinite(dt) and dt > 0)
            or not np.isfinite(T).all()):
        return None
    run, mj_step = loop
    bound = np.ascontiguousarray(controller._bounds([("q", None, 2), ("qd", None, 2), ("f", None, 2),
                                                      ("x_r", None, 2)]), float)
    substeps = plant._steps(dt)
    noise = plant.noise_ahead(n + 1) if plant.bench["force_noise"] else None
    at = np.array([plant._q[0], plant._q[1], plant._qd[0], plant._qd[1], plant._f.start, plant._x.start,
                   plant._frame], dtype=np.intc)
    fn._in[10:] = state
    time = np.array([plant.time])
    X_r, T, x_home = (np.ascontiguousarray(a, float) for a in (X_r, T, x_home))
    v = ctypes.c_void_p
    k = run(ctypes.c_int(n), ctypes.c_int(substeps), ctypes.c_double(plant.model.opt.timestep), ctypes.c_double(dt),
            mj_step, v(plant.model._address), v(plant.data._address), v(_ptr(plant.data.sensordata)),
            v(_ptr(plant.data.ctrl)), v(_ptr(at)), v(None if noise is None else _ptr(noise)), v(_ptr(T)),
            v(_ptr(X_r)), v(_ptr(x_home)), ctypes.cast(fn._fn, v), ctypes.cast(fn._arg, v), ctypes.cast(fn._res, v),
            ctypes.cast(fn._iw, v), v(_ptr(fn._w)), v(_ptr(fn._in)), v(_ptr(fn._out)), ctypes.c_int(state.size),
            v(_ptr(bound)), *(v(_ptr(rows[key])) for key in ("x", "f", "f_true", "q", "qd", "w", "tau")),
            v(_ptr(time)))
    plant.time = float(time[0])
    if noise is not None:
        plant.noise_taken(min(k, n) + 1)
    controller.state = fn._in[10:].copy()
    return k
