"""Properties 5-6 (section 4.1.2) and the Kanayama error dynamics (4.22), checked on sampled
states of the symbolic robot (vectorised maps, one call each)."""

from __future__ import annotations

import numpy as np

from ricl.ocp.unicycle import Unicycle
from ricl.verify.claims import Check, Claim

SAMPLES = 2000


def evaluate(robot: Unicycle, n: int = SAMPLES, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    p, z = rng.uniform(-np.pi, np.pi, (3, n)), rng.uniform(-1, 1, (2, n))
    p_r, z_r = rng.uniform(-np.pi, np.pi, (3, n)), rng.uniform(-1, 1, (2, n))
    M1, C1, _, _, _, M1d = (np.asarray(v).reshape(2, n, 2).transpose(1, 0, 2) if np.asarray(v).shape[1] == 2 * n
                            else np.asarray(v) for v in robot.reduced.map(n)(p, z))
    sym = float(np.max(np.abs(M1 - M1.transpose(0, 2, 1))) / np.abs(M1).max())
    lam = float(np.linalg.eigvalsh(M1)[:, 0].min())
    S = M1d - 2 * C1
    skew = float(np.max(np.abs(S + S.transpose(0, 2, 1))) / max(np.abs(M1d).max() + np.abs(C1).max(), 1e-300))
    _, ed, ed2 = (np.asarray(v) for v in robot.kanayama.map(n)(p_r, p, z_r, z))
    err = float(np.max(np.abs(ed - ed2)) / np.abs(ed).max())
    # Property 4 on the sampled box |v|, |omega| <= 1: sup |M|, |C| against |p'|, sup |G| + |F|
    pd = np.asarray(robot.kinematics.map(n)(p, z))
    M, C, G, F = (np.asarray(v) for v in robot.model.map(n)(p, pd)[:4])
    nM = np.linalg.norm(M.reshape(3, n, 3).transpose(1, 0, 2), ord=2, axis=(1, 2))
    nC = np.linalg.norm(C.reshape(3, n, 3).transpose(1, 0, 2), ord=2, axis=(1, 2))
    nGF = np.linalg.norm(G, axis=0) + np.linalg.norm(F, axis=0)
    speed = np.linalg.norm(pd, axis=0)
    return {"samples": n, "symmetry": sym, "min_eigenvalue": lam, "skew": skew, "kanayama": err,
            "psi1": float(nM.max()), "psi_C": float(np.max(nC / (1 + speed))), "psi4": float(nGF.max()),
            "GF_growth": float(np.polyfit(speed, nGF, 1)[0])}


def _p4(ctx) -> Check:
    e = ctx.properties
    growth = e["GF_growth"] if e["GF_growth"] > 1e-12 else 0.0
    note = (f"; but |G| + |F| grows with speed at {growth:.3g} per m/s (viscous friction): no psi4 bounds it for "
            "all p', as Property 4 states (it holds on the bounded velocities the limits enforce)") if growth else ""
    c_bound = "C = 0" if e["psi_C"] == 0 else f"|C| <= {e['psi_C']:.3g} (1 + |p'|)"
    return Check(0.0 - growth, f"{e['samples']} states with |v|, |omega| <= 1: |M| <= {e['psi1']:.4g}, "
                 f"{c_bound}, |G| + |F| <= {e['psi4']:.4g}{note}", e)      # 0.0 - 0.0: a margin of +0, not -0


def _p5(ctx) -> Check:
    e = ctx.properties
    return Check(min(1e-12 - e["symmetry"], e["min_eigenvalue"]), f"{e['samples']} states: max |M_1 - M_1'| / |M_1| "
                 f"= {e['symmetry']:.1e}, min eigenvalue {e['min_eigenvalue']:.4g} (> 0)", e)


def _p6(ctx) -> Check:
    e = ctx.properties
    return Check(1e-12 - e["skew"], f"{e['samples']} states: max |S + S'| for S = dM_1/dt - 2 C_1, relative = "
                 f"{e['skew']:.1e} (tolerance 1e-12; dM_1/dt by differentiation along p' = H z)", e)


def _k(ctx) -> Check:
    e = ctx.properties
    return Check(1e-12 - e["kanayama"], f"{e['samples']} states: d/dt of (4.21) by differentiation vs (4.22): max "
                 f"relative difference {e['kanayama']:.1e} (tolerance 1e-12)", e)


CLAIMS = [
    Claim("ch4.property4", "Property 4", "M, C, G + F are bounded (psi_1..psi_4 exist)", "on the sampled box", _p4,
          kind="consistency"),
    Claim("ch4.property5", "Property 5, (4.9)", "M_1 = H'MH is symmetric positive definite", "1e-12", _p5,
          kind="consistency"),
    Claim("ch4.property6", "Property 6, (4.9)", "dM_1/dt - 2 C_1 is skew-symmetric", "1e-12", _p6, kind="consistency"),
    Claim("ch4.kanayama-dynamics", "(4.21)-(4.22)", "the derivative of the Kanayama error is (4.22)", "1e-12", _k,
          kind="consistency"),
]
