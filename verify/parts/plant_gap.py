"""The gap between one controller's runs on two plants (ricl's model and MuJoCo), for the MuJoCo scenarios:
positions and headings from the traces' state columns ``x``, ``y``, ``theta``, the inner loop's velocity error,
the wheels' slip, and both runs' least zone margins."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp.simulate import Trace, evaluate_signals


def pose(tr: Trace) -> np.ndarray:
    """The robot's [x, y, theta] per sample, wherever the trace keeps them."""
    return tr.x[:, [tr.state_names.index(k) for k in ("x", "y", "theta")]]


def with_signals(tr: Trace, sig: ca.Function, measured: dict, rows: tuple) -> Trace:
    """``tr`` with the original scenario's signals ``sig(t, s, w, p)`` evaluated on its recorded states (the loop's
    law and the claims' quantities, from the measured poses), the ``rows`` keys as (samples, k) arrays, and the
    plant's ``slip`` where it reports one."""
    tr.signals.update(evaluate_signals(sig, Trace(tr.t, tr.x, np.zeros((tr.u.shape[0], 1)), tr.state_names)))
    for key in rows:
        tr.signals[key] = np.asarray(tr.signals[key]).reshape(tr.t.size, -1)
    if "slip" in measured:
        tr.signals["slip"] = measured["slip"]
    return tr


def gap(mujoco: Trace, model: Trace, inner_mujoco: np.ndarray, inner_model: np.ndarray) -> dict:
    """Position [m] and heading [rad] differences, the inner loops' velocity errors (rows [v, omega] [m/s,
    rad/s]: z - z_c) on each plant, the wheels' largest slip [m/s], and the least zone margins [m]."""
    a, b = pose(mujoco), pose(model)
    d = np.linalg.norm(a[:, :2] - b[:, :2], axis=1)
    out = {"rms_position_gap": float(np.sqrt(np.mean(d**2))), "max_position_gap": float(d.max()),
           "final_position_gap": float(d[-1]), "max_heading_gap": float(np.abs(a[:, 2] - b[:, 2]).max())}
    for name, e in (("", inner_mujoco), ("_model", inner_model)):
        e = np.abs(e)
        out.update({f"max_inner_loop_error_v{name}": float(e[:, 0].max()),
                    f"max_inner_loop_error_omega{name}": float(e[:, 1].max()),
                    f"rms_inner_loop_error_v{name}": float(np.sqrt(np.mean(e[:, 0] ** 2))),
                    f"rms_inner_loop_error_omega{name}": float(np.sqrt(np.mean(e[:, 1] ** 2)))})
    if "slip" in mujoco.signals:
        out["max_wheel_slip"] = float(np.abs(mujoco.signals["slip"]).max())
    for name, tr in (("mujoco", mujoco), ("model", model)):
        m = tr.signals.get("margin_robot", np.zeros(0))
        out[f"min_zone_margin_{name}"] = float(m.min()) if m.size else None
    return out
