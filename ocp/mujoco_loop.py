"""A MuJoCo plant's control periods in one native call: measure, the controller's compiled step, apply.

Through the :class:`ricl.ocp.plant.Plant` interface a control period costs MuJoCo's own steps plus the Python
around them (the sensor dictionary, the controller's argument checks and its ctypes call, the command written
back), several times the physics (``benchmarks/bench_mujoco.py``).  :func:`arm_trial` (the arm bench of
mj-ch3-experiment), :func:`base_velocity` (mj-ch5-kobuki's base) and :func:`base_torque` (mj-ch4-lumibot's) run a
run's periods in C instead, with the same operations in the same order: the sensors read as the plant's
``measure`` reads them (the same noise sequence, the same heading unwrap), the factory controller's compiled step
called on the same argument vector after the same range checks (:func:`ricl.ocp.validate.step_arguments`), its
finiteness check, ``mj_step`` the same number of times.  So the samples are bit for bit those of the Python loop
(tests compare them).  At the first period whose check fails the loop stops before the step and returns that
period, so that the caller's Python loop takes it over and refuses or handles it as it always does; the
controllers' states are then those before that step.

It needs a C compiler (:mod:`ricl.ocp.native`), the MuJoCo library the ``mujoco`` package loaded, and controllers
whose steps are compiled; otherwise each function returns None and the caller's loop runs.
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

/* A compiled controller (its CasADi function and buffers, as ricl.ocp.native.NativeFunction holds them). */
typedef struct { law_t f; const double** arg; double** res; void* iw; double* work; double* in; const double* out; }
  law_call;

/* The step of `c` on its inputs in[2 .. 2 + n_checked) (after t, dt), each within `bound` first (a NaN fails), and
   its output's left-to-right sum finite after (DiscreteLaw's checks): 0, else 1 (the step not to be taken). */
static int checked_step(const law_call* c, int n_checked, const double* bound, int n_out) {
  int i;
  for (i = 0; i < n_checked; ++i)
    if (!(fabs(c->in[2 + i]) <= bound[i])) return 1;
  if (c->f(c->arg, c->res, c->iw, c->work, 0)) return 1;
  double sum = 0;
  for (i = 0; i < n_out; ++i) sum += c->out[i];
  return !isfinite(sum);
}

/* Python's float remainder x % m: the sign of m (fmod's is x's). */
static double py_mod(double x, double m) {
  double r = fmod(x, m);
  if (r) { if ((m < 0) != (r < 0)) r += m; } else r = copysign(0.0, m);
  return r;
}

/* The arm bench's periods k = 0..n: row k measured (q, qd, f with the sensor's noise, f_true, x - x_home, the
   controller's state), then, for k < n, the controller's step on [t, dt, q, qd, f, x_r, state] and the torques held
   for `substeps` MuJoCo steps.  Returns n + 1 when every period ran, else the period whose check failed (its row
   measured, its step not taken). */
int ricl_arm_trial(int n, int substeps, double timestep, double dt, mj_step_t mj_step, const void* model,
                   void* data, const double* s, double* ctrl, const int* at, const double* noise, const double* T,
                   const double* X_r, const double* x_home, const law_call* c, int n_state, const double* bound,
                   double* X, double* F, double* FT, double* Q, double* QD, double* W, double* TAU, double* time) {
  int k, i, j;
  double* in = c->in;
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
    if (checked_step(c, 8, bound, 2 + n_state)) return k;
    TAU[2 * k] = ctrl[0] = c->out[0];
    TAU[2 * k + 1] = ctrl[1] = c->out[1];
    for (i = 0; i < n_state; ++i) in[10 + i] = c->out[2 + i];
    for (j = 0; j < substeps; ++j) mj_step(model, data);
    *time += substeps * timestep;
  }
  return n + 1;
}

/* DifferentialDrive.measure at row k into POSE, Z, WHEELS, SLIP (the heading unwrapped in *theta). */
static void base_measure(int k, const double* s, const int* at, double r, double b, double* theta, double* POSE,
                         double* Z, double* WHEELS, double* SLIP) {
  const double pi = 3.141592653589793;
  const double qw = s[at[0]], qx = s[at[0] + 1], qy = s[at[0] + 2], qz = s[at[0] + 3];
  const double yaw = atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));
  *theta += py_mod(yaw - *theta + pi, 2 * pi) - pi;
  const double v = s[at[1]], omega = s[at[2] + 2], wl = s[at[3]], wr = s[at[4]];
  POSE[3 * k] = s[at[5]];
  POSE[3 * k + 1] = s[at[5] + 1];
  POSE[3 * k + 2] = *theta;
  Z[2 * k] = v;
  Z[2 * k + 1] = omega;
  WHEELS[2 * k] = wl;
  WHEELS[2 * k + 1] = wr;
  SLIP[2 * k] = wl * r - (v - omega * b / 2);
  SLIP[2 * k + 1] = wr * r - (v + omega * b / 2);
}

/* The velocity-commanded base's periods k = 0..n (ricl.verify.parts.velocity_loop): row k measured as
   DifferentialDrive.measure does (pose with the heading unwrapped in *theta, z, wheels, slip; X = [pose, eta or 0]),
   then, for k < n, the kinematic controller's step on [t, dt, pose, p_r, z_r, eta] (R's row k: p_r, z_r), after
   its zones' barriers at [t, x, y] (`guard`, when given: each > 0), and the command as wheel-speed targets held for
   `substeps` MuJoCo steps.  Returns as ricl_arm_trial. */
int ricl_base_velocity(int n, int substeps, double timestep, double dt, mj_step_t mj_step, const void* model,
                       void* data, const double* s, double* ctrl, const int* at, double wheel_radius,
                       double wheel_base, double* theta, const double* T, const double* R, const law_call* c,
                       int n_state, const double* bound, const law_call* guard, int n_guard, double* X, double* U,
                       double* POSE, double* Z, double* WHEELS, double* SLIP, double* time) {
  int k, i, j;
  double* in = c->in;
  for (k = 0; k <= n; ++k) {
    base_measure(k, s, at, wheel_radius, wheel_base, theta, POSE, Z, WHEELS, SLIP);
    for (i = 0; i < 3; ++i) X[6 * k + i] = POSE[3 * k + i];
    for (i = 0; i < 3; ++i) X[6 * k + 3 + i] = n_state == 3 ? in[10 + i] : 0.0;
    if (k == n) break;
    in[0] = T[k];
    in[1] = dt;
    for (i = 0; i < 3; ++i) in[2 + i] = POSE[3 * k + i];
    for (i = 0; i < 5; ++i) in[5 + i] = R[5 * k + i];
    for (i = 0; i < 8; ++i)
      if (!(fabs(in[2 + i]) <= bound[i])) return k;
    if (guard) {
      guard->in[0] = T[k];
      guard->in[1] = in[2];
      guard->in[2] = in[3];
      if (guard->f(guard->arg, guard->res, guard->iw, guard->work, 0)) return k;
      for (i = 0; i < n_guard; ++i)
        if (!(guard->out[i] > 0)) return k;
    }
    if (checked_step(c, 0, bound, 2 + n_state)) return k;
    const double a = c->out[0], b = c->out[1];
    U[2 * k] = a;
    U[2 * k + 1] = b;
    for (i = 0; i < n_state; ++i) in[10 + i] = c->out[2 + i];
    ctrl[0] = (a - b * wheel_base / 2) / wheel_radius;
    ctrl[1] = (a + b * wheel_base / 2) / wheel_radius;
    for (j = 0; j < substeps; ++j) mj_step(model, data);
    *time += substeps * timestep;
  }
  return n + 1;
}

/* The torque-driven base's periods k = 0..n (ricl.verify.parts.torque_loop): the humans' bodies placed (H's row
   k, n_h of them), row k measured (X = [ref row k (n_ref), pose, z, eta or 0, psi_hat or 0]), then, for k < n, the
   kinematic controller's step on [t, dt, pose, p_r, z_r, eta] (targets' row k), z_c' the backward difference (0
   at k = 0), the dynamic controller's on [t, dt, pose, z, z_c, z_c', psi_hat], and tau as wheel torques, each
   MuJoCo step clipped to the motors' torque-speed lines.  Returns as ricl_arm_trial. */
int ricl_base_torque(int n, int substeps, double timestep, double dt, mj_step_t mj_step, const void* model,
                     void* data, const double* s, double* ctrl, const double* qvel, const int* dofs, const int* at,
                     double r, double b, double ts, double w0, double* theta, double* mocap, int n_h,
                     const double* H, const double* T, const double* ref, int n_ref, const double* targets,
                     const law_call* kin, int n_eta, const double* bound_kin, const law_call* dyn, int n_psi,
                     const double* bound_dyn, double* X, double* U, double* ZC, double* POSE, double* Z,
                     double* WHEELS, double* SLIP, double* time) {
  int k, i, j;
  const int w = n_ref + 12;
  double* ki = kin->in;
  double* di = dyn->in;
  for (k = 0; k <= n; ++k) {
    for (i = 0; i < n_h; ++i) {
      mocap[3 * i] = H[2 * (k * n_h + i)];
      mocap[3 * i + 1] = H[2 * (k * n_h + i) + 1];
    }
    base_measure(k, s, at, r, b, theta, POSE, Z, WHEELS, SLIP);
    for (i = 0; i < n_ref; ++i) X[w * k + i] = ref[n_ref * k + i];
    for (i = 0; i < 3; ++i) X[w * k + n_ref + i] = POSE[3 * k + i];
    X[w * k + n_ref + 3] = Z[2 * k];
    X[w * k + n_ref + 4] = Z[2 * k + 1];
    for (i = 0; i < 3; ++i) X[w * k + n_ref + 5 + i] = n_eta == 3 ? ki[10 + i] : 0.0;
    for (i = 0; i < 4; ++i) X[w * k + n_ref + 8 + i] = n_psi == 4 ? di[11 + i] : 0.0;
    if (k == n) break;
    ki[0] = T[k];
    ki[1] = dt;
    for (i = 0; i < 3; ++i) ki[2 + i] = POSE[3 * k + i];
    for (i = 0; i < 5; ++i) ki[5 + i] = targets[5 * k + i];
    if (checked_step(kin, 8, bound_kin, 2 + n_eta)) return k;
    di[0] = T[k];
    di[1] = dt;
    for (i = 0; i < 3; ++i) di[2 + i] = POSE[3 * k + i];
    di[5] = Z[2 * k];
    di[6] = Z[2 * k + 1];
    di[7] = kin->out[0];
    di[8] = kin->out[1];
    di[9] = k == 0 ? 0.0 : (kin->out[0] - ZC[2 * (k - 1)]) / dt;
    di[10] = k == 0 ? 0.0 : (kin->out[1] - ZC[2 * (k - 1) + 1]) / dt;
    if (checked_step(dyn, 9, bound_dyn, 2 + n_psi)) return k;   /* neither controller's state has moved yet */
    ZC[2 * k] = kin->out[0];
    ZC[2 * k + 1] = kin->out[1];
    for (i = 0; i < n_eta; ++i) ki[10 + i] = kin->out[2 + i];
    for (i = 0; i < n_psi; ++i) di[11 + i] = dyn->out[2 + i];
    const double a = dyn->out[0], c = dyn->out[1];
    U[2 * k] = a;
    U[2 * k + 1] = c;
    const double u0 = r / 2 * a - r / b * c, u1 = r / 2 * a + r / b * c;
    for (j = 0; j < substeps; ++j) {
      for (i = 0; i < 2; ++i) {
        const double wi = qvel[dofs[i]], ui = i ? u1 : u0;
        const double lo = -ts * (1 + wi / w0), hi = ts * (1 - wi / w0);
        const double m = lo > ui ? lo : ui;
        ctrl[i] = hi < m ? hi : m;
      }
      mj_step(model, data);
    }
    *time += substeps * timestep;
  }
  return n + 1;
}
"""

#: the sums of the controller's output stay Python's left-to-right ones only up to this size (DiscreteLaw's check)
_MOST_OUTPUTS = 64


class _LawCall(ctypes.Structure):
    """A compiled function and its buffers (:class:`ricl.ocp.native.NativeFunction`'s), as the C loops call it."""

    _fields_ = [(name, ctypes.c_void_p) for name in ("f", "arg", "res", "iw", "work", "in_", "out")]

    @classmethod
    def of(cls, fn) -> _LawCall:
        v = ctypes.c_void_p
        return cls(ctypes.cast(fn._fn, v), ctypes.cast(fn._arg, v), ctypes.cast(fn._res, v), ctypes.cast(fn._iw, v),
                   fn._w.ctypes.data, fn._in.ctypes.data, fn._out.ctypes.data)


@functools.cache
def _loops():
    """The compiled loops and MuJoCo's ``mj_step`` (ctypes), or None where either is unavailable."""
    import mujoco

    from .native import compile_source

    here = Path(mujoco.__file__).parent
    found = sorted(here.glob("libmujoco.so*")) + sorted(here.glob("libmujoco*.dylib")) + sorted(here.glob("mujoco.dll"))
    try:
        lib = ctypes.CDLL(str(compile_source("ricl_mujoco_loops", _SOURCE)))
        mj = ctypes.CDLL(str(found[0]))
    except (IndexError, OSError, RuntimeError, subprocess.CalledProcessError):   # no compiler, cache or library
        return None
    for fn in (lib.ricl_arm_trial, lib.ricl_base_velocity, lib.ricl_base_torque):
        fn.restype = ctypes.c_int
    return lib, ctypes.cast(mj.mj_step, ctypes.c_void_p)


def _ptr(a) -> ctypes.c_void_p:
    return ctypes.c_void_p(None if a is None else a.ctypes.data)


def _compiled(controller, n_inputs: int):
    """The controller's compiled step taking [t, dt, ``n_inputs`` numbers, state], or None (not compiled, another
    layout, or an output whose finiteness check the loops do not repeat)."""
    fn = getattr(controller, "_fn", None)
    state = np.asarray(getattr(controller, "state", np.zeros(0)), float)
    if (fn is None or not getattr(fn, "native", False) or fn.n_in != 2 + n_inputs + state.size
            or fn.n_out != 2 + state.size or fn.n_out > _MOST_OUTPUTS):
        return None
    fn._in[2 + n_inputs:] = state
    return fn


def _clock(T: np.ndarray, dt: float) -> bool:
    return math.isfinite(dt) and dt > 0 and bool(np.isfinite(T).all())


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
    loops, fn = _loops(), _compiled(controller, 8)
    if loops is None or fn is None or not _clock(T, dt):
        return None
    (lib, mj_step), n, n_state = loops, T.size - 1, fn.n_out - 2
    bound = np.ascontiguousarray(controller._bounds([("q", None, 2), ("qd", None, 2), ("f", None, 2),
                                                      ("x_r", None, 2)]), float)
    substeps = plant._steps(dt)
    noise = plant.noise_ahead(n + 1) if plant.bench["force_noise"] else None
    at = np.array([plant._q[0], plant._q[1], plant._qd[0], plant._qd[1], plant._f.start, plant._x.start,
                   plant._frame], dtype=np.intc)
    time = np.array([plant.time])
    X_r, T, x_home = (np.ascontiguousarray(a, float) for a in (X_r, T, x_home))
    call = _LawCall.of(fn)
    k = lib.ricl_arm_trial(
        ctypes.c_int(n), ctypes.c_int(substeps), ctypes.c_double(plant.model.opt.timestep), ctypes.c_double(dt),
        mj_step, ctypes.c_void_p(plant.model._address), ctypes.c_void_p(plant.data._address),
        _ptr(plant.data.sensordata), _ptr(plant.data.ctrl), _ptr(at), _ptr(noise), _ptr(T), _ptr(X_r), _ptr(x_home),
        ctypes.byref(call), ctypes.c_int(n_state), _ptr(bound),
        *(_ptr(rows[key]) for key in ("x", "f", "f_true", "q", "qd", "w", "tau")), _ptr(time))
    plant.time = float(time[0])
    if noise is not None:
        plant.noise_taken(min(k, n) + 1)
    controller.state = fn._in[10:].copy()
    return k


#: the base's measurements a native loop records per period, with their widths
BASE_MEASURED = {"pose": 3, "z": 2, "wheels": 2, "slip": 2}


def base_rows(n: int, **given: np.ndarray) -> dict:
    """The ``rows`` of :func:`base_velocity` and :func:`base_torque`: the run's arrays ``given`` (``X``, ``U``, ...)
    and one empty array per base measurement (:data:`BASE_MEASURED`) for the n + 1 periods.

    Parameters
    ----------
    n : int
        The run's periods.
    **given : ndarray
        The run's own arrays, filled by the loop as they are.
    """
    return {**given, **{key: np.empty((n + 1, width)) for key, width in BASE_MEASURED.items()}}


def measured_until(rows: dict, start: int, measured: dict) -> None:
    """The base's measurements of ``rows`` up to period ``start`` (the first one the native loop left to the
    Python loop; at most the last) as ``measured``'s lists, which the Python loop extends.

    Parameters
    ----------
    rows : dict of ndarray
        The native loop's rows (:func:`base_rows`).
    start : int
        The period the native loop returned.
    measured : dict
        The Python loop's measurements by name, set here.
    """
    for key in BASE_MEASURED:
        measured[key] = list(rows[key][:min(start, rows[key].shape[0] - 1) + 1])


def base_velocity(plant, controller, T: np.ndarray, R: np.ndarray, dt: float, rows: dict):
    """Run ``plant`` (:class:`ricl.ocp.mujoco_plants.DifferentialDrive`, velocity actuation) under ``controller``
    (the factory's ``blf-kinematic`` or ``kanayama``, compiled) for the periods of ``T`` (n + 1), its reference
    rows ``R`` (n + 1, 5: p_r, z_r), recording into ``rows`` (``X`` (n + 1, 6): pose, eta or 0; ``U`` (n, 2);
    ``pose`` (n + 1, 3), ``z``, ``wheels``, ``slip`` (n + 1, 2)), as :func:`ricl.verify.parts.velocity_loop.drive`
    does.  Returns as :func:`arm_trial`.

    Parameters
    ----------
    plant : DifferentialDrive
        The MuJoCo base, at the run's start.
    controller : KanayamaController or BarrierLyapunovController
        The factory's controller, reset.
    T : (n + 1,) ndarray
        The periods' times [s].
    R : (n + 1, 5) ndarray
        The reference [p_r (m, m, rad), z_r (m/s, rad/s)] per period.
    dt : float
        The controller's period [s].
    rows : dict of ndarray
        The run's arrays, filled from row 0.
    """
    loops, fn = _loops(), _compiled(controller, 8)
    if (loops is None or fn is None or plant.actuation != "velocity" or fn.n_out - 2 not in (0, 3)
            or not _clock(T, dt)):
        return None
    guard = getattr(controller, "_barriers", None) if getattr(controller, "humans", None) else None
    if guard is not None and not guard.native:
        return None
    (lib, mj_step), n, n_state = loops, T.size - 1, fn.n_out - 2
    bound = np.ascontiguousarray(controller._bounds([("pose", None, 3), ("p_r", None, 3), ("z_r", None, 2)]), float)
    a = plant._at
    at = np.array([a["orientation"], a["velocity"], a["rate"], a["wheel_left"], a["wheel_right"], a["position"]],
                  dtype=np.intc)
    time, theta = np.array([plant.time]), np.array([plant._theta])
    T, R = (np.ascontiguousarray(x, float) for x in (T, R))
    call, guarded = _LawCall.of(fn), None if guard is None else _LawCall.of(guard)
    k = lib.ricl_base_velocity(
        ctypes.c_int(n), ctypes.c_int(plant._steps(dt)), ctypes.c_double(plant.model.opt.timestep),
        ctypes.c_double(dt), mj_step, ctypes.c_void_p(plant.model._address), ctypes.c_void_p(plant.data._address),
        _ptr(plant.data.sensordata), _ptr(plant.data.ctrl), _ptr(at), ctypes.c_double(plant.params["wheel_radius"]),
        ctypes.c_double(plant.params["wheel_base"]), _ptr(theta), _ptr(T), _ptr(R), ctypes.byref(call),
        ctypes.c_int(n_state), _ptr(bound), None if guarded is None else ctypes.byref(guarded),
        ctypes.c_int(0 if guard is None else guard.n_out),
        *(_ptr(rows[key]) for key in ("X", "U", "pose", "z", "wheels", "slip")), _ptr(time))
    plant.time, plant._theta = float(time[0]), float(theta[0])
    controller.state = fn._in[10:].copy()
    return k


def base_torque(plant, kin, dyn, T: np.ndarray, ref: np.ndarray, targets: np.ndarray, H: np.ndarray | None,
                dt: float, rows: dict):
    """Run ``plant`` (:class:`ricl.ocp.mujoco_plants.DifferentialDrive`, torque actuation) under the factory's
    kinematic controller ``kin`` and ``robust-dynamic`` ``dyn`` (both compiled) for the periods of ``T`` (n + 1),
    as :func:`ricl.verify.parts.torque_loop.drive` does: the humans' bodies at ``H`` (n + 1, humans, 2) each
    period, the social reference state ``ref`` (n + 1, n_ref) and the targets [p_r, z_r] (n + 1, 5); recording
    into ``rows`` (``X`` (n + 1, n_ref + 12), ``U``, ``Zc`` (n, 2); ``pose`` (n + 1, 3), ``z``, ``wheels``,
    ``slip`` (n + 1, 2)).  Returns as :func:`arm_trial` (at a returned period neither controller has stepped).

    Parameters
    ----------
    plant : DifferentialDrive
        The MuJoCo base, at the run's start.
    kin : KanayamaController or SaturatedController
        The factory's kinematic controller, reset.
    dyn : RobustDynamicController
        The factory's dynamic controller, reset.
    T : (n + 1,) ndarray
        The periods' times [s].
    ref : (n + 1, n_ref) ndarray
        The reference's state per period (n_ref = 0 without one).
    targets : (n + 1, 5) ndarray
        [p_r (m, m, rad), z_r (m/s, rad/s)] per period.
    H : (n + 1, humans, 2) ndarray or None
        The humans' positions [m] per period.
    dt : float
        The controller's period [s].
    rows : dict of ndarray
        The run's arrays, filled from row 0.
    """
    loops, fk, fd = _loops(), _compiled(kin, 8), _compiled(dyn, 9)
    if (loops is None or fk is None or fd is None or plant.actuation != "torque" or fk.n_out - 2 not in (0, 3)
            or fd.n_out - 2 != 4 or not hasattr(dyn, "psi_hat") or not _clock(T, dt)):
        return None
    (lib, mj_step), n = loops, T.size - 1
    n_h = 0 if H is None else H.shape[1]
    if n_h > plant.data.mocap_pos.shape[0]:
        return None
    bound_k = np.ascontiguousarray(kin._bounds([("pose", None, 3), ("p_r", None, 3), ("z_r", None, 2)]), float)
    bound_d = np.ascontiguousarray(dyn._bounds([("pose", None, 3), ("z", None, 2), ("z_c", None, 2),
                                                ("zc_dot", None, 2)]), float)
    a = plant._at
    at = np.array([a["orientation"], a["velocity"], a["rate"], a["wheel_left"], a["wheel_right"], a["position"]],
                  dtype=np.intc)
    dofs = np.array(plant._wheel_dofs, dtype=np.intc)
    time, theta = np.array([plant.time]), np.array([plant._theta])
    T, ref, targets = (np.ascontiguousarray(x, float) for x in (T, ref, targets))
    H = None if H is None else np.ascontiguousarray(H, float)
    ck, cd = _LawCall.of(fk), _LawCall.of(fd)
    p = plant.params
    k = lib.ricl_base_torque(
        ctypes.c_int(n), ctypes.c_int(plant._steps(dt)), ctypes.c_double(plant.model.opt.timestep),
        ctypes.c_double(dt), mj_step, ctypes.c_void_p(plant.model._address), ctypes.c_void_p(plant.data._address),
        _ptr(plant.data.sensordata), _ptr(plant.data.ctrl), _ptr(plant.data.qvel), _ptr(dofs), _ptr(at),
        ctypes.c_double(p["wheel_radius"]), ctypes.c_double(p["wheel_base"]), ctypes.c_double(p["torque_limit"]),
        ctypes.c_double(p["no_load_speed"]), _ptr(theta), _ptr(plant.data.mocap_pos), ctypes.c_int(n_h), _ptr(H),
        _ptr(T), _ptr(ref), ctypes.c_int(ref.shape[1]), _ptr(targets), ctypes.byref(ck), ctypes.c_int(fk.n_out - 2),
        _ptr(bound_k), ctypes.byref(cd), ctypes.c_int(4), _ptr(bound_d),
        *(_ptr(rows[key]) for key in ("X", "U", "Zc", "pose", "z", "wheels", "slip")), _ptr(time))
    plant.time, plant._theta = float(time[0]), float(theta[0])
    kin.state, dyn.state = fk._in[10:].copy(), fd._in[11:].copy()
    return k
