"""The neural loop of ``ch5-sim`` (:mod:`ricl.verify.scenarios.ch5_dynamic`): its parameters and Theorem 5's
region check, with the ideal weights W* of (5.3) fitted by least squares, rho_2 and varsigma_2 of (5.58)-(5.59),
and V3 of (5.51) differentiated along the loop's own vector field (used by the claims, by ``ricl check --region``
and by the figure)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ricl.controllers import neural_dynamic
from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.ocp.unicycle import H_matrix, RobotParameters, Unicycle
from ricl.verify import region, schema
from ricl.verify.claims import Check
from ricl.verify.parts import mobile
from ricl.verify.schema import RUN, Field, integer, nonnegative, pick


def neural_gains(cfg) -> neural_dynamic.NeuralGains:
    """The neural controller's gains of a ch5-sim configuration (its ``neural`` table and ``seed``)."""
    nn = cfg["neural"]
    return neural_dynamic.NeuralGains.make(nn["L_ez"], nn["c"], nn["Gamma"], nn["Lambda"], nn["gamma"], nn["beta"],
                                           nn["s_M"], nn["s_P"], nn["mu"], nn["nodes"], nn["low"], nn["high"],
                                           cfg["seed"], nn["floor"])


def initial_weights(cfg, n: int) -> np.ndarray:
    """W_hat(0) = [vec(W_M'), vec(W_P')] (6 n), uniform on [0, init_scale], drawn from the run's seed."""
    return float(cfg["neural"]["init_scale"]) * np.random.default_rng(int(cfg["seed"])).random(6 * n)


def fitted_weights(cfg, p: np.ndarray, z: np.ndarray):
    """W* of (5.3) for (5.38): least-squares fits of M_1^{-1}(p) and P(p, z) (5.37) with the controller's RBF layers on
    the states ``p`` (N, 3), ``z`` (N, 2); returns (W*_M (4, n), W*_P (2, n), worst fit errors)."""
    g = neural_gains(cfg)
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    N = p.shape[0]
    M1, C1, G1, F1, _, _ = (np.asarray(v) for v in robot.reduced.map(N)(p.T, z.T))
    M1, C1 = (a.reshape(2, N, 2).transpose(1, 0, 2) for a in (M1, C1))
    Mi = np.linalg.inv(M1)
    Minv = Mi.reshape(N, 4)
    P = -np.einsum("nij,nj->ni", Mi, np.einsum("nij,nj->ni", C1, z) + G1.T + F1.T)
    PhiM = g.layer_M.phi(p)
    PhiP = g.layer_P.phi(np.hstack([p, z]))
    WM = np.linalg.lstsq(PhiM, Minv, rcond=None)[0].T
    WP = np.linalg.lstsq(PhiP, P, rcond=None)[0].T
    return WM, WP, float(np.abs(PhiM @ WM.T - Minv).max()), float(np.abs(PhiP @ WP.T - P).max())


def rho2_varsigma2(nn: dict, WM: np.ndarray, WP: np.ndarray) -> tuple[float, float]:
    """rho_2 of (5.58) and varsigma_2 of (5.59) for the scalar gains of ``nn`` and the weights W*."""
    L = np.broadcast_to(np.asarray(nn["L_ez"], float), (2,))
    rho2 = min(2 * L.min(), nn["beta"] * nn["Lambda"], nn["gamma"] * nn["Gamma"])
    return float(rho2), float(0.5 * nn["gamma"] * np.sum(WM**2) + 0.5 * nn["beta"] * np.sum(WP**2))


#: the names of Theorem 5's region variables before the weight-error coordinates alpha_k
THEOREM5_STATE = ["x", "y", "theta", "v", "omega", "v_c", "omega_c", "a_v", "a_omega"]


def theorem5_terms(cfg, WM: np.ndarray, WP: np.ndarray, D: np.ndarray):
    """(5.57) at z = [p (3), z (2), z_c (2), z_c' (2), alpha (K)]: V3 of (5.51) differentiated along the
    neural loop's own vector field (the robot (4.9) under (5.40), (5.47), the weights under (5.52), z_c moving
    with z_c'), with the weights W_hat = W* + D alpha (``D``: 6n x K, in the state's order vec(W_M'), vec(W_P')).
    Returns (V3' + rho2 V3 - varsigma2, z, rho2 V3 + varsigma2): (5.57) says the first is <= 0."""
    g, nn = neural_gains(cfg), cfg["neural"]
    n, K = g.layer_M.n, D.shape[1]
    k_a = np.asarray(cfg["k_a"], float)
    robot = Unicycle(RobotParameters(**cfg["robot"]))
    z = ca.SX.sym("z", 9 + K)
    p, v, z_c, zc_dot, alpha = z[0:3], z[3:5], z[5:7], z[7:9], z[9:]
    W = ca.SX.sym("W", 6 * n)
    W_M, W_P = ca.reshape(W[:4 * n], n, 4).T, ca.reshape(W[4 * n:], n, 2).T
    tau, WM_dot, WP_dot, _, V2 = neural_dynamic.law(g, k_a, p, v, z_c, zc_dot, W_M, W_P)
    v_dot = robot.acceleration(p, v, tau)
    W_star = np.concatenate([WM.T.ravel(order="F"), WP.T.ravel(order="F")])
    dW = W - ca.DM(W_star)
    V3 = neural_dynamic.lyapunov(V2, ca.sumsqr(dW[:4 * n]), ca.sumsqr(dW[4 * n:]), nn["Gamma"], nn["Lambda"])
    x, x_dot = ca.vertcat(p, v, z_c, W), ca.vertcat(ca.mtimes(H_matrix(p[2]), v), v_dot, zc_dot,
                                                  ca.vec(WM_dot.T), ca.vec(WP_dot.T))
    rho2, sig2 = rho2_varsigma2(nn, WM, WP)
    h, scale = ca.substitute([ca.jtimes(V3, x, x_dot) + rho2 * V3 - sig2, rho2 * V3 + sig2], [W],
                             [ca.DM(W_star) + ca.mtimes(ca.DM(D), alpha)])
    return h, z, scale


def theorem5_setup(cfg) -> dict:
    """Theorem 5's region of ``cfg["region"]``: the box (lower, upper; alpha last), W* fitted on the box's
    position-velocity samples (W_M, W_P and the worst fit errors), the slice's orthonormal directions D (6n x K;
    the first along W_hat(0) - W*, :func:`initial_weights`) and its radius."""
    from ricl.ocp.sequences import scrambled

    reg = cfg["region"]
    n, K = int(cfg["neural"]["nodes"]), int(reg["directions"])
    k_a, beta = np.asarray(cfg["k_a"], float), float(cfg["beta"])
    zw, aw = float(reg["z"]) * k_a, np.asarray(reg["zc_dot"], float)
    lo = np.r_[reg["x"][0], reg["y"][0], -np.pi, -zw, -beta * k_a, -aw, [-1 / np.sqrt(K)] * K]
    hi = np.r_[reg["x"][1], reg["y"][1], np.pi, zw, beta * k_a, aw, [1 / np.sqrt(K)] * K]
    X = lo[:5] + scrambled("sobol", 5, int(reg["samples"]), int(cfg["seed"])) * (hi[:5] - lo[:5])
    WM, WP, errM, errP = fitted_weights(cfg, X[:, :3], X[:, 3:5])
    d0 = initial_weights(cfg, n) - np.concatenate([WM.ravel(), WP.ravel()])
    rng = np.random.default_rng(int(cfg["seed"]))
    D = np.linalg.qr(np.column_stack([d0, rng.standard_normal((6 * n, K - 1))]))[0]
    D[:, 0] *= np.sign(D[:, 0] @ d0)
    return {"lower": lo, "upper": hi, "W_M": WM, "W_P": WP, "fit_M": errM, "fit_P": errP, "D": D,
            "radius": float(reg["weights"]) * float(np.linalg.norm(d0)),
            "names": THEOREM5_STATE + [f"alpha_{k + 1}" for k in range(K)]}


SCHEMA = {
    "dt": 1e-3, "horizon": 100.0, "seed": 0, "every": 100, "initial_pose": [-0.2, 1.0, float(np.pi / 3)],
    "k_a": [0.15, 0.25], "beta": 0.8, "command_filter": 50.0,
    "reference": {"speed": 0.03, "phase": float(np.pi / 2)},
    "humans": [{"center": [1.8, 0.9], "velocity": [0.0, 0.0], "Q": 1.0, "radius": 0.40, "enter_radius": None}],
    "gains": {"L1": 114.0, "L2": 3.3, "L3": 0.4, "chi": 0.001},
    "neural": {"L_ez": 11.0, "c": 2.7, "Gamma": 0.02, "Lambda": 0.02, "gamma": 0.1, "beta": 0.1,
               "s_M": 0.01, "s_P": 0.01, "mu": 1e-4, "floor": 0.3, "nodes": 250, "low": -10.0, "high": 10.0,
               "init_scale": 0.01},
    "region": dict(region.THEOREM5),
    "robot": {"m0": 2.0, "I0": 0.5, "l": 0.09, "r": 0.02, "friction_v": 0.0, "friction_omega": 0.0},
}

def _limits(key: str, value) -> None:
    """k_a: two actual-velocity limits, both > 0."""
    if np.any(validate.vector(key, value, 2) <= 0):
        raise InputError(key, f"both actual-velocity limits must be > 0, got {list(value)}")


def _beta(key: str, value) -> None:
    """beta in (0, 1), so that |z_c| <= beta k_a stays inside the barrier (5.29)."""
    if validate.positive(key, value) >= 1:
        raise InputError(key, f"must be < 1 so that |z_c| <= beta k_a stays inside the barrier (5.29), got {value}")


#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **RUN, **pick(mobile.FIELDS, SCHEMA),
    "every": Field("1", "steps per recorded sample (every step is checked against the barriers)", integer(1)),
    "k_a": Field(None, "actual-velocity limits k_a of (5.28), [m/s, rad/s]", _limits),
    "beta": Field("1", "command limits beta k_a of (5.8)/(5.27), 0 < beta < 1 (not stated; ricl's 0.8)", _beta),
    "command_filter": Field("1/s", "omega_f of the command filter z_f' = omega_f (z_c - z_f) (ricl's; 0: none)",
                            nonnegative),
    "neural.L_ez": Field("1/s", "L_ez of the velocity-error law (5.47)"),
    "neural.c": Field("1/s", "c of (5.43) (the thesis's lambda = 2.7)"),
    "neural.Gamma": Field("1", "adaptation gain of the M-network weights (5.52)"),
    "neural.Lambda": Field("1", "adaptation gain of the P-network weights (5.52)"),
    "neural.gamma": Field("1", "leakage gamma of the M-network weights (5.52)"),
    "neural.beta": Field("1", "leakage beta of the P-network weights (5.52)"),
    "neural.s_M": Field("1", "robust gain s_M of (5.49)"),
    "neural.s_P": Field("1", "robust gain s_P of (5.49)"),
    "neural.mu": Field("1", "Tikhonov regularisation of the solve for tau when neural.floor = 0 (ricl's)"),
    "neural.floor": Field("1", "least eigenvalue of the estimate of M_1^-1 in (5.40) (ricl's guard; 0: Tikhonov)"),
    "neural.nodes": Field("1", f"RBF nodes per network element, at most {neural_dynamic.MAX_NODES}",
                          integer(1, neural_dynamic.MAX_NODES)),
    "neural.low": Field("1", "lower corner of the RBF centres' box"),
    "neural.high": Field("1", "upper corner of the RBF centres' box"),
    "neural.init_scale": Field("1", "initial weights uniform on [0, init_scale] (seeded)", nonnegative),
    **region.THEOREM5_FIELDS,
}


def region_check(cfg) -> Check:
    """(5.57) over Theorem 5's region (:func:`ricl.verify.region.theorem5`, :func:`theorem5_setup`)."""
    cfg = schema.parse(cfg, FIELDS)
    reg, st = cfg["region"], theorem5_setup(cfg)
    c = region.theorem5(theorem5_terms(cfg, st["W_M"], st["W_P"], st["D"] * st["radius"]), st["names"],
                        st["lower"], st["upper"], st["radius"], int(reg["directions"]), samples=int(reg["samples"]),
                        searches=int(reg["searches"]), seed=int(cfg["seed"]))
    return Check(c.margin, f"{c.detail}; W* fitted on the region's samples (worst fit errors {st['fit_M']:.2g} for "
                 f"M_1^-1, {st['fit_P']:.2g} for P, against s_M = {cfg['neural']['s_M']:g}, s_P = "
                 f"{cfg['neural']['s_P']:g})", {**c.numbers, "fit_M": st["fit_M"], "fit_P": st["fit_P"]})


def certify_check(cfg, options: dict | None = None, worst: dict | None = None) -> dict:
    """:func:`ricl.verify.region.certified` of (5.57), V3' + rho2 V3 - varsigma2 <= 0, over the box of
    :func:`region_check` (alpha in [-1/sqrt K, 1/sqrt K]: the slice's cube, inside its ball); varsigma2 > 0 keeps
    g < 0 at the equilibrium, so no ball is left out.  The 1500 weights enter through the RBF features, so an
    interval bound is loose and the search is expected to stay undecided unless the falsifier's worst state is a
    counterexample."""
    cfg = schema.parse(cfg, FIELDS)
    st = theorem5_setup(cfg)
    g, z, _ = theorem5_terms(cfg, st["W_M"], st["W_P"], st["D"] * st["radius"])
    return region.certified(g, z, st["names"], st["lower"], st["upper"], options=options, worst=worst,
                            what=f"(5.57) V3' + rho2 V3 - varsigma2 <= 0 on the slice of weight-error radius "
                                 f"{st['radius']:.4g}")


#: (5.40) solved exactly: no floor on the estimate of M_1^-1, a vanishing Tikhonov term (ricl's guard removed)
EXACT_INVERSE = {"floor": 0.0, "mu": 1e-12}
