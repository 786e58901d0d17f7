r"""Control-barrier-function (CBF) safety filter solved with OSQP.

For a control-affine system :math:`\dot x = f(x, t) + g(x, t) u` and barriers
:math:`h_i(x, t, p) \ge 0` (``p``: run-time parameters such as the humans' positions, with known
rate :math:`\dot p`), the filter returns the command closest to a nominal one that keeps every
:math:`h_i` non-negative:

.. math::

    \min_{u, s}\ (u - u_{nom})^\top W (u - u_{nom}) + \rho_s \|s\|^2 + c_s \mathbf 1^\top s
    \quad \text{s.t.}\quad L_g h_i\, u + s_i \ge -L_f h_i - \partial_t h_i - \partial_p h_i \dot p
    - \gamma_i h_i,\quad u_{min} \le u \le u_{max},\quad 0 \le s \le s_{max}.

The Lie derivatives come from differentiating the CasADi expressions once, at construction.
The slack ``s`` is bounded to 0 (a hard QP); only when OSQP reports that QP infeasible is
``s_max`` lifted to +inf and the QP solved again, so that the command is the one of least
violation and the step is flagged ``"relaxed"`` with its slack.  When the nominal command
already satisfies every constraint it is returned unchanged, without a solve (``"inactive"``).
Rows that every command of the box satisfies cannot bind and are left out of the QP.  When W is
constant and the nominal command breaks exactly one constraint, or the QP keeps only one, the
nominal command's projection onto that constraint's half-space in W's metric (joined by the box
faces it crosses) is computed in closed form; if it keeps the box and every other constraint with
non-negative multipliers, it is the QP's solution (its KKT conditions) and no QP is solved.  When
OSQP fails (its iteration limit, an
inaccurate solution), the filter never passes the nominal command on: it returns a command the
constraints certify, such as braking (``"fallback"``), or, if none is found, the candidate of
least violation (``"failed"``).

OSQP is set up once with a fixed sparsity pattern and updated in place (q, the values of A, l,
u) with warm start and solution polishing; each returned command's worst constraint violation
is measured and reported (``violation``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.native import NativeFunction

#: OSQP settings: ADMM to 1e-6, then polishing (an active-set solve) makes the command exact to ~1e-12
OSQP_SETTINGS = {"verbose": False, "polishing": True, "warm_starting": True, "eps_abs": 1e-6, "eps_rel": 1e-6,
                 "eps_prim_inf": 1e-6, "max_iter": 4000, "polish_refine_iter": 3}


#: the outcomes of a filter call (:class:`FilterResult` ``status``), in the order of their codes
STATUS = ("inactive", "solved", "fallback", "relaxed", "failed")


@dataclass(frozen=True)
class FilterResult:
    """One call of the filter.

    Attributes
    ----------
    u : (m,) ndarray
        The returned command, in the nominal command's units.
    status : {"inactive", "solved", "relaxed", "fallback", "failed"}
        ``"inactive"`` (u = u_nom, no solve), ``"solved"``, ``"relaxed"`` (the hard QP was infeasible;
        slack used), ``"fallback"`` (OSQP failed; u is a command in the box that every constraint
        certifies, A u >= b, e.g. braking), ``"failed"`` (OSQP failed and no such command was found;
        u is the candidate of least violation, reported in ``violation``).
    slack : float
        max_i s_i, in the barrier's units (0 unless relaxed; nan when OSQP failed).
    violation : float
        Max over the constraints of the returned command's violation (>= 0, the barrier's units).
    h : (k,) ndarray
        Barrier values at the call's state (any < 0: the state is already outside the safe set, :attr:`inside`).
    time_us : float
        Wall time of the whole call [us].
    iterations : int
        OSQP's iterations (0 without a solve).
    """

    u: np.ndarray
    status: str
    slack: float
    violation: float
    h: np.ndarray
    time_us: float
    iterations: int

    @property
    def inside(self) -> bool:
        """The state is outside the safe set (some barrier h < 0, an earlier relaxed step let it in): the status
        says how the QP went, and a "solved" or "inactive" one only that the command asks the barrier to recover
        at the rate h' >= -gamma h, not that the robot is out."""
        return bool(np.any(np.asarray(self.h) < 0))

    @property
    def active(self) -> bool:
        return self.status != "inactive"


class SafetyFilter:
    r"""CBF-QP filter for :math:`\dot x = f + g u` with barriers ``h`` (see the module docstring).

    Parameters
    ----------
    x, u : casadi.SX column vectors, state (n) and command (m) symbols.
    f, g : casadi.SX, drift (n) and input matrix (n x m) in x (and t, p).
    h : casadi.SX (k), barrier expressions, h >= 0 is safe.
    t, p : casadi.SX or None, time and parameter symbols that f, g, h may depend on.
    p_dot : casadi.SX or None, the known rate of p (same size), for :math:`\partial_p h\, \dot p`.
    gamma : class-K gain(s) [1/s], alpha(h) = gamma h, scalar or (k,).
    u_min, u_max : box on the command (m,).
    W : weight of the command change (m x m SPD), default identity; or a casadi.SX expression in
        x, t, p (a state-dependent metric, e.g. the arm's acceleration metric), updated every call.
    slack_weight : rho_s = c_s of the relaxed QP (large: violation is a last resort).
    native : compile the Lie derivatives to C and call them through ctypes
        (:class:`ricl.ocp.native.NativeFunction`; falls back to CasADi's own call without a compiler).
    zones : number of copies of a one-row barrier ``h`` (scalar) whose parameters ``p`` (and ``p_dot``)
        are one zone's: the filter then has ``zones`` rows and takes the zones' parameters stacked
        (zones x p.numel()); the rows are one zone's rows mapped over the crowd (``Function.map``), so
        their code does not grow with the number of zones.  Needs a constant W.
    through : (y, phi), casadi.SX, with ``zones``: the barrier ``h`` is an expression in y (not x), and
        y = phi(x, t) (e.g. the point the zones guard); y, dphi/dx g and dphi/dx f + dphi/dt are then
        evaluated once per call for all zones, and each zone's L_g h = dh/dy dphi/dx g (the chain rule).

    Rows that every command of the box satisfies (the zone cannot be reached within one step of the
    barrier's rate) are left out of the QP, which is solved over the others only.
    """

    def __init__(self, x, u, f, g, h, *, t=None, p=None, p_dot=None, gamma=1.0, u_min, u_max, W=None,
                 slack_weight: float = 1e6, native: bool = True, zones: int | None = None, through=None):
        zones = None if zones is None else validate.integer("zones", zones, 1)
        if zones is not None and (h.numel() != 1 or isinstance(W, (ca.SX, ca.MX))):
            raise InputError("zones", "replicates a scalar barrier h with a constant W")
        if through is not None and zones is None:
            raise InputError("through", "passes the state to the zones' rows through y = phi(x, t): give zones")
        self.n, self.m, self.k = x.numel(), u.numel(), h.numel() * (zones or 1)
        if g.shape != (self.n, self.m):
            raise InputError("g", f"must be {self.n} x {self.m} (states x commands); got {g.shape}")
        self.u_min = validate.vector("u_min", u_min, self.m)
        self.u_max = validate.vector("u_max", u_max, self.m)
        if np.any(self.u_min >= self.u_max):
            raise InputError("u_min", f"must be below u_max elementwise; got {self.u_min} and {self.u_max}")
        gam = np.broadcast_to(np.asarray(gamma, float), (h.numel(),)).copy()
        if not np.all(np.isfinite(gam)) or np.any(gam <= 0):
            raise InputError("gamma", f"class-K gains must be positive and finite; got {gamma}")
        self.W_varies = isinstance(W, (ca.SX, ca.MX))
        if self.W_varies:
            if W.shape != (self.m, self.m):
                raise InputError("W", f"must be {self.m} x {self.m}; got {W.shape}")
            W_expr, self.W = W, np.eye(self.m)
        else:
            W_expr = None
            self.W = validate.positive_definite("W", validate.square("W", np.eye(self.m) if W is None else W, self.m))
        slack_weight = validate.positive("slack_weight", slack_weight)
        t = ca.SX.sym("t") if t is None else t
        p = ca.SX.zeros(0) if p is None else p
        self.n_p = p.numel()
        pre = None
        if through is None:   # L_f h and L_g h from h's derivative in x
            dh_dx, drift, lift, shared = ca.jacobian(h, x), f, g, ca.vertcat(x, t)
        else:   # h depends on x through y = phi(x, t): dh/dx f = dh/dy (dphi/dx f + dphi/dt), dh/dx g = dh/dy dphi/dx g
            y, phi = through
            J = ca.jacobian(phi, x)
            lift, drift = ca.SX.sym("dphi_g", y.numel(), self.m), ca.SX.sym("dphi_f", y.numel())
            dh_dx, shared = ca.jacobian(h, y), ca.vertcat(y, ca.vec(lift), drift, t)
            # evaluated once per call, before the zones' rows
            pre = ca.Function("cbf_through", [ca.vertcat(x, t)], [ca.vertcat(
                phi, ca.vec(ca.mtimes(J, g)), ca.mtimes(J, f) + ca.jacobian(phi, t), t)], {"cse": True})
        hdot0 = ca.mtimes(dh_dx, drift) + ca.jacobian(h, t)
        if self.n_p:
            p_dot = ca.DM.zeros(self.n_p) if p_dot is None else p_dot
            hdot0 = hdot0 + ca.mtimes(ca.jacobian(h, p), p_dot)
        A = ca.mtimes(dh_dx, lift)                                 # L_g h (k x m)
        b = -hdot0 - ca.DM(gam) * h                                # A u >= b
        arg = ca.vertcat(shared, p)
        # one packed input and output: each CasADi call from Python costs its conversions once
        packed = ca.densify(ca.vertcat(h, ca.vec(A), b, *([ca.vec(W_expr)] if self.W_varies else [])))
        self.rows_function = ca.Function("cbf_rows", [arg], [packed], ["x_t_p"], ["h_A_b_W"])
        # the compiled call of every filter step: the rows and the tests that decide the step, for the command u
        u_t = ca.SX.sym("u", self.m)
        step = ca.Function("cbf_rows_tests", [ca.vertcat(arg, u_t)],
                           [ca.vertcat(packed, _tests(A, b, packed, u_t, self.u_min, self.u_max))],
                           ["x_t_p_u"], ["rows_tests"], {"cse": True})   # a common subexpression once, not per use
        if zones is not None:
            self.n_p = self.n_p * zones
            self.rows_function = _mapped(self.rows_function, shared.numel(), zones, pre=pre)
            step = _mapped(step, shared.numel(), zones, tail=self.m, summed=4, pre=pre)
        self._rows = NativeFunction(step, compile=native)
        self._n_packed = packed.numel() * (zones or 1)   # h, A, b (and W) at the start of the step's output
        self._setup_qp(slack_weight)
        self._W_inv = None if self.W_varies else np.linalg.inv(self.W)
        self._q_W = -2 * self.W   # the QP's linear term is this times u_nom
        self._W_diagonal = not self.W_varies and not np.any(self.W - np.diag(np.diag(self.W)))
        self._box = (self.u_min.tolist(), self.u_max.tolist())
        # one row, two commands, a constant diagonal W (a unicycle with one zone): the inactive test and the
        # closed-form step in scalar arithmetic (:meth:`_scalar_step`)
        self._scalar = self.k == 1 and self.m == 2 and self._W_diagonal
        self._w = tuple(np.diag(self.W).tolist()) if self._W_diagonal else None
        # the closed-form step for one broken row (False: OSQP every time); off by default with a state-dependent W,
        # whose ill-conditioned metric (a redundant arm's) needs OSQP's warm start kept continuous from step to step;
        # a caller whose W stays well conditioned (a non-redundant arm's) turns it on
        self.projection = not self.W_varies
        self._solved = osqp_status("OSQP_SOLVED")
        self._infeasible = (osqp_status("OSQP_PRIMAL_INFEASIBLE"), osqp_status("OSQP_PRIMAL_INFEASIBLE_INACCURATE"))

    # -- QP ------------------------------------------------------------------------------------
    def _setup_qp(self, slack_weight: float) -> None:
        """Two OSQP instances, each set up once: the hard QP in u, and the relaxed QP in (u, s)
        used only after the hard one is found infeasible (a separate instance keeps the large
        slack weight out of the hard QP's conditioning)."""
        import osqp

        self._osqp = osqp
        self._slack_weight = slack_weight
        self._qps: dict[tuple[int, bool], _FixedPatternQP] = {}
        self._hard = self._qp(self.k)

    def _qp(self, k: int, relaxed: bool = False) -> _FixedPatternQP:
        """The QP over ``k`` rows (hard, or relaxed with a slack per row), set up on first use and kept:
        the rows left after the unreachable ones are dropped change in number from call to call."""
        if (k, relaxed) not in self._qps:
            m, w = self.m, self._slack_weight
            if relaxed:
                qp = _FixedPatternQP(self._osqp, 2 * self.W, np.ones((k, m)), k,
                                     np.concatenate([np.zeros(k), self.u_min, np.zeros(k)]),
                                     np.concatenate([np.full(k, np.inf), self.u_max, np.full(k, np.inf)]), q_slack=w)
            else:
                qp = _FixedPatternQP(self._osqp, 2 * self.W, np.ones((k, m)), None,
                                     np.concatenate([np.zeros(k), self.u_min]),
                                     np.concatenate([np.full(k, np.inf), self.u_max]))
            self._qps[(k, relaxed)] = qp
        return self._qps[(k, relaxed)]

    def constraints(self, x, t: float = 0.0, p=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h (k,), A (k x m), b (k,) at (x, t, p): the command is safe when A u >= b."""
        return self._split(self._rows(np.concatenate([x, [t], () if p is None else p, np.zeros(self.m)])))

    def _split(self, out: np.ndarray):
        """h, A, b of the step's packed output (views)."""
        k, m = self.k, self.m
        return out[:k], out[k:k + k * m].reshape((k, m), order="F"), out[k + k * m:k + k * m + k]

    def _rows_W(self, out: np.ndarray) -> np.ndarray:
        """The state-dependent W of the packed output (its entries after h, A, b)."""
        at = self.k * (self.m + 2)
        return out[at:at + self.m * self.m].reshape((self.m, self.m))

    def filter(self, x, u_nom, t: float = 0.0, p=None) -> FilterResult:
        """The safe command closest to ``u_nom`` at state ``x`` (n,), time ``t``, parameters ``p``."""
        t0 = time.perf_counter()
        u_nom = np.asarray(u_nom, float)
        if u_nom.shape != (self.m,) or not np.isfinite(u_nom).all():
            raise InputError("u_nom", f"must be {self.m} finite numbers; got {u_nom}")
        return self._filter(x, u_nom, t, p, t0)

    def _filter(self, x, u_nom: np.ndarray, t: float, p, t0: float) -> FilterResult:
        """:meth:`filter` for a ``u_nom`` already checked (m finite float64 numbers); ``t0``: the call's start."""
        out = self._rows(np.concatenate([x, (t,), () if p is None else p, u_nom]))
        total, n_broken, n_reach, n_dead = out[-4:].tolist()
        if self._scalar:   # the inactive test and the closed form tried in scalar arithmetic: the QP is left
            done = self._scalar_step(out, u_nom, t0)
            if done is not None:
                return done
            h, A, b = self._split(out)
            W = self.W
        else:
            h, A, b = self._split(out)
            if not math.isfinite(total) and not np.isfinite(out[:self._n_packed]).all():   # (an overflowed sum)
                raise InputError("x", "the barrier or its Lie derivatives are not finite here (e.g. at a zone's "
                                      "centre)")
            in_box = all(lo <= v <= hi for lo, v, hi in zip(self._box[0], u_nom.tolist(), self._box[1], strict=True))
            if in_box and n_broken == 0:
                return FilterResult(u_nom.copy(), "inactive", 0.0, 0.0, h, (time.perf_counter() - t0) * 1e6, 0)
            W = self._rows_W(out) if self.W_varies else self.W
        # over the box, row i's a_i u ranges over [low_i, high_i]: a row no command breaks (low_i >= b_i) cannot
        # bind, and the QP is solved over the others; a row no command meets (high_i < b_i) makes the hard QP
        # infeasible, and the relaxed one is solved at once (the counts and low_i from :func:`_tests`)
        n_kept = int(n_reach)
        if not self._scalar and self.projection:
            # the closed form for one row: the one u_nom breaks, or the only one the QP keeps (a u_nom outside the
            # box may break rows no command of the box breaks; the QP over the kept row is then the whole QP)
            one = (A, b) if n_broken <= 1 else self._kept(out, A, b, n_kept) if n_kept <= 1 and not n_dead else None
            if one is not None:
                u = self._projection(*one, one[0] @ u_nom - one[1], u_nom, W)
                if u is not None:   # in the box, KKT for its active set: the solution if it keeps every row
                    worst = float((b - A @ u).max())
                    if worst <= 1e-12 * (1.0 + float(np.abs(b).max())):
                        return FilterResult(u, "solved", 0.0, max(worst, 0.0), h, (time.perf_counter() - t0) * 1e6,
                                            0)
        q = -2 * W @ u_nom if self.W_varies else self._q_W @ u_nom
        Wv = W if self.W_varies else None
        Ar, br = self._kept(out, A, b, n_kept)
        if n_dead:
            status_val, iters, z = self._infeasible[0], 0, None
        else:
            status_val, iters, z = self._qp(n_kept).solve(Ar, br, q, Wv)
        status = "solved"
        if status_val in self._infeasible:
            status_val, it2, z = self._qp(n_kept, relaxed=True).solve(Ar, br, q, Wv)
            status, iters = "relaxed", iters + it2
        zs = None if z is None else z.tolist()
        if status_val != self._solved or not all(map(math.isfinite, zs)):
            u, status = self._fallback(A, b, u_nom, W, z)
            slack = np.nan
            worst = float((b - A @ u).max())
        else:
            # the box exactly (polishing leaves ~1e-12)
            u = np.array([min(max(v, lo), hi) for v, lo, hi in zip(zs[:self.m], *self._box, strict=True)])
            slack = max(max(zs[self.m:]), 0.0) if status == "relaxed" else 0.0
            worst = float((b - A @ u).max())
            # (1 + max |b|) >= 1: the first test settles most calls without computing it
            if status == "solved" and worst > 1e-9 and worst > 1e-9 * (1.0 + float(abs(b).max())):
                u = self._face(A, b, u_nom, W, u)
                worst = float((b - A @ u).max())
        return FilterResult(u, status, slack, max(worst, 0.0), h, (time.perf_counter() - t0) * 1e6, int(iters))

    def _kept(self, out: np.ndarray, A: np.ndarray, b: np.ndarray, n_kept: int) -> tuple[np.ndarray, np.ndarray]:
        """The rows of A u >= b some command of the box breaks (low_i < b_i, low_i from the step's output), the
        ``n_kept`` the QP keeps."""
        if n_kept == self.k:
            return A, b
        k = self.k
        kept = np.flatnonzero(out[out.size - 4 - k:out.size - 4] < b)
        return A[kept], b[kept]

    def _scalar_step(self, out: np.ndarray, u_nom: np.ndarray, t0: float) -> FilterResult | None:
        """:meth:`_filter`'s inactive test and closed-form step for one row h, a = [a0, a1], b of a two-command
        filter with a constant diagonal W, in scalar arithmetic (the same tests as the array path); None when
        the QP must be solved."""
        h, a0, a1, b = out[:4].tolist()
        if not (math.isfinite(h) and math.isfinite(a0) and math.isfinite(a1) and math.isfinite(b)):
            raise InputError("x", "the barrier or its Lie derivatives are not finite here (e.g. at a zone's centre)")
        n0, n1 = u_nom.tolist()
        (l0, l1), (h0, h1) = self._box
        need = b - a0 * n0 - a1 * n1
        in_box = l0 <= n0 <= h0 and l1 <= n1 <= h1
        if in_box and need <= 0:
            return FilterResult(u_nom.copy(), "inactive", 0.0, 0.0, out[:1], (time.perf_counter() - t0) * 1e6, 0)
        if not self.projection:
            return None
        if max(a0 * l0, a0 * h0) + max(a1 * l1, a1 * h1) < b:   # no command of the box meets the row: relaxed
            u = self._relaxed_2d(a0, a1, b, n0, n1)
            if u is None:
                return None
            s = b - a0 * u[0] - a1 * u[1]
            return FilterResult(np.array(u), "relaxed", s, s, out[:1], (time.perf_counter() - t0) * 1e6, 0)
        u = self._projection_2d(a0, a1, b, need, n0, n1)
        if u is None:
            return None
        worst = b - a0 * u[0] - a1 * u[1]
        if worst > 1e-12 * (1.0 + abs(b)):
            return None
        return FilterResult(np.array(u), "solved", 0.0, max(worst, 0.0), out[:1], (time.perf_counter() - t0) * 1e6, 0)

    def _projection(self, A, b, gap, u_nom, W) -> np.ndarray | None:
        """The QP's solution in closed form when u_nom breaks exactly one row i, or none (only the box) with a diagonal
        W: the clip (None otherwise, or when the guess
        below is not the solution).  u_nom projected in W's metric onto row i's half-space, u = u_nom + lam W^-1 a_i
        with lam = (b_i - a_i u_nom) / (a_i W^-1 a_i); if u leaves the box, the box faces it crosses join row i as
        equalities (one KKT solve).  Returned only when it keeps the box with non-negative multipliers; the caller
        keeps it only if it also keeps every row (to 1e-12 relative): then the KKT conditions of the QP hold, and it
        is the QP's solution."""
        broken = np.flatnonzero(gap < 0)
        if broken.size == 0 and self._W_diagonal:   # the box alone: in a diagonal metric its projection is the clip
            return np.clip(u_nom, self.u_min, self.u_max)
        if broken.size != 1:
            return None
        i = int(broken[0])
        if self.m == 2 and self._W_diagonal:
            u = self._projection_2d(float(A[i, 0]), float(A[i, 1]), float(b[i]), float(-gap[i]), *u_nom.tolist())
            return None if u is None else np.array(u)
        a = A[i]
        if self._W_inv is not None:
            Wi_a = self._W_inv @ a
        elif self.m == 2:   # a state-dependent 2 x 2 W, solved in scalars (numpy's solve costs more than the rest)
            (w00, w01), (w10, w11) = W.tolist()
            det = w00 * w11 - w01 * w10
            if not (det > 0 and math.isfinite(det)):   # singular here (an arm at a singular posture): OSQP
                return None
            a0, a1 = a.tolist()
            Wi_a = np.array([w11 * a0 - w01 * a1, w00 * a1 - w10 * a0]) / det
        else:
            try:
                Wi_a = np.linalg.solve(W, a)
            except np.linalg.LinAlgError:   # singular here: OSQP
                return None
        u = u_nom + (-gap[i] / float(a @ Wi_a)) * Wi_a
        lo, hi = u < self.u_min, u > self.u_max
        if lo.any() or hi.any():   # row i and the crossed faces active: [2W, -E'; E, 0] [u; mu] = [2W u_nom; e]
            faces = np.flatnonzero(lo | hi)
            m, r = self.m, faces.size + 1
            E = np.zeros((r, m))
            E[0] = a
            sign = np.where(lo[faces], 1.0, -1.0)   # u_j >= u_min,j  or  -u_j >= -u_max,j
            E[np.arange(1, r), faces] = sign
            e = np.concatenate([[b[i]], np.where(lo[faces], self.u_min[faces], -self.u_max[faces])])
            K = np.zeros((m + r, m + r))
            K[:m, :m], K[:m, m:], K[m:, :m] = 2 * W, -E.T, E
            try:
                sol = np.linalg.solve(K, np.concatenate([2 * W @ u_nom, e]))
            except np.linalg.LinAlgError:
                return None
            u = sol[:m]
            slack = 1e-12 * (1.0 + np.abs(self.u_min) + np.abs(self.u_max))   # the other faces must hold
            if sol[m:].min() < 0 or (u < self.u_min - slack).any() or (u > self.u_max + slack).any():
                return None
            u = np.clip(u, self.u_min, self.u_max)   # the active faces exactly
        return u

    def _projection_2d(self, a0: float, a1: float, b_i: float, need: float, n0: float, n1: float) -> list | None:
        """:meth:`_projection` for two commands and a diagonal W, in scalar arithmetic: the minimiser of
        (u - u_nom)' W (u - u_nom) over the box and a'u >= b_i (``need`` = b_i - a'u_nom), u_nom = [n0, n1], by its
        active set, each candidate kept only when it meets the KKT conditions (then it is the QP's solution): the
        box alone (the clip, the box's minimiser in a diagonal metric) where it keeps the row; the row alone
        (u_nom projected onto it, multiplier need > 0) inside the box; the row with one face, u_j at a bound and
        the other coordinate from a'u = b_i inside its bounds, both multipliers >= 0.  None where none is (the row
        through a corner of the box, or no command meets it): the QP is solved."""
        (w0, w1), (l0, l1), (h0, h1) = self._w, *self._box
        c0, c1 = min(max(n0, l0), h0), min(max(n1, l1), h1)
        if a0 * c0 + a1 * c1 >= b_i:
            return [c0, c1]
        if need > 0:
            lam = need / (a0 * a0 / w0 + a1 * a1 / w1)
            u0, u1 = n0 + lam * a0 / w0, n1 + lam * a1 / w1
            if l0 <= u0 <= h0 and l1 <= u1 <= h1:
                return [u0, u1]
        lo, hi, un, w = (l0, l1), (h0, h1), (n0, n1), (w0, w1)
        for j in (0, 1):
            o = 1 - j
            aj, ao = (a0, a1) if j == 0 else (a1, a0)
            if ao == 0.0:
                continue
            for bound, s in ((lo[j], 1.0), (hi[j], -1.0)):   # u_j >= lo_j, or -u_j >= -hi_j
                uo = (b_i - aj * bound) / ao
                lam_row = 2.0 * w[o] * (uo - un[o]) / ao
                mu = s * (2.0 * w[j] * (bound - un[j]) - lam_row * aj)
                if lam_row >= 0.0 and mu >= 0.0 and lo[o] <= uo <= hi[o]:
                    return [bound, uo] if j == 0 else [uo, bound]
        return None

    def _relaxed_2d(self, a0: float, a1: float, b_i: float, n0: float, n1: float) -> list | None:
        """The relaxed QP's solution for two commands, a diagonal W and one row no command of the box meets, in
        scalar arithmetic.  Its slack is then s = b_i - a'u > 0 wherever u lies, so the QP is min over the box
        of F(u) = (u - u_nom)' W (u - u_nom) + rho (s^2 + s) (the relaxed QP's cost, rho the slack weight), a
        convex quadratic in u with Hessian H = 2 W + 2 rho a a' and gradient H u + g, g = -2 W u_nom - rho (2 b_i
        + 1) a.  The candidates of its active set (the unconstrained minimiser, each face's, each corner), each
        kept only when it is in the box with the gradient pointing out of the faces it lies on (KKT); None where
        rounding leaves none (the QP is solved)."""
        (w0, w1), (l0, l1), (h0, h1) = self._w, *self._box
        rho = self._slack_weight
        H00, H01, H11 = 2.0 * w0 + 2.0 * rho * a0 * a0, 2.0 * rho * a0 * a1, 2.0 * w1 + 2.0 * rho * a1 * a1
        c = rho * (2.0 * b_i + 1.0)
        g0, g1 = -2.0 * w0 * n0 - c * a0, -2.0 * w1 * n1 - c * a1
        tol = 1e-9 * (abs(g0) + abs(g1) + 1.0)

        def kkt(u0: float, u1: float) -> bool:
            d0, d1 = H00 * u0 + H01 * u1 + g0, H01 * u0 + H11 * u1 + g1
            return all(lo <= u <= hi and (d <= tol if u == hi else True) and (d >= -tol if u == lo else True)
                       and (abs(d) <= tol or u in (lo, hi)) for u, d, lo, hi in ((u0, d0, l0, h0), (u1, d1, l1, h1)))

        det = H00 * H11 - H01 * H01
        if det > 0:
            u0, u1 = (-g0 * H11 + g1 * H01) / det, (-g1 * H00 + g0 * H01) / det
            if l0 <= u0 <= h0 and l1 <= u1 <= h1:
                return [u0, u1]
        for u0 in (l0, h0):   # the faces u_0 at a bound, u_1 minimising there
            u1 = min(max(-(g1 + H01 * u0) / H11, l1), h1)
            if kkt(u0, u1):
                return [u0, u1]
        for u1 in (l1, h1):
            u0 = min(max(-(g0 + H01 * u1) / H00, l0), h0)
            if kkt(u0, u1):
                return [u0, u1]
        return None

    def _face(self, A, b, u_nom, W, u) -> np.ndarray:
        """OSQP's solution made exact where its polishing failed (it leaves the ADMM iterate, ~1e-5 off
        the rows when W is ill-conditioned, e.g. a redundant arm's metric): starting from the constraints
        within 1e-5 of binding at u (rows, and the box as rows u >= u_min, -u >= -u_max), the projection of
        u_nom in W's metric onto their face (one KKT solve), dropping the constraint of the most negative
        multiplier or adding the most violated one, at most 2 (k + m) times.  Returned only when it
        satisfies every constraint (to 1e-9) with non-negative multipliers, i.e. it is the QP's solution;
        else OSQP's command is returned as it was."""
        m = self.m
        E_all = np.vstack([A, np.eye(m), -np.eye(m)])
        e_all = np.concatenate([b, self.u_min, -self.u_max])
        scale = 1.0 + float(np.abs(e_all).max())
        tol = 1e-9 * scale
        active = list(np.flatnonzero(E_all @ u - e_all <= 1e-5 * scale))
        for _ in range(2 * E_all.shape[0]):
            E = E_all[active]
            K = np.block([[2 * W, -E.T], [E, np.zeros((len(active),) * 2)]])
            try:
                sol = np.linalg.solve(K, np.concatenate([2 * W @ u_nom, e_all[active]]))
            except np.linalg.LinAlgError:
                return u
            v, lam = sol[:m], sol[m:]
            slack = E_all @ v - e_all
            if lam.size and lam.min() < -tol:
                active.pop(int(np.argmin(lam)))
            elif slack.min() < -tol:
                active.append(int(np.argmin(slack)))
            else:
                return np.clip(v, self.u_min, self.u_max)
        return u

    def _fallback(self, A, b, u_nom, W, z) -> tuple[np.ndarray, str]:
        """When OSQP fails: of a few commands in the box -- braking (the point of the box nearest 0), its
        corners, the clipped nominal, OSQP's last iterate, and u_nom projected (in W's metric) onto
        each constraint alone -- the one closest to u_nom among those every row certifies, A u >= b
        ("fallback"); if none is certified, the one of least violation ("failed")."""
        m = self.m
        lo, hi = self.u_min, self.u_max
        cands = [np.clip(np.zeros(m), lo, hi), np.clip(u_nom, lo, hi)]
        if m <= 4:
            cands += [np.where(np.array(bits), hi, lo) for bits in np.ndindex(*(2,) * m)]
        if z is not None and np.isfinite(z[:m]).all():
            cands.append(np.clip(z[:m], lo, hi))
        Wi_a = np.linalg.solve(W, A.T)                                    # W^-1 a_i, column per row
        need = np.maximum(b - A @ u_nom, 0.0) / np.maximum(np.einsum("ij,ji->i", A, Wi_a), 1e-300)
        cands += list(np.clip(u_nom[None, :] + (need[:, None] * Wi_a.T), lo, hi)[need > 0])
        C = np.array(cands)
        worst = np.max(b[None, :] - C @ A.T, axis=1) if A.size else np.zeros(len(C))
        tol = 1e-9 * (1.0 + float(np.abs(b).max(initial=0.0)))
        safe = worst <= tol
        if safe.any():
            d = C - u_nom
            cost = np.where(safe, np.einsum("ij,jk,ik->i", d, W, d), np.inf)
            return C[int(np.argmin(cost))].copy(), "fallback"
        return C[int(np.argmin(worst))].copy(), "failed"


def _tests(A: ca.SX, b: ca.SX, numbers: ca.SX, u: ca.SX, u_min: np.ndarray, u_max: np.ndarray) -> ca.SX:
    """The tests :meth:`SafetyFilter._filter` reads, for the rows A u >= b (k x m, k) and the command ``u`` (m):
    per row low_i, the least a_i u over the box [u_min, u_max]; then the sum of ``numbers`` (finite only if each
    of them is: a non-finite entry makes it inf or NaN) and three counts: the rows u breaks (a_i u < b_i), the
    rows some command of the box breaks (low_i < b_i: those the QP keeps) and the rows no command of the box
    meets (high_i < b_i, high_i the greatest a_i u over the box: the hard QP is infeasible)."""
    gap = ca.mtimes(A, u) - b
    corners = [(A[:, j] * float(u_min[j]), A[:, j] * float(u_max[j])) for j in range(A.shape[1])]
    low = sum((ca.fmin(lo, hi) for lo, hi in corners[1:]), ca.fmin(*corners[0]))
    high = sum((ca.fmax(lo, hi) for lo, hi in corners[1:]), ca.fmax(*corners[0]))
    return ca.densify(ca.vertcat(low, ca.sum1(numbers), ca.sum1(gap < 0), ca.sum1(low < b), ca.sum1(high < b)))


def _mapped(one: ca.Function, shared: int, zones: int, tail: int = 0, summed: int = 0,
            pre: ca.Function | None = None) -> ca.Function:
    """``one`` zone's packed function (input [s; p_i; v], ``shared`` = len(s), ``tail`` = len(v); one output) for
    ``zones`` zones: mapped over the zones' stacked parameters (input [x; t; p_1 ... p_zones; v], s = [x; t], or
    s = ``pre``([x; t])), each output entry's values over the zones contiguous, except the last ``summed`` entries
    (counts), summed over the zones.  The map passes s and v once (not repeated per zone) and gives each entry
    its own output, so that no input or output is copied into another layout."""
    n_p, n_out = one.size1_in(0) - shared - tail, one.size1_out(0)
    xt, p, v = ca.SX.sym("x_t", shared), ca.SX.sym("p", n_p), ca.SX.sym("v", tail)
    y = one(ca.vertcat(xt, p, v))
    each = ca.Function(one.name() + "_zone", [xt, p, v],
                       [y[i] for i in range(n_out - summed)] + ([y[n_out - summed:]] if summed else []), {"cse": True})
    mapped = each.map(one.name() + "_zones", "serial", zones, [0, 2], [n_out - summed] if summed else [])
    given = shared if pre is None else pre.size1_in(0)
    arg = ca.MX.sym(one.name_in(0), given + zones * n_p + tail)
    s = arg[:given] if pre is None else pre(arg[:given])
    res = mapped(s, ca.reshape(arg[given:given + zones * n_p], n_p, zones), arg[given + zones * n_p:])
    return ca.Function(one.name(), [arg], [ca.vertcat(*(r.T for r in res[:n_out - summed]), *res[n_out - summed:])],
                       one.name_in(), one.name_out())


def osqp_status(name: str) -> int:
    """OSQP's integer code of the status ``name``.

    Parameters
    ----------
    name : str
        A member of ``osqp.SolverStatus`` (e.g. ``"OSQP_SOLVED"``).
    """
    import osqp

    return int(getattr(osqp.SolverStatus, name))


class _FixedPatternQP:
    """min 1/2 z'Pz + q'z s.t. l <= [[A, I_s], [I, 0], [0, I_s]] z <= u with z = [u (m); s (n_s)]:
    the k x m block A and the first k entries of l change every call, the pattern never does."""

    def __init__(self, osqp, P_W, A_pattern, n_slack, l, u, q_slack: float = 0.0):
        k, m = A_pattern.shape
        # P = blockdiag(P_W, 2 q_slack I): P_W's upper triangle stored dense (explicit entries, so
        # that a state-dependent W can be updated in place); its CSC data are W's upper triangle
        # column by column, first in P's data
        iu = np.triu_indices(m)
        order = np.lexsort((iu[0], iu[1]))
        self.W_rows, self.W_cols = iu[0][order], iu[1][order]
        PW = sp.csc_matrix((np.asarray(P_W, float)[self.W_rows, self.W_cols] + 0.0, (self.W_rows, self.W_cols)),
                           shape=(m, m))
        P = sp.block_diag([PW, 2 * q_slack * sp.eye(n_slack)], format="csc") if n_slack else PW
        P.sort_indices()
        self.Px = P.data.astype(float)
        self.n_W = self.W_rows.size
        blocks = [[sp.csc_matrix(A_pattern)], [sp.eye(m)]]
        if n_slack:
            blocks = [[sp.csc_matrix(A_pattern), sp.eye(k)], [sp.eye(m), sp.csc_matrix((m, k))],
                      [sp.csc_matrix((k, m)), sp.eye(k)]]
        pattern = sp.bmat(blocks, format="csc")
        pattern.sort_indices()
        self.k, self.m = k, m
        self.Ax = pattern.data.astype(float)
        rows, cols = pattern.indices, np.repeat(np.arange(pattern.shape[1]), np.diff(pattern.indptr))
        # positions of A's entries in the CSC data, column-major over the k x m block
        self.A_pos = np.array([np.flatnonzero((rows == i) & (cols == j))[0] for j in range(m) for i in range(k)],
                              dtype=int)
        self.q = np.concatenate([np.zeros(m), np.full(n_slack or 0, q_slack)])
        self.l = np.asarray(l, float).copy()
        self.solver = osqp.OSQP()
        self.solver.setup(P, self.q, pattern, self.l, np.asarray(u, float), **OSQP_SETTINGS)
        self.ext = self.solver._solver  # the compiled solver (osqp >= 1.0), see solve()

    def solve(self, A, b, q_u, W=None) -> tuple[int, int, np.ndarray]:
        """(status_val, iterations, solution z) after updating A's block, q's u-part, l's CBF part
        and, when given, the weight W (P = 2 W).

        Calls OSQP's compiled solver object directly (the ``osqp.OSQP`` wrapper's update/solve
        add ~12 us of Python per call: bound clipping, a derivative cache, a results namespace);
        the bounds passed are finite, so the wrapper's clipping to OSQP_INFTY is not needed."""
        self.Ax[self.A_pos] = A.ravel(order="F")
        self.q[:self.m] = q_u
        self.l[:self.k] = b
        ext = self.ext
        ext.update_data_vec(q=self.q, l=self.l, u=None)
        if W is None:
            ext.update_data_mat(P_x=None, P_i=None, A_x=self.Ax, A_i=None)
        else:
            self.Px[:self.n_W] = 2 * W[self.W_rows, self.W_cols]
            ext.update_data_mat(P_x=self.Px, P_i=None, A_x=self.Ax, A_i=None)
        ext.solve()
        info = ext.info
        return info.status_val, info.iter, ext.solution.x
