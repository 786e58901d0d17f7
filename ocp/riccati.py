r"""Continuous-time algebraic Riccati equation: the LQR ground truth of (2.21)-(2.22).

.. math:: P A + A^T P - P B R^{-1} B^T P + Q = 0,\qquad K = R^{-1} B^T P

scipy's ``solve_continuous_are`` gives P; a Kleinman (model-based policy) iteration from an
independent stabilising gain cross-checks it, and python-control's ``care`` can be asked for as
a third opinion.  The residual is reported relative to ``max(||Q||, ||A^T P||)``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from . import validate
from .errors import InputError, NumericalError


@dataclass
class CareSolution:
    """Result of :func:`solve_care`.

    Attributes
    ----------
    P : (p, p) stabilising solution.  K : (q, p) gain, u = -K xi.
    residual : relative Frobenius residual of (2.22).
    eigenvalues : eigenvalues of A - B K.
    crosscheck : {method: relative difference of P from scipy's}.
    """

    P: np.ndarray
    K: np.ndarray
    residual: float
    eigenvalues: np.ndarray
    crosscheck: dict = field(default_factory=dict)

    def __iter__(self):
        """``K, S, E = solve_care(...)`` as ``control.lqr`` returns them: gain, Riccati solution, closed-loop
        eigenvalues."""
        return iter((self.K, self.P, self.eigenvalues))


def check_problem(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Shared validation: finite, conforming shapes, Q symmetric PSD, R symmetric PD."""
    A = validate.square("A", A)
    p = A.shape[0]
    B = validate.matrix("B", B, (p, None))
    q = B.shape[1]
    Q = validate.positive_semidefinite("Q", validate.square("Q", Q, p))
    R = validate.positive_definite("R", validate.square("R", R, q))
    return A, B, Q, R


def uncontrollable_unstable_modes(A, B, tol: float = 1e-8) -> list[complex]:
    """PBH test: eigenvalues with Re >= 0 where rank [A - lam I, B] < p (not stabilisable)."""
    p = A.shape[0]
    out = []
    for mu in np.linalg.eigvals(A):
        if mu.real < -tol:
            continue
        s = np.linalg.svd(np.hstack([A - mu * np.eye(p), B]), compute_uv=False)
        if s[p - 1] <= tol * max(1.0, s[0]):
            out.append(complex(mu))
    return out


def unobservable_unstable_modes(A, Q, tol: float = 1e-8) -> list[complex]:
    """PBH test on (Q, A): eigenvalues with Re >= 0 not seen by the cost (not detectable)."""
    return uncontrollable_unstable_modes(A.T, Q, tol)


def kleinman(A, B, Q, R, K0, *, tol: float = 1e-12, max_iter: int = 50):
    """Model-based policy iteration (Kleinman 1968) from a stabilising K0.

    Returns the lists ``P_k`` (P_k solves the Lyapunov equation of K_k) and ``K_k``
    (K_0 = K0, K_{k+1} = R^{-1} B^T P_k).  Used as the independent reference for ADP.
    """
    from scipy.linalg import solve_continuous_lyapunov

    A, B, Q, R = check_problem(A, B, Q, R)
    K = validate.matrix("K0", K0, (B.shape[1], A.shape[0]))
    Ps, Ks = [], [K]
    for k in range(max_iter):
        Ak = A - B @ K
        worst = float(np.max(np.linalg.eigvals(Ak).real))
        if worst >= 0 and k == 0:
            raise InputError("K0", "is not stabilising: A - B K0 has an eigenvalue with Re >= 0")
        if worst >= 0:   # impossible in exact arithmetic (each K_k stabilises): the Lyapunov solves lost it
            raise NumericalError(f"Kleinman iterate K_{k} is not stabilising (max Re = {worst:.3g}): the Lyapunov "
                                 "equations of this problem are too ill-conditioned for the iteration")
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)   # LAPACK perturbed the problem to solve it
            try:
                P = solve_continuous_lyapunov(Ak.T, -(Q + K.T @ R @ K))
            except RuntimeWarning:
                raise NumericalError(f"the Lyapunov equation of K_{k} is singular to working precision: two "
                                     "eigenvalues of A - B K_k sum to ~0 (a stiff, barely damped loop)") from None
        P = 0.5 * (P + P.T)
        K = np.linalg.solve(R, B.T @ P)
        Ps.append(P)
        Ks.append(K)
        if len(Ps) > 1 and np.linalg.norm(Ps[-1] - Ps[-2]) <= tol * max(1.0, np.linalg.norm(P)):
            break
    return Ps, Ks


def riccati_residual(A, B, Q, R, P) -> float:
    """Relative Frobenius residual of (2.22)."""
    res = P @ A + A.T @ P - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    scale = max(np.linalg.norm(Q), np.linalg.norm(A.T @ P), 1e-300)
    return float(np.linalg.norm(res) / scale)


def solve_care(*args, crosscheck: tuple[str, ...] = ("kleinman",)) -> CareSolution:
    """Solve (2.22) for the stabilising P; refuse problems without one.

    Called as ``solve_care(A, B, Q, R)`` (numpy arrays) or, as ``control.lqr`` is,
    ``solve_care(sys, Q, R)`` with a python-control ``StateSpace`` or ``TransferFunction`` (converted;
    Q, R scalars stand for that multiple of I).  The result unpacks as ``K, S, E`` (gain, P, closed-loop
    eigenvalues) and carries the residual and the cross-checks.

    Raises :class:`InputError` for bad shapes/weights, a non-stabilisable (A, B) or a
    non-detectable (Q, A); :class:`NumericalError` if the solvers disagree or the residual
    exceeds 1e-8.  ``crosscheck`` may contain ``"kleinman"`` and ``"control"``.
    """
    from scipy.linalg import solve_continuous_are

    A, B, Q, R = _arguments(args)
    A, B, Q, R = check_problem(A, B, Q, R)
    bad = uncontrollable_unstable_modes(A, B)
    if bad:
        raise InputError(
            "A, B", f"not stabilisable: mode(s) {np.round(bad, 6).tolist()} with Re >= 0 are not "
            "affected by the input (in ricl's interaction problems: a reference generator U that is "
            "not Hurwitz)",
        )
    bad = unobservable_unstable_modes(A, Q)
    if bad:
        raise InputError(
            "Q", f"(Q, A) not detectable: mode(s) {np.round(bad, 6).tolist()} with Re >= 0 have no cost; "
            "add weight on them",
        )
    try:
        P = solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NumericalError(f"CARE solver failed: {exc}") from None
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R, B.T @ P)
    eig = np.linalg.eigvals(A - B @ K)
    sol = CareSolution(P, K, riccati_residual(A, B, Q, R, P), eig)
    scale = max(np.linalg.norm(P), 1e-300)
    if "kleinman" in crosscheck:
        K0 = _independent_stabilising_gain(A, B, Q, R)
        Ps, _ = kleinman(A, B, Q, R, K0)
        sol.crosscheck["kleinman"] = float(np.linalg.norm(Ps[-1] - P) / scale)
    if "control" in crosscheck:
        import control

        Pc, _, _ = control.care(A, B, Q, R)
        sol.crosscheck["control"] = float(np.linalg.norm(np.asarray(Pc) - P) / scale)
    worst = max([sol.residual, *sol.crosscheck.values()])
    if worst > 1e-8:
        lam = np.abs(np.linalg.eigvals(A))
        span = float(lam.max() / max(lam[lam > 0].min(), 1e-300)) if np.any(lam > 0) else float("nan")
        raise NumericalError(f"CARE solution not trustworthy: residual/cross-check difference {worst:.3g} (tolerance "
                             f"1e-8); the problem is badly scaled: |eig(A)| spans a factor {span:.3g} and cond(P) = "
                             f"{np.linalg.cond(P):.3g}; rescale its states or inputs (e.g. other units)")
    return sol


def _arguments(args: tuple) -> tuple:
    """(A, B, Q, R) of ``solve_care``'s two call forms."""
    from .lti import is_control_system, matrices, weight

    if args and is_control_system(args[0]):
        if len(args) != 3:
            raise InputError("sys", f"solve_care(sys, Q, R) takes a system and two weights; got {len(args)} arguments")
        A, B, _, _ = matrices(args[0])
        return A, B, weight("Q", args[1], A.shape[0]), weight("R", args[2], B.shape[1])
    if len(args) != 4:
        raise InputError("A", f"solve_care(A, B, Q, R) takes four matrices (or a python-control system and Q, R); "
                         f"got {len(args)} arguments")
    return args


def _independent_stabilising_gain(A, B, Q, R) -> np.ndarray:
    """A stabilising gain that does not come from the Riccati solution being checked.

    The LQR gain of a different problem, (A, B, 10 (1 + ||Q||) I, R), whose stabilising solution
    exists whenever (A, B) is stabilisable.  Even when A is Hurwitz and zero would do, this gain
    damps the loop, which keeps Kleinman's Lyapunov equations well conditioned: for a stiff,
    lightly damped environment (M = 0.01, C = 0.01, G = 1e6) K0 = 0 leaves modes at -0.5 +- 1e4 j,
    and the iterate K_1 already fails to stabilise; from this gain the iteration agrees with the
    CARE to 1.6e-12.
    """
    from scipy.linalg import solve_continuous_are

    W = solve_continuous_are(A, B, 10.0 * (1.0 + np.linalg.norm(Q)) * np.eye(A.shape[0]), R)
    return np.linalg.solve(R, B.T @ W)
