"""What each column of a trace written by ``ricl simulate NAME --out FILE`` means, with its unit.

A column is a state (``state_names``) or a signal of the run, flattened with its component index appended
(``p_r2``: the third component of p_r).  Names follow the thesis's symbols; the same symbol means different
things in different chapters (x is a position in chapter 2, the robot's x coordinate in chapter 4), so the
table is looked up by the scenario's family first (:data:`FAMILY`), then the common entries.
"""

from __future__ import annotations

import re

#: scenario module -> family of the vocabulary
FAMILY = {"ch2": "interaction", "ch2_arm": "interaction", "ch3": "arm", "ch3_trends": "arm", "cbf_arm": "arm",
          "urdf_arm": "arm", "mj_ch3": "arm"}   # the rest: "mobile"

_POSE = "robot pose"
#: family -> [(regex on the column name, description, unit)], first match wins
TABLE: dict[str, list[tuple[str, str, str]]] = {
    "interaction": [
        (r"xdot\d*", "velocity x' of the robot-environment contact (2.4)", "m/s"),
        (r"x\d*", "position x of the contact (2.4)", "m"),
        (r"z\d*", "state z of the reference generator z' = U z, x_d = V z (2.9)", "m"),
        (r"x_d\d*", "desired position x_d = V z (2.9)", "m"),
        (r"f\d*", "interaction force f = -K xi (2.20)/(2.28), the robot's impedance output", "N"),
        (r"lqr_xdot\d*", "x' on the LQR loop with the Riccati gain K* (2.22)", "m/s"),
        (r"lqr_(x|z)\d*", "x or z on the LQR loop with the Riccati gain K* (2.22)", "m"),
        (r"lqr_f\d*", "f on the LQR loop with the Riccati gain K* (2.22)", "N"),
        (r"x_0", "virtual trajectory x_0 of the impedance model the arm tracks (2.3.1)", "m"),
        (r"joint_error", "inner-loop joint tracking error |q - q_d| (Fig. 2.6)", "rad"),
        (r"s\d+", "stacked closed-loop state of the arm run: arm joints and rates, Slotine-Li estimates, "
         "environment, reference generator (ricl.verify.scenarios.ch2_arm)", "SI"),
    ],
    "arm": [
        (r"q\d+", "joint angle q_i", "rad"),
        (r"qd\d+", "joint rate q'_i", "rad/s"),
        (r"xl\d+", "state x_l of the target impedance model's filter (3.26)", "m/s"),
        (r"psi_hat\d+", "estimate of the arm's dynamic parameters Psi (3.33)-(3.35)", "SI of its regressor column"),
        (r"V", "running cost integral of (3.9) up to t", "Q m^2 s + R N^2 s"),
        (r"Zint", "integral of the tracking part of (3.9)", "m^2 s"),
        (r"x\d+", "end-effector position x (Cartesian)", "m"),
        (r"x_r\d+", "reference trajectory x_r(theta) (3.45)/(3.50)", "m"),
        (r"x_t\d+", "task trajectory x_t", "m"),
        (r"f\d+", "interaction force f of the environment on the end effector (3.49)", "N"),
        (r"f_true\d+", "the force without the sensor's noise (MuJoCo)", "N"),
        (r"z\d+", "impedance error z of (3.30)", "m/s"),
        (r"W", "Lyapunov function W of Theorem 1 (3.36)", "J"),
        (r"u\d+", "Cartesian control force u of (3.34)", "N"),
        (r"tau\d+", "joint torque tau applied", "N m"),
        (r"tau_nom\d+", "nominal joint torque before the safety filter", "N m"),
        (r"u_nom\d+", "nominal command before the safety filter", "N m"),
        (r"sigma_min_J", "smallest singular value of the Jacobian J(q)", "m"),
        (r"s\d+", "sliding variable s = q' - q'_r of the joint-space law", "rad/s"),
        (r"sKs", "s' K_q s", "W"),
        (r"int_sKs", "integral of s' K_q s", "J"),
        (r"psi_energy", "parameter part Psi~' Gamma Psi~ / 2 of W", "J"),
        (r"posture_error\d*", "null-space posture error", "rad"),
        (r"h_workspace\d+", "distance d_j - n_j' x to workspace limit j (negative: outside)", "m"),
        (r"h_filter\d+", "second-order barrier psi = h' + alpha_1 h of the filter", "m/s"),
    ],
    "mobile": [
        (r"x", "robot position x (4.1)", "m"), (r"y", "robot position y (4.1)", "m"),
        (r"theta", "robot heading theta (4.1)", "rad"),
        (r"v", "actual linear velocity v", "m/s"), (r"omega", "actual angular velocity omega", "rad/s"),
        (r"x_r|y_r", "social reference position xi_r (4.17)", "m"),
        (r"xd_r|yd_r", "social reference velocity xi_r' (4.17)", "m/s"),
        (r"theta_r", "heading of the social reference", "rad"),
        (r"eta_x|eta_y|eta_theta", "auxiliary system state eta (4.27)/(5.12), the simulation's state, one per "
         "component of e", "m, m, rad"),
        (r"eta\d", "auxiliary system state eta (4.27)/(5.12) as the controller's signal (the same values as "
         "eta_x, eta_y, eta_theta)", "m, m, rad"),
        (r"psi\d", "adaptive robot parameter estimate psi_hat_j (4.39)", "SI of its regressor column"),
        (r"e\d", "Kanayama tracking error [e_x, e_y, e_theta] in the robot frame (4.21)", "m, m, rad"),
        (r"z_c\d", "command velocity z_c = [v_c, omega_c] (4.26)/(5.17)", "m/s, rad/s"),
        (r"z\d", "actual velocity z = [v, omega]", "m/s, rad/s"),
        (r"z_\d\d", "nominal command z_0 before the soft saturation (4.30)/(5.17)", "m/s, rad/s"),
        (r"z_cmd\d", "command sent to the inner loop", "m/s, rad/s"),
        (r"V1", "kinematic Lyapunov function V1 (4.31)/(5.18)", "m^2"),
        (r"V\d?", "Lyapunov function of the run", "SI"),
        (r"residual_\d_\d+", "residual of the least-squares solve of (4.30)/(5.17)", "m/s"),
        (r"p_r\d", "reference pose [x_r, y_r, theta_r]", "m, m, rad"),
        (r"e_z\d", "velocity tracking error e_z = z - z_c (4.38)", "m/s, rad/s"),
        (r"tau\d", "wheel torques (4.9)", "N m"),
        (r"tau_applied\d", "wheel torques the MuJoCo motors delivered", "N m"),
        (r"slip\d", "wheel slip speed on MuJoCo", "m/s"),
        (r"xi_d\d", "desired position xi_d (the task, before the social field)", "m"),
        (r"f_i\d", "social force of the proxemics field (4.16)", "N"),
        (r"human\d+", "human positions [x_0, y_0, x_1, y_1, ...]", "m"),
        (r"margin_robot\d+", "robot's distance to zone i's boundary (negative inside)", "m"),
        (r"margin_reference\d+", "reference's distance to zone i's boundary (negative inside)", "m"),
        (r"g\d+", "barrier g(xi) of (5.9) for zone i (> 0 outside)", "m^2"),
        (r"g_reference\d+", "g of (5.9) at the reference", "m^2"),
        (r"u_nom\d", "nominal command before the safety filter", "m/s, rad/s"),
        (r"h_filter\d+", "look-ahead barrier h of the filter for zone i", "m"),
        (r"min_h_filter", "least look-ahead barrier h of the filter over the zones", "m"),
        (r"min_margin_robot", "robot's least distance to a zone's boundary (negative inside)", "m"),
        (r"min_margin_reference", "reference's least distance to a zone's boundary (negative inside)", "m"),
        (r"min_g", "least barrier g(xi) of (5.9) over the zones (> 0 outside)", "m^2"),
        (r"norm_W_M|norm_W_P", "Frobenius norm of the RBF weight estimates (5.39)", "-"),
        (r"monitor_min\d+", "per-step minimum of the monitored quantities (ricl.verify.scenarios.ch5_dynamic)",
         "SI"),
        (r"monitor_max\d+", "per-step maximum of the monitored quantities (ricl.verify.scenarios.ch5_dynamic)",
         "SI"),
        (r"W_M\d_\d+", "RBF weight estimate W_M (5.52): output i of the M network, node j", "SI of M_1^-1"),
        (r"W_P\d_\d+", "RBF weight estimate W_P (5.52): output i of the P network, node j", "m/s^2, rad/s^2"),
        (r"v_f|omega_f", "state z_f of the command filter z_f' = omega_f (z_c - z_f) (ch5-sim)", "m/s, rad/s"),
        (r"x\d+", "a closed-loop state without a name", "SI"),
    ],
    "common": [
        (r"t", "time", "s"),
        (r"filter_p\d+", "the QP's parameters of the step (OSQP update vector)", "SI"),
        (r"filter_status", "filter outcome code (ricl.controllers.safety_filter.STATUS)", "-"),
        (r"filter_slack", "slack of the relaxed QP (0: constraints met)", "SI"),
        (r"filter_violation", "worst constraint violation of the returned command", "SI"),
        (r"filter_time_us", "wall time of the filter call", "us"),
    ],
}


def family(module: str) -> str:
    return FAMILY.get(module, "mobile")


def describe(name: str, module: str) -> tuple[str, str] | None:
    """(description, unit) of column ``name`` of a trace of scenario module ``module``; None: undocumented.
    A unit listed per component ("m, m, rad") gives the column's own (``p_r2``: rad)."""
    for pattern, text, unit in TABLE[family(module)] + TABLE["common"]:
        if re.fullmatch(pattern, name):
            units = unit.split(", ")
            k = re.search(r"(\d)$", name)
            if len(units) > 1 and k and int(k.group(1)) < len(units):
                unit = units[int(k.group(1))]
            return text, unit
    return None


def columns(names, module: str) -> list[dict]:
    """[{name, description, unit}] for ``names``; an undocumented one says so."""
    out = []
    for n in names:
        d = describe(n, module)
        out.append({"name": n, "description": d[0] if d else "(no description)", "unit": d[1] if d else "?"})
    return out
