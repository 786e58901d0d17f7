"""Trajectory parametrisations of chapter 3; every function accepts numpy or CasADi ``s``.

``s`` = (t - t0) / (tf - t0) in [0, 1].
"""

from __future__ import annotations

from math import comb

import numpy as np


def bezier(control_points, s):
    """Bezier curve (3.12)-(3.13) of order N = len(control_points) - 1.

    x_r(s) = sum_i O_i N! / (i! (N - i)!) s^i (1 - s)^(N - i); the thesis's first line of (3.12)
    omits the (N - i)! factorial (docs/deviations.md).

    Parameters
    ----------
    control_points : (N+1, n) control points O_i [m] (numbers or CasADi expressions).
    s : the path parameter in [0, 1] (dimensionless; t / duration), a number, an array or a CasADi symbol.

    Returns
    -------
    (n,) for a scalar s, (len(s), n) for an array, a CasADi (n,) for a symbolic one [m].
    """
    P = np.asarray(control_points, dtype=object if _symbolic(control_points) else float)
    N = P.shape[0] - 1
    terms = [comb(N, i) * s**i * (1 - s) ** (N - i) for i in range(N + 1)]
    if _symbolic(s) or P.dtype == object:
        import casadi as ca

        return sum((terms[i] * ca.vertcat(*P[i]) for i in range(N + 1)), ca.SX.zeros(P.shape[1]))
    B = np.stack(np.broadcast_arrays(*terms), axis=-1)
    return B @ P


def quadratic_reference(theta, x0, xf, s):
    """(3.45): second-order Bezier with fixed ends x0, xf and middle control point theta.

    Parameters
    ----------
    theta : the middle control point [m] (n,).
    x0, xf : the ends [m] (n,).
    s : the path parameter in [0, 1] (see :func:`bezier`).
    """
    return bezier(_stack(x0, theta, xf), s)


def task_trajectory(x0, xf, s):
    """(3.46): (1 - s)^2 x0 + s^2 xf, i.e. (3.45) with theta = 0 (as printed).

    Parameters
    ----------
    x0, xf : the task's ends [m] (n,).
    s : the path parameter in [0, 1] (see :func:`bezier`).
    """
    return quadratic_reference(np.zeros(np.size(x0)), x0, xf, s)


def minimum_jerk(theta, x0, xf, s):
    """(3.50): x0 + (xf - x0) p(s) theta, p = 10 s^3 - 15 s^4 + 6 s^5.

    Parameters
    ----------
    theta : the scale of the motion [dimensionless] (1: from x0 to xf).
    x0, xf : the ends [m] (n,).
    s : the path parameter in [0, 1] (see :func:`bezier`).
    """
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    x0, xf = np.asarray(x0, float), np.asarray(xf, float)
    if _symbolic(s) or _symbolic(theta):
        import casadi as ca

        return ca.DM(x0) + ca.DM(xf - x0) * (p * theta)
    return x0 + np.multiply.outer(p * np.asarray(theta, float), xf - x0)


#: the reference parametrisations of chapter 3: (3.45) with theta in R^2, (3.50) with a scalar theta
PARAMETRISATIONS = ("quadratic", "minimum-jerk")


def reference_path(parametrisation: str, theta, x0, xf, s):
    """x_r(theta, s) of a parametrisation: the quadratic Bezier (3.45) or the minimum-jerk form (3.50).

    Parameters
    ----------
    parametrisation : "quadratic" or "minimum-jerk" (:data:`PARAMETRISATIONS`).
    theta : its parameter ([m] (n,) for "quadratic", dimensionless scalar for "minimum-jerk").
    x0, xf : the ends [m] (n,).
    s : the path parameter in [0, 1].
    """
    if parametrisation == "quadratic":
        return quadratic_reference(theta, x0, xf, s)
    return minimum_jerk(theta, x0, xf, s)


def task_path(parametrisation: str, x0, xf, s):
    """The task trajectory x_t(s) a reference is scored against in (3.9): (3.46) for the quadratic
    parametrisation, uniform motion from x0 to xf for the minimum-jerk one (3.5.1).

    Parameters
    ----------
    parametrisation : "quadratic" or "minimum-jerk".
    x0, xf : the task's ends [m] (n,).
    s : the path parameter in [0, 1].
    """
    if parametrisation == "quadratic":
        return task_trajectory(x0, xf, s)
    import casadi as ca

    return ca.DM(np.asarray(x0, float)) + ca.DM(np.asarray(xf, float) - np.asarray(x0, float)) * s


def _symbolic(v) -> bool:
    import casadi as ca

    if isinstance(v, (ca.SX, ca.MX)):
        return True
    if isinstance(v, (list, tuple, np.ndarray)) and np.asarray(v, dtype=object).size:
        return any(isinstance(e, (ca.SX, ca.MX)) for e in np.asarray(v, dtype=object).ravel())
    return False


def _stack(x0, theta, xf):
    if _symbolic(theta):
        import casadi as ca

        n = np.size(x0)
        return np.array([[ca.SX(float(x0[j])) for j in range(n)], [theta[j] for j in range(n)],
                         [ca.SX(float(xf[j])) for j in range(n)]], dtype=object)
    return np.vstack([np.asarray(x0, float), np.asarray(theta, float), np.asarray(xf, float)])
