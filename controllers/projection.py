r"""Parameter projection onto a box: an adaptive estimate kept within bounds the user knows the true parameters
lie in (Ioannou and Sun, *Robust Adaptive Control*, 8.5.5; the thesis's gradient laws (3.35) and Slotine-Li's
have none).

For a gradient law :math:`\dot{\hat\Psi} = \tau` whose Lyapunov function carries
:math:`\tilde\Psi^T \Gamma \tilde\Psi / 2` with :math:`\Gamma` diagonal, the projected rate

.. math::
    \mathrm{Proj}(\tau)_i = 0 \text{ where } \hat\Psi_i \ge \overline\Psi_i,\ \tau_i > 0
    \text{ or } \hat\Psi_i \le \underline\Psi_i,\ \tau_i < 0;\quad \tau_i \text{ otherwise}

only drops terms :math:`\Gamma_{ii}\tilde\Psi_i\tau_i \ge 0` when the true :math:`\Psi` lies in the box, so the
Lyapunov derivative is at most the unprojected one and the theorem's conclusions stand; inside the box the law is
unchanged.  A sampled step (:class:`ricl.controllers.discrete.DiscreteLaw`) integrates the projected rate and then
clips the estimate to the box (the Euclidean projection, which is the Gamma-metric one for diagonal Gamma), so no
step leaves it.  With a non-diagonal Gamma the component-wise projection does not keep that inequality, and a box
is refused.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError


def box(key: str, bounds, n: int, gamma: np.ndarray, start: np.ndarray, gamma_key: str):
    """(lower, upper) of the box, or None for None; refused by name where ``gamma`` is not diagonal or the estimate
    starts outside the box.

    Parameters
    ----------
    key : str
        The keyword the user gave the box as (quoted in an error).
    bounds : [lower, upper] or None
        Each a number or n numbers, lower < upper entry by entry, -inf / inf for a side left free.
    n : int
        The estimate's size.
    gamma : (n, n) ndarray
        Its adaptation gain (the metric of its Lyapunov term).
    start : (n,) ndarray
        Its initial value.
    gamma_key : str
        The gain's name (quoted in an error).
    """
    if bounds is None:
        return None
    if isinstance(bounds, str | bytes | dict) or not hasattr(bounds, "__len__") or len(bounds) != 2:
        raise InputError(key, f"a pair [lower, upper] of the estimate's bounds (each a number or {n} numbers); got "
                              f"{bounds!r}")
    ends = []
    for side, b in zip(("lower", "upper"), bounds, strict=True):
        a = validate.numbers(f"{key}.{side}", b).ravel()
        if a.size not in (1, n) or np.isnan(a).any():
            raise InputError(f"{key}.{side}", f"a number or {n} numbers (-inf, inf allowed, not NaN); got {b!r}")
        ends.append(np.broadcast_to(a, (n,)).copy())
    lo, hi = ends
    if not np.all(lo < hi):
        raise InputError(key, f"needs lower < upper in every entry; got lower {lo.tolist()}, upper {hi.tolist()}")
    if np.count_nonzero(gamma - np.diag(np.diag(gamma))):
        raise InputError(key, f"a box projection keeps the Lyapunov inequality only with a diagonal {gamma_key}; "
                              f"give a diagonal {gamma_key} or no bounds")
    if np.any(start < lo) or np.any(start > hi):
        raise InputError(key, f"the estimate starts outside the box: {start.tolist()} against lower {lo.tolist()}, "
                              f"upper {hi.tolist()}")
    return lo, hi


def rate(w, w_dot, lo: np.ndarray, hi: np.ndarray):
    """The projected rate: a component pushing out at its bound is held (module docstring).

    Parameters
    ----------
    w, w_dot : casadi.SX
        The estimate and its unprojected rate.
    lo, hi : ndarray
        The box (-inf / inf where free).
    """
    out = [ca.if_else(ca.logic_or(ca.logic_and(w[i] >= hi[i], w_dot[i] > 0),
                                  ca.logic_and(w[i] <= lo[i], w_dot[i] < 0)), 0, w_dot[i])
           if np.isfinite(lo[i]) or np.isfinite(hi[i]) else w_dot[i] for i in range(lo.size)]
    return ca.vertcat(*out)


def clip(w, lo: np.ndarray, hi: np.ndarray):
    """The estimate clipped to the box after a sampled step.

    Parameters
    ----------
    w : casadi.SX or casadi.MX
        The estimate after the step.
    lo, hi : ndarray
        The box (-inf / inf where free).
    """
    return ca.fmin(ca.fmax(w, ca.DM(lo)), ca.DM(hi))
