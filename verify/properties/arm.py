"""Properties 1-3 of section 3.1.1 checked on sampled states of the symbolic arm.

States are drawn uniformly over joint angles away from the singular configurations
(|sin q2| >= 0.2), joint velocities in [-3, 3] rad/s, and test vectors a, b, rho in [-1, 1];
all checks are vectorised CasADi maps, one call each.
"""

from __future__ import annotations

import numpy as np

from ricl.ocp.arm import TwoLinkArm
from ricl.verify.claims import Check, Claim

SAMPLES = 2000


def samples(n: int = SAMPLES, seed: int = 0):
    rng = np.random.default_rng(seed)
    q1 = rng.uniform(-np.pi, np.pi, n)
    q2 = rng.uniform(0.2, np.pi - 0.2, n) * rng.choice([-1.0, 1.0], n)
    q = np.vstack([q1, q2])
    keep = np.abs(np.sin(q[1])) >= 0.2
    q = q[:, keep]
    n = q.shape[1]
    unit = [rng.uniform(-1, 1, (2, n)) for _ in range(3)]
    return (q, rng.uniform(-3, 3, (2, n)), *unit)


def evaluate(arm: TwoLinkArm, n: int = SAMPLES, seed: int = 0) -> dict:
    """Worst errors over the samples (relative where a scale exists)."""
    q, qd, a, b, rho = samples(n, seed)
    N = q.shape[1]
    psi = arm.psi
    MR, CR, GR, MRd = (np.asarray(v) for v in arm.cartesian_model.map(N)(q, qd, psi))
    MR = MR.reshape(2, N, 2).transpose(1, 0, 2)
    CR = CR.reshape(2, N, 2).transpose(1, 0, 2)
    MRd = MRd.reshape(2, N, 2).transpose(1, 0, 2)
    GR = np.asarray(GR).T
    sym = np.abs(MR - MR.transpose(0, 2, 1)).max(axis=(1, 2)) / np.abs(MR).max(axis=(1, 2))
    lam_min = np.linalg.eigvalsh(0.5 * (MR + MR.transpose(0, 2, 1)))[:, 0]
    S = 2 * CR - MRd
    quad = np.einsum("ni,nij,nj->n", rho.T, S, rho.T)
    scale2 = np.einsum("ni,ni->n", rho.T, rho.T) * (np.abs(CR).max(axis=(1, 2)) + np.abs(MRd).max(axis=(1, 2)))
    Y = np.asarray(arm.regressor.map(N)(a, b, qd, q)).reshape(2, N, 5).transpose(1, 0, 2)
    lhs = np.einsum("nij,nj->ni", MR, a.T) + np.einsum("nij,nj->ni", CR, b.T) + GR
    yp = Y @ psi
    p3 = np.abs(yp - lhs).max(axis=1) / np.maximum(np.abs(lhs).max(axis=1), 1e-12)
    return {"samples": N, "symmetry": float(sym.max()), "min_eigenvalue": float(lam_min.min()),
            "skew": float(np.max(np.abs(quad) / scale2)), "regressor": float(p3.max())}


def _p1(ctx) -> Check:
    e = ctx.properties
    return Check(min(1e-9 - e["symmetry"], e["min_eigenvalue"]),
                 f"{e['samples']} states: max |M_R - M_R'| / |M_R| = {e['symmetry']:.2e} (tolerance 1e-9), "
                 f"min eigenvalue {e['min_eigenvalue']:.4g} kg (> 0)", e)


def _p2(ctx) -> Check:
    e = ctx.properties
    return Check(1e-9 - e["skew"], f"{e['samples']} states: max |rho'(2C_R - dM_R/dt) rho| / (|rho|^2 scale) = "
                 f"{e['skew']:.2e} (tolerance 1e-9; dM_R/dt by differentiation along q')", e)


def _p3(ctx) -> Check:
    e = ctx.properties
    return Check(1e-9 - e["regressor"], f"{e['samples']} states: max |Y Psi - (M_R a + C_R b + G_R)| / |.| = "
                 f"{e['regressor']:.2e} (tolerance 1e-9)", e)


CLAIMS = [
    Claim("ch3.property1", "Property 1", "M_R is symmetric positive definite", "1e-9", _p1, kind="consistency"),
    Claim("ch3.property2", "Property 2, (3.4)", "2C_R - M_R' is skew-symmetric", "1e-9", _p2, kind="consistency"),
    Claim("ch3.property3", "Property 3, (3.5)", "M_R a + C_R b + G_R = Y(a, b, q', q) Psi", "1e-9", _p3,
          kind="consistency"),
]
