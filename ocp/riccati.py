r"""Continuous-time algebraic Riccati equation: the LQR ground truth of (2.21)-(2.22).

.. math:: P A + A^T P - P B R^{-1} B^T P + Q = 0,\qquad K = R^{-1} B^T P

SLICOT's Schur method (``slycot.sb02md``) gives P when slycot is installed, scipy's
``solve_continuous_are`` otherwise.  Three certificates follow, each computed without the CARE
solver: the residual of (2.22) relative to ``max(||Q||, ||A^T P||)``; A - B K Hurwitz (which makes P
the stabilising solution, the unique one); and one Kleinman (Newton) step from K, the Lyapunov
solution of the closed loop (2.12 with the model), whose distance from P estimates P's forward
error.  python-control's ``care`` can be asked for as a further opinion.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import dense, validate
from .errors import InputError, NumericalError


@dataclass
class CareSolution:
    """Result of :func:`solve_care`.

    Attributes
    ----------
    P : (p, p) ndarray
        The stabilising solution of (2.22) (cost units per squared state unit).
    K : (q, p) ndarray
        The gain R^-1 B' P, u = -K xi.
    residual : float
        Relative Frobenius residual of (2.22) (dimensionless).
    eigenvalues : (p,) ndarray
        Eigenvalues of A - B K [1/s].
    crosscheck : dict
        {method: relative difference of its P from the solver's} (dimensionless).
    solver : {"slycot", "scipy"}
        The solver that gave P.
    """

    P: np.ndarray
    K: np.ndarray
    residual: float
    eigenvalues: np.ndarray
    crosscheck: dict = field(default_factory=dict)
    solver: str = "scipy"

    def __iter__(self):
        """``K, S, E = solve_care(...)`` as ``control.lqr`` returns them: gain, Riccati solution, closed-loop
        eigenvalues."""
        return iter((self.K, self.P, self.eigenvalues))

    def __len__(self) -> int:
        return 3

    def __getitem__(self, i):
        """``result[0]`` is K, ``[1]`` S (= P), ``[2]`` E, as in ``control.lqr``'s tuple (slices too)."""
        return (self.K, self.P, self.eigenvalues)[i]


#: the most states (and inputs) :func:`check_problem` takes (the command line's own limit is smaller)
MAX_STATES = 2000


def check_problem(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Shared validation: finite, conforming shapes, Q symmetric PSD, R symmetric PD.

    Parameters
    ----------
    A : (p, p) array_like
        State matrix.
    B : (p, q) array_like
        Input matrix.
    Q : (p, p) array_like
        State weight, symmetric PSD.
    R : (q, q) array_like
        Input weight, symmetric PD.
    """
    fast = _checked_at_once(A, B, Q, R)
    if fast is not None:
        return fast
    A = validate.square("A", A)
    p = A.shape[0]
    if not 0 < p <= MAX_STATES:
        raise InputError("A", f"{p} states; between 1 and {MAX_STATES} (a limit on the solve's size: the CARE, its "
                              "certificates and the stabilisability test each cost O(n^3))")
    B = validate.matrix("B", B, (p, None))
    q = B.shape[1]
    if not 0 < q <= MAX_STATES:
        raise InputError("B", f"{q} inputs (columns); between 1 and {MAX_STATES}")
    Q = validate.positive_semidefinite("Q", validate.square("Q", Q, p))
    R = validate.positive_definite("R", validate.square("R", R, q))
    return A, B, Q, R


def _checked_at_once(A, B, Q, R) -> tuple | None:
    """:func:`check_problem`'s tests, where they plainly pass, in one pass: float64 matrices of conforming shapes
    (at most 64 states), every entry finite and within :data:`validate.MAGNITUDE`, Q and R exactly symmetric, Q
    with a Cholesky factor (then its least eigenvalue is at least -c n eps ||Q||, within the semidefinite test's
    -1e-12 max(1, ||Q||)) and R - 2e-12 max(1, ||R||_F) I with one (then R's least eigenvalue exceeds the
    definite test's 1e-12 max(1, ||R||)).  Copies of the four, or None where any test is in doubt: the tests one
    by one then decide, and say which input fails."""
    mats = (A, B, Q, R)
    if not all(type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 2 for a in mats):
        return None
    p, q = B.shape
    if not (A.shape == Q.shape == (p, p) and R.shape == (q, q) and 0 < p <= 64 and q > 0):
        return None
    if not max(map(validate._largest, mats)) <= validate.MAGNITUDE:   # NaN fails it too
        return None
    if validate._largest(Q - Q.T) or validate._largest(R - R.T):
        return None
    shift = 2e-12 * max(1.0, dense.frobenius(R))
    if not (dense.positive_definite(Q) and dense.positive_definite(R - shift * np.eye(q))):
        return None
    return A.copy(), B.copy(), Q.copy(), R.copy()


def uncontrollable_unstable_modes(A, B, tol: float = 1e-8, modes=None) -> list[complex]:
    """PBH test: eigenvalues with Re >= 0 where rank [A - lam I, B] < p (not stabilisable).

    ``modes``: the eigenvalues of A when the caller has them already.  A real A has the rank of
    [A - lam I, B] at conj(lam) too, so each complex pair is tested once and reported in full.

    Parameters
    ----------
    A : (p, p) ndarray
        State matrix.
    B : (p, q) ndarray
        Input matrix.
    tol : float, optional
        Relative singular-value threshold of the rank test.
    modes : (p,) ndarray, optional
        The eigenvalues of A [1/s], when already computed.
    """
    p = A.shape[0]
    out, tested = [], []   # a repeated eigenvalue (A = I) is one rank test, its verdict given to each copy
    for mu in dense.eigenvalues(A) if modes is None else modes:
        if mu.real < -tol or mu.imag < 0:
            continue
        same = next((t for t in tested if abs(t[0] - mu) <= tol * max(1.0, abs(mu))), None)
        if same is None:
            s = dense.singular_values(np.hstack([A - (mu if mu.imag else mu.real) * np.eye(p), B]))
            same = (mu, bool(s[p - 1] <= tol * max(1.0, s[0])))
            tested.append(same)
        if same[1]:
            out += [complex(mu)] + ([complex(np.conj(mu))] if mu.imag > 0 else [])
    return out


def unobservable_unstable_modes(A, Q, tol: float = 1e-8, modes=None) -> list[complex]:
    """PBH test on (Q, A): eigenvalues with Re >= 0 not seen by the cost (not detectable).

    Parameters
    ----------
    A : (p, p) ndarray
        State matrix.
    Q : (p, p) ndarray
        State weight (the cost's "output" matrix).
    tol : float, optional
        Relative singular-value threshold of the rank test.
    modes : (p,) ndarray, optional
        The eigenvalues of A [1/s], when already computed.
    """
    return uncontrollable_unstable_modes(A.T, Q, tol, modes)


def kleinman(A, B, Q, R, K0, *, tol: float = 1e-12, max_iter: int = 50):
    """Model-based policy iteration (Kleinman 1968) from a stabilising K0.

    Returns the lists ``P_k`` (P_k solves the Lyapunov equation of K_k) and ``K_k``
    (K_0 = K0, K_{k+1} = R^{-1} B^T P_k).  Used as the independent reference for ADP.

    Parameters
    ----------
    A, B, Q, R : ndarray
        The problem of (2.22), as for :func:`solve_care`.
    K0 : (q, p) ndarray
        A stabilising initial gain (A - B K0 Hurwitz).
    tol : float, optional
        Stop when the relative change of P_k is below ``tol``.
    max_iter : int, optional
        Most iterations.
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
    """Relative Frobenius residual of (2.22).

    Parameters
    ----------
    A, B, Q, R : ndarray
        The problem of (2.22).
    P : (p, p) ndarray
        A candidate solution.
    """
    res = P @ A + A.T @ P - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    scale = max(np.linalg.norm(Q), np.linalg.norm(A.T @ P), 1e-300)
    return float(np.linalg.norm(res) / scale)


def _symmetric_residual(A, Q, R, P, K) -> float:
    """:func:`riccati_residual` of a symmetric P with K = R^-1 B^T P given: P B R^-1 B^T P = K^T R K, and
    A^T P = (P A)^T."""
    PA = P @ A
    res = PA + PA.T - K.T @ (R @ K) + Q
    return dense.frobenius(res) / max(dense.frobenius(Q), dense.frobenius(PA), 1e-300)


def solve_problem(problem, **options) -> CareSolution:
    """:func:`solve_care` of a problem's A, B, Q, R (an interaction problem of chapter 2 or a
    :class:`ricl.ocp.lti.LinearPlant`); a non-stabilisable (A, B) is refused naming the inputs it comes from
    (the problem's ``plant_fields``: reference.U, the environment, system.A and system.B).

    Parameters
    ----------
    problem : object
        With ``A``, ``B``, ``Q``, ``R`` and ``plant_fields(modes)``.
    **options
        Passed on to :func:`solve_care` (e.g. ``crosscheck``).
    """
    try:
        return solve_care(problem.A, problem.B, problem.Q, problem.R, **options)
    except InputError as exc:
        if exc.field != "A, B":
            raise
        raise InputError(problem.plant_fields(uncontrollable_unstable_modes(problem.A, problem.B)),
                         exc.message) from None


def solve_care(*args, crosscheck: tuple[str, ...] = ("kleinman",)) -> CareSolution:
    """Solve (2.22) for the stabilising P; refuse problems without one.

    Called as ``solve_care(A, B, Q, R)`` (numpy arrays) or, as ``control.lqr`` is,
    ``solve_care(sys, Q, R)`` with a python-control ``StateSpace`` or ``TransferFunction`` (converted;
    Q, R scalars stand for that multiple of I).

    Parameters
    ----------
    A : (p, p) state matrix [1/s].
    B : (p, q) input matrix [state units per input unit per s].
    Q : (p, p) symmetric PSD state weight of the cost int x'Qx + u'Ru dt [cost per state unit^2].
    R : (q, q) symmetric PD input weight [cost per input unit^2].
    crosscheck : certificates beyond the residual: ``"kleinman"`` (one Newton step from K, the default)
        and ``"control"`` (python-control's CARE).

    Returns
    -------
    :class:`CareSolution` : P, K (u = -K x), the residual, the eigenvalues of A - B K, the cross-checks and
        the solver; it unpacks as ``K, S, E`` (gain, P, closed-loop eigenvalues) as ``control.lqr``'s does.

    Raises :class:`InputError` for bad shapes/weights, a non-stabilisable (A, B) or a
    non-detectable (Q, A); :class:`NumericalError` if A - B K is not Hurwitz, if a cross-check
    differs or the residual exceeds 1e-8.  ``crosscheck`` may contain ``"kleinman"`` (one Newton
    step from K) and ``"control"``.
    """
    A, B, Q, R = _arguments(args)
    A, B, Q, R = check_problem(A, B, Q, R)
    modes = None if _observable(A, Q) else dense.eigenvalues(A)   # A's modes: for the PBH tests, when they run
    bad = [] if modes is None else unobservable_unstable_modes(A, Q, _PBH_TOL, modes=modes)
    if bad:
        _stabilisable(A, B, modes)   # the first of the two refusals when both hold
        raise InputError(
            "Q", f"(Q, A) not detectable: mode(s) {_modes(bad)} with Re >= 0 have no cost; "
            "add weight on them",
        )
    solvers = ("slycot", "scipy") if _slycot() is not None else ("scipy",)
    for solver in solvers:   # SLICOT is faster but does not balance: a badly scaled problem falls to scipy
        try:
            P = _care(solver, A, B, Q, R)
        except NumericalError:
            if solver == solvers[-1]:
                _stabilisable(A, B, modes)
                raise
            continue   # SLICOT refused it (e.g. its Schur form failed): scipy's balanced method next
        sol = _certified(A, B, Q, R, P, solver, crosscheck)
        worst = max([sol.residual, *sol.crosscheck.values()])
        if worst <= 1e-8:
            # a K with A - B K Hurwitz proves (A, B) stabilisable; the PBH test runs where that proof does not
            # reach the test's own margin (a closed-loop mode with Re >= -1e-8, which the test calls unstable)
            if not all(v < -_PBH_TOL for v in sol.eigenvalues.real.tolist()):
                _stabilisable(A, B, modes)
            return sol
    _stabilisable(A, B, modes)
    if not np.all(sol.eigenvalues.real < 0):
        raise NumericalError(f"CARE solver ({solver}) returned a P whose loop A - B K is not Hurwitz (max Re "
                             f"{sol.eigenvalues.real.max():.3g}): not the stabilising solution")
    lam = np.abs(np.linalg.eigvals(A))
    span = float(lam.max() / max(lam[lam > 0].min(), 1e-300)) if np.any(lam > 0) else float("nan")
    raise NumericalError(f"CARE solution not trustworthy: residual/cross-check difference {worst:.3g} (tolerance "
                         f"1e-8); the problem is badly scaled: |eig(A)| spans a factor {span:.3g} and cond(P) = "
                         f"{np.linalg.cond(sol.P):.3g}; rescale its states or inputs (e.g. other units)")


def _modes(modes: list[complex], shown: int = 8) -> str:
    """Modes as a message lists them: rounded to 6 digits, a repeated one once with its count."""
    values, counts = np.unique(np.round(np.asarray(modes), 6), return_counts=True)
    text = [f"{v.real:g}" if v.imag == 0 else f"{complex(v):g}" for v in values[:shown]]
    text = [t if c == 1 else f"{t} ({c} times)" for t, c in zip(text, counts, strict=False)]
    return "[" + ", ".join(text) + (f", and {len(values) - shown} more" if len(values) > shown else "") + "]"


def _stabilisable(A, B, modes) -> None:
    """Refuse a non-stabilisable (A, B) (the PBH test, :func:`uncontrollable_unstable_modes`) by ``A, B``."""
    bad = uncontrollable_unstable_modes(A, B, _PBH_TOL, modes=modes)
    if bad:
        raise InputError(
            "A, B", f"not stabilisable: mode(s) {_modes(bad)} with Re >= 0 are not "
            "affected by the input",
        )


#: the PBH tests' margin: a mode with Re >= -_PBH_TOL counts as unstable
_PBH_TOL = 1e-8


def _observable(A, Q) -> bool:
    """Whether Q alone proves (Q, A) observable for the PBH test: every singular value of [A - mu I; Q] is at least
    lambda_min(Q), and the largest at most 2 ||A||_F + ||Q||_F for an eigenvalue mu of A, so a lambda_min(Q) above
    the test's threshold on that bound (Q - threshold I has a Cholesky factor) leaves the test no mode to find, and
    its SVDs, one per unstable mode, are skipped."""
    floor = _PBH_TOL * max(1.0, 2.0 * dense.frobenius(A) + dense.frobenius(Q))
    shifted = Q.copy()
    shifted.flat[::Q.shape[0] + 1] -= floor   # Q - floor I
    return dense.positive_definite(shifted)


def _certified(A, B, Q, R, P, solver: str, crosscheck: tuple[str, ...]) -> CareSolution:
    """P with its certificates: residual, closed-loop eigenvalues (inf residual unless Hurwitz), cross-checks."""
    P = 0.5 * (P + P.T)
    K = dense.solve_positive_definite(R, B.T @ P)
    Ak = A - B @ K
    eig = dense.eigenvalues(Ak)
    sol = CareSolution(P, K, _symmetric_residual(A, Q, R, P, K), eig, solver=solver)
    if not all(v < 0 for v in eig.real.tolist()):   # (NaN fails it)
        sol.residual = float("inf")   # a solution of (2.22), but not the stabilising one
        return sol
    scale = max(dense.frobenius(P), 1e-300)
    if "kleinman" in crosscheck:
        P1 = _lyapunov(Ak, -(Q + K.T @ R @ K))
        sol.crosscheck["kleinman"] = dense.frobenius(0.5 * (P1 + P1.T) - P) / scale
    if "control" in crosscheck:
        import control

        Pc, _, _ = control.care(A, B, Q, R)
        sol.crosscheck["control"] = dense.frobenius(np.asarray(Pc) - P) / scale
    return sol


def _arguments(args: tuple) -> tuple:
    """(A, B, Q, R) of ``solve_care``'s two call forms."""
    if len(args) == 4 and type(args[0]) is np.ndarray:   # the common form: nothing to convert
        return args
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


@functools.cache
def _slycot():
    """The slycot module, or None when it is not installed (looked up once)."""
    try:
        import slycot
    except ImportError:
        return None
    return slycot


def _care(solver: str, A, B, Q, R) -> np.ndarray:
    """P of (2.22) from SLICOT's SB02MD (``solver="slycot"``) or scipy's balanced Schur method."""
    try:
        if solver == "slycot":
            G = B @ dense.solve_positive_definite(R, B.T)
            return _slycot().sb02md(A.shape[0], A.copy(), 0.5 * (G + G.T), Q.copy(), "C")[0]
        from scipy.linalg import solve_continuous_are

        return solve_continuous_are(A, B, Q, R)
    except Exception as exc:   # slycot raises its own SlycotArithmeticError; scipy LinAlgError/ValueError
        raise NumericalError(f"CARE solver failed: {exc}") from None


def _lyapunov(Ak, C) -> np.ndarray:
    """X with Ak^T X + X Ak = C (Bartels-Stewart: SLICOT SB03MD, else scipy)."""
    slycot = _slycot()
    if slycot is not None:
        try:
            _, _, X, scale, *_ = slycot.sb03md57(Ak.copy(), C=C.copy(), dico="C", job="X", trana="N")
            return X if scale == 1.0 else X / scale
        except Exception:   # slycot's own errors (an ill-conditioned Ak): scipy's Bartels-Stewart instead
            pass
    import warnings

    from scipy.linalg import solve_continuous_lyapunov

    with warnings.catch_warnings():   # near-singular Ak: scipy perturbs and warns; the cross-check's difference says it
        warnings.simplefilter("ignore", RuntimeWarning)
        return solve_continuous_lyapunov(Ak.T, C)
