"""Exploration signal nu of section 2.3.1: nu = sum_{w=1}^{10} (0.4 / w) sin(w t).

Channel 0 is the thesis's signal; channel j > 0 of an n-dimensional force uses the shifted
frequencies w + j/n so that the channels are not collinear (the thesis treats n = 1 only).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def frequencies(n: int) -> np.ndarray:
    """(n, 10) angular frequencies [rad/s] of each channel.

    Parameters
    ----------
    n : int
        Number of force channels, >= 1.
    """
    w = np.arange(1, 11, dtype=float)
    return np.array([w + j / n for j in range(n)])


def exploration(t, n: int, scale=1.0):
    """nu(t) for an n-dimensional force, times ``scale`` (CasADi or numpy ``t``).

    Parameters
    ----------
    t : float, ndarray or casadi.SX
        Time [s].
    n : int
        Number of force channels.
    scale : float, optional
        Amplitude factor (1 = the thesis's nu, in N).
    """
    W = frequencies(n)
    amp = 0.4 / np.arange(1, 11, dtype=float)
    if isinstance(t, (ca.SX, ca.MX)):
        return scale * ca.vertcat(*[ca.sum1(ca.DM(amp) * ca.sin(ca.DM(W[j]) * t)) for j in range(n)])
    t = np.asarray(t, float)
    return scale * np.stack([(amp * np.sin(np.multiply.outer(t, W[j]))).sum(-1) for j in range(n)], -1)
